"""The library's process-wide caches and the one API that reaches all of them (layer 0).

Model selection fits kernels many times on subsets (folds) of one dataset, so three things
are kept between calls, all outside constructor parameters and fitted attributes (``clone``
does not copy them, pickles do not contain them) and none of which ever changes a result:

* **Gram matrices** of whole datasets (:data:`GRAM_CACHE`), keyed by ``(root source token,
  kernel class, effective hyperparameters)``: a kernel fitted on a view of a
  :class:`~skcontact.ContactSets` slices the Gram of the whole dataset (its *root*) instead
  of recomputing. ``GridSearchCV`` iterates candidates in the outer loop and folds in the
  inner loop, so an LRU policy is enough.
* **Derived roots** (:data:`DERIVED_ROOTS`): the whole dataset mapped once by a set-by-set
  transformer (:meth:`ContactSets.map`), so that two folds mapped alike are views of one
  derived dataset whose Gram matrix the kernel downstream can cache.
* **Per-dataset set statistics** (:data:`SET_STATISTICS`): the hyperparameter-independent
  statistics of a root dataset (e.g. means and covariances), computed once per kernel class
  and shared by every hyperparameter setting of a search. They are keyed *weakly* by the
  dataset object: freed with it, never written into it, never pickled.

:func:`clear_cache`, :func:`set_cache_limit` and :func:`cache_info` act on all three (they are
re-exported by :mod:`skcontact.kernels`). The limit defaults to 512 MiB
(``SKCONTACT_CACHE_BYTES`` in the environment overrides it at import); a limit of 0 switches
caching off.

Datasets are treated as immutable: modifying the ``points`` of a ``ContactSets`` in place
after a kernel has seen it may return stale cached values (call :func:`clear_cache`).
"""

from __future__ import annotations

import itertools
import os
import threading
import weakref
from collections import OrderedDict

import numpy as np

__all__ = [
    "DERIVED_ROOTS",
    "GRAM_CACHE",
    "SET_STATISTICS",
    "DerivedRootCache",
    "GramCache",
    "SetStatisticsCache",
    "cache_info",
    "clear_cache",
    "set_cache_limit",
]

DEFAULT_CACHE_BYTES = 512 * 2**20


def _default_limit():
    value = os.environ.get("SKCONTACT_CACHE_BYTES")
    if value is None:
        return DEFAULT_CACHE_BYTES
    try:
        return max(0, int(value))
    except ValueError:
        return DEFAULT_CACHE_BYTES


class GramCache:
    """Thread-safe LRU mapping of keys to arrays, bounded by the arrays' total bytes.

    Besides the entries it keeps, per key, the number of kernel values requested so far
    without the entry (``demand``), which lets callers decide adaptively when computing a
    whole-dataset Gram matrix pays off.

    Parameters
    ----------
    max_bytes : int
        Upper bound on the summed ``nbytes`` of the stored arrays.
    """

    def __init__(self, max_bytes=DEFAULT_CACHE_BYTES):
        self.max_bytes = int(max_bytes)
        self._items = OrderedDict()
        self._demand = OrderedDict()
        self._bytes = 0
        self._lock = threading.RLock()
        self.hits = 0
        self.misses = 0
        # Bumped by clear(), so that a computation begun before a clear does not store
        # values from before it (see SetStatisticsCache.put).
        self.generation = 0

    def get(self, key):
        """Return the entry for ``key`` (marking it recently used) or None; counts hits/misses."""
        with self._lock:
            value = self._items.get(key)
            if value is None:
                self.misses += 1
                return None
            self._items.move_to_end(key)
            self.hits += 1
            return value

    def put(self, key, value):
        """Store ``value`` under ``key``, evicting least recently used entries; False if too big."""
        size = int(value.nbytes)
        with self._lock:
            if size > self.max_bytes:
                return False
            old = self._items.pop(key, None)
            if old is not None:
                self._bytes -= int(old.nbytes)
            self._items[key] = value
            self._bytes += size
            self._demand.pop(key, None)
            self._evict()
            return True

    def add_demand(self, key, n_values):
        """Add ``n_values`` requested kernel values for ``key``; return the running total."""
        with self._lock:
            total = self._demand.pop(key, 0) + int(n_values)
            self._demand[key] = total
            while len(self._demand) > 4096:
                self._demand.popitem(last=False)
            return total

    def _evict(self):
        while self._bytes > self.max_bytes and self._items:
            _, old = self._items.popitem(last=False)
            self._bytes -= int(old.nbytes)

    def set_limit(self, max_bytes):
        """Set the byte limit, evicting least recently used entries beyond it."""
        with self._lock:
            self.max_bytes = int(max_bytes)
            self._evict()

    def clear(self):
        """Drop every entry and the demand counts; reset the hit/miss counters."""
        with self._lock:
            self.generation += 1
            self._items.clear()
            self._demand.clear()
            self._bytes = 0
            self.hits = 0
            self.misses = 0

    def info(self):
        """``hits``, ``misses``, ``entries``, ``bytes`` and ``max_bytes`` as a dict."""
        with self._lock:
            return {
                "hits": self.hits,
                "misses": self.misses,
                "entries": len(self._items),
                "bytes": self._bytes,
                "max_bytes": self.max_bytes,
            }


