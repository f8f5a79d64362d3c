"""A process-wide, byte-bounded LRU cache of Gram matrices of whole datasets.

Model selection fits a kernel transformer many times on subsets (folds) of one dataset. A
kernel fitted on a view of a :class:`~skcontact.ContactSets` and asked for ``K(X, X_train)``
with ``X`` another view of the same dataset can slice the Gram matrix of the whole dataset
(its *root*) instead of recomputing. Such root Gram matrices live here, keyed by
``(root source token, kernel class, effective hyperparameters)``; the Gram of one setting is
computed once and serves every fold (``GridSearchCV`` iterates candidates in the outer loop,
folds in the inner loop, so an LRU policy is enough).

The cache is never a constructor parameter or fitted attribute: ``clone`` does not copy it
and pickles do not contain it. It never changes a result: cached entries are computed by the
same compiled engine as direct blocks, and slices equal direct computations bit for bit.

Datasets are treated as immutable: modifying the ``points`` of a ``ContactSets`` in place
after a kernel has seen it may return stale cached values: Gram matrices, and the per-set
statistics (e.g. means and covariances) from which the entries of every hyperparameter
setting are computed, which are kept on the dataset object itself (call :func:`clear_cache`).

The size limit defaults to 512 MiB (``SKCONTACT_CACHE_BYTES`` in the environment overrides
it at import) and is changed with :func:`set_cache_limit`; a limit of 0 switches caching off.
"""

from __future__ import annotations

import os
import threading
from collections import OrderedDict

__all__ = ["cache_info", "clear_cache", "set_cache_limit"]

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
        # Bumped by clear(): per-dataset statistics kept elsewhere for the cache's entries
        # (see _SetKernelBase._root_statistics) are valid only for the generation they record.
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
        with self._lock:
            self.max_bytes = int(max_bytes)
            self._evict()

    def clear(self):
        with self._lock:
            self.generation += 1
            self._items.clear()
            self._demand.clear()
            self._bytes = 0
            self.hits = 0
            self.misses = 0

    def info(self):
        with self._lock:
            return {
                "hits": self.hits,
                "misses": self.misses,
                "entries": len(self._items),
                "bytes": self._bytes,
                "max_bytes": self.max_bytes,
            }


GRAM_CACHE = GramCache(_default_limit())


def set_cache_limit(max_bytes):
    """Set the size limit of the Gram-matrix cache shared by all kernel transformers.

    Parameters
    ----------
    max_bytes : int
        New limit in bytes (default 512 MiB); 0 switches caching off. Entries beyond the
        limit are evicted, least recently used first.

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
    return previous


def clear_cache():
    """Drop every cached Gram matrix and reset the hit/miss counters.

    Examples
    --------
    >>> from skcontact.kernels import clear_cache
    >>> clear_cache()
    """
    GRAM_CACHE.clear()


def cache_info():
    """Return the state of the Gram-matrix cache.

    Returns
    -------
    dict
        ``hits`` and ``misses`` (lookups since the last :func:`clear_cache`), ``entries``,
        ``bytes`` (stored), ``max_bytes`` (the limit).

    Examples
    --------
    >>> from skcontact.kernels import cache_info
    >>> sorted(cache_info())
    ['bytes', 'entries', 'hits', 'max_bytes', 'misses']
    """
    return GRAM_CACHE.info()