class DerivedRootCache:
    """Small thread-safe LRU of mapped datasets, bounded in entries and bytes.

    Values are objects with a ``points`` array (mapped :class:`~skcontact.ContactSets`),
    keyed by ``(source token of the input root, tag of the mapping)``.

    Parameters
    ----------
    max_entries : int, default=8
        Most datasets kept.
    max_bytes : int, default=256 MiB
        Upper bound on the summed ``points.nbytes`` of the kept datasets.
    """

    def __init__(self, max_entries=8, max_bytes=256 * 2**20):
        self.max_entries = max_entries
        self.max_bytes = int(max_bytes)
        self._items = OrderedDict()
        self._lock = threading.Lock()

    def get(self, key):
        """The dataset stored under ``key`` (marking it recently used) or None."""
        with self._lock:
            value = self._items.get(key)
            if value is not None:
                self._items.move_to_end(key)
            return value

    def put(self, key, value):
        """Store ``value`` under ``key`` unless it alone exceeds the byte limit."""
        with self._lock:
            if value.points.nbytes > self.max_bytes:
                return
            self._items[key] = value
            self._items.move_to_end(key)
            self._evict()

    def _evict(self):
        total = sum(v.points.nbytes for v in self._items.values())
        while self._items and (len(self._items) > self.max_entries or total > self.max_bytes):
            _, old = self._items.popitem(last=False)
            total -= old.points.nbytes

    def set_limit(self, max_bytes):
        """Set the byte limit, evicting least recently used datasets beyond it."""
        with self._lock:
            self.max_bytes = int(max_bytes)
            self._evict()

    def clear(self):
        """Drop every kept dataset."""
        with self._lock:
            self._items.clear()

    def info(self):
        """``entries``, ``bytes`` and ``max_bytes`` as a dict."""
        with self._lock:
            return {
                "entries": len(self._items),
                "bytes": int(sum(v.points.nbytes for v in self._items.values())),
                "max_bytes": self.max_bytes,
            }


def _nbytes(stats):
    """Bytes held by a statistics object: its arrays (a tuple of them, or ``nbytes``)."""
    if isinstance(stats, tuple | list):
        return sum(_nbytes(s) for s in stats)
    if isinstance(stats, np.ndarray):
        return int(stats.nbytes)
    return int(getattr(stats, "nbytes", 0) or 0)


class SetStatisticsCache:
    """Per-dataset statistics, keyed weakly by the dataset object and bounded in bytes.

    ``get(root, key)`` / ``put(root, key, stats)`` with ``key`` naming the kernel class. The
    entries of a dataset disappear when the dataset is garbage-collected (the dataset is
    never referenced strongly, and nothing is written into it); beyond the byte limit the
    least recently used entries are dropped.

    Parameters
    ----------
    max_bytes : int
        Upper bound on the summed bytes of the stored statistics.
    """

    def __init__(self, max_bytes=DEFAULT_CACHE_BYTES):
        self.max_bytes = int(max_bytes)
        # dataset -> {key: [stats, nbytes, last use]}; WeakKeyDictionary drops a dataset's
        # entries when it is collected (safely, even during iteration).
        self._data = weakref.WeakKeyDictionary()
        self._clock = itertools.count()
        self._lock = threading.RLock()
        self.generation = 0

    def get(self, root, key):
        """The statistics stored for ``(root, key)`` (marking them recently used) or None."""
        with self._lock:
            entry = self._data.get(root, {}).get(key)
            if entry is None:
                return None
            entry[2] = next(self._clock)
            return entry[0]

    def put(self, root, key, stats, generation=None):
        """Store ``stats`` for ``(root, key)``; skipped when a :meth:`clear` came since ``generation``.

        Returns
        -------
        bool
            Whether the statistics were stored.
        """
        size = _nbytes(stats)
        with self._lock:
            if (generation is not None and generation != self.generation) or size > self.max_bytes:
                return False
            self._data.setdefault(root, {})[key] = [stats, size, next(self._clock)]
            self._evict()
            return True

    def _entries(self):
        return [
            (root, key, entry)
            for root, store in list(self._data.items())
            for key, entry in store.items()
        ]

    def _evict(self):
        entries = self._entries()
        total = sum(entry[1] for _, _, entry in entries)
        if total <= self.max_bytes:
            return
        for root, key, entry in sorted(entries, key=lambda item: item[2][2]):
            if total <= self.max_bytes:
                break
            store = self._data.get(root)
            if store is not None:
                store.pop(key, None)
                if not store:
                    self._data.pop(root, None)
            total -= entry[1]

    def set_limit(self, max_bytes):
        """Set the byte limit, dropping least recently used statistics beyond it."""
        with self._lock:
            self.max_bytes = int(max_bytes)
            self._evict()

    def clear(self):
        """Drop every stored statistic."""
        with self._lock:
            self.generation += 1
            self._data.clear()

    def info(self):
        """``datasets``, ``entries``, ``bytes`` and ``max_bytes`` as a dict."""
        with self._lock:
            entries = self._entries()
            return {
                "datasets": len({id(root) for root, _, _ in entries}),
                "entries": len(entries),
                "bytes": int(sum(entry[1] for _, _, entry in entries)),
                "max_bytes": self.max_bytes,
            }


def _derived_limit(max_bytes):
    # Mapped datasets get half the limit (256 MiB of the default 512 MiB).
    return int(max_bytes) // 2


_LIMIT = _default_limit()
GRAM_CACHE = GramCache(_LIMIT)
DERIVED_ROOTS = DerivedRootCache(max_bytes=_derived_limit(_LIMIT))
SET_STATISTICS = SetStatisticsCache(_LIMIT)


def set_cache_limit(max_bytes):
    """Set the size limit of the library's caches.

    The limit bounds the Gram-matrix cache shared by all kernel transformers and the
    per-dataset set statistics (``max_bytes`` each), and the datasets mapped once by
    set-by-set transformers (``max_bytes // 2``). 0 switches caching off.

    Parameters
    ----------
    max_bytes : int
        New limit in bytes (default 512 MiB). Entries beyond the limits are evicted, least
        recently used first.

    Returns
    -------
    int
        The previous limit.

    Examples
    --------
    >>> from skcontact.kernels import set_cache_limit
    >>> previous = set_cache_limit(64 * 2**20)
    >>> _ = set_cache_limit(previous)
    """
    if isinstance(max_bytes, bool) or int(max_bytes) != max_bytes or max_bytes < 0:
        raise ValueError(f"max_bytes must be a non-negative integer, got {max_bytes!r}.")
    previous = GRAM_CACHE.max_bytes
    GRAM_CACHE.set_limit(int(max_bytes))
    SET_STATISTICS.set_limit(int(max_bytes))
    DERIVED_ROOTS.set_limit(_derived_limit(max_bytes))
    return previous


def clear_cache():
    """Empty every cache: Gram matrices, derived datasets and per-dataset set statistics.

    Also resets the Gram cache's hit/miss counters. Call it after modifying a dataset's
    contacts in place.

    Examples
    --------
    >>> from skcontact.kernels import cache_info, clear_cache
    >>> clear_cache()
    >>> cache_info()["entries"], cache_info()["set_statistics"]["entries"]
    (0, 0)
    """
    GRAM_CACHE.clear()
    DERIVED_ROOTS.clear()
    SET_STATISTICS.clear()


def cache_info():
    """Return the state of the caches.

    Returns
    -------
    dict
        The Gram-matrix cache: ``hits`` and ``misses`` (lookups since the last
        :func:`clear_cache`), ``entries``, ``bytes`` (stored), ``max_bytes`` (the limit);
        ``derived_roots``: a dict with ``entries``, ``bytes`` and ``max_bytes`` of the mapped
        datasets; ``set_statistics``: a dict with ``datasets``, ``entries``, ``bytes`` and
        ``max_bytes`` of the per-dataset statistics.

    Examples
    --------
    >>> from skcontact.kernels import cache_info
    >>> sorted(cache_info())
    ['bytes', 'derived_roots', 'entries', 'hits', 'max_bytes', 'misses', 'set_statistics']
    """
    info = GRAM_CACHE.info()
    info["derived_roots"] = DERIVED_ROOTS.info()
    info["set_statistics"] = SET_STATISTICS.info()
    return info
