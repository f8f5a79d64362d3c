"""Provenance tokens and the view machinery behind :class:`~skcontact.ContactSets`.

A dataset carries an opaque :attr:`source` token; views (selections of its sets) keep it,
sets derived from it get a token derived deterministically from it. This module holds the
token functions, the ``shape``/``ndim`` protocol shared by the row containers, and the private
mechanics of views: building them, normalising index keys, gathering a lazy view's contacts,
and pickling a view without its root. It imports nothing from skcontact.
"""

from __future__ import annotations

import hashlib
import numbers
import uuid
import weakref

import numpy as np


def _new_token():
    return uuid.uuid4().hex


def _derive_token(parent, tag):
    digest = hashlib.blake2b(digest_size=16)
    digest.update(str(parent).encode())
    digest.update(b"\x00")
    digest.update(str(tag).encode())
    return digest.hexdigest()


class _SampleRows:
    """``shape`` and ``ndim`` of a container with one entry per sample (``n_samples``).

    scikit-learn's indexing and validation helpers read them to treat the object as rows.
    """

    @property
    def shape(self):
        """``(n_samples,)``, so that scikit-learn treats the object as indexable rows."""
        return (self.n_samples,)

    @property
    def ndim(self):
        """Always 1: one entry per sample."""
        return 1


# Roots of views that were pickled in this process, by token; weak, so they never keep a
# dataset alive.
_PICKLED_ROOTS = weakref.WeakValueDictionary()


class _ViewMechanics(_SampleRows):
    """Private mechanics of :class:`~skcontact.ContactSets` views: construction, index keys,
    lazy contacts and pickling.

    The public, documented methods (``take``, ``points``, ``root``, ...) live on the class.
    """

    @classmethod
    def _make(cls, points, offsets, metadata, source, indices, root, root_rows):
        obj = cls.__new__(cls)
        obj._points = points
        obj._lazy = None
        obj.offsets = offsets
        obj.metadata = metadata
        obj.source = source
        obj.indices = indices
        obj._root = root
        obj._root_rows = root_rows
        return obj

    def _base_and_starts(self):
        """An array holding this object's contacts and where each set starts in it."""
        if self._points is None:
            return self._lazy
        return self._points, self.offsets[:-1]

    # ------------------------------------------------------------------ indexing
    def __getitem__(self, key):
        if isinstance(key, tuple):
            if len(key) == 2 and key[1] is Ellipsis:
                key = key[0]
            else:
                raise IndexError("ContactSets supports only X[key] or X[key, ...].")
        if isinstance(key, numbers.Integral) and not isinstance(key, bool | np.bool_):
            n = len(self)
            i = int(key)
            if i < -n or i >= n:
                raise IndexError(f"index {i} is out of range for {n} sets.")
            i %= n
            return self.points[self.offsets[i] : self.offsets[i + 1]]
        rows = self._normalise_key(key)
        return self.take(rows)

    def _normalise_key(self, key):
        n = len(self)
        if isinstance(key, slice):
            return np.arange(n, dtype=np.int64)[key]
        arr = np.asarray(key)
        if arr.dtype == bool:
            if arr.shape != (n,):
                raise IndexError(f"boolean mask of shape {arr.shape} does not match {n} sets.")
            return np.flatnonzero(arr).astype(np.int64)
        if arr.size == 0:
            return np.empty(0, dtype=np.int64)
        if arr.ndim != 1 or not np.issubdtype(arr.dtype, np.integer):
            raise IndexError(
                "ContactSets indices must be an int, a slice, a 1-D integer array or a boolean mask."
            )
        if arr.min() < -n or arr.max() >= n:
            raise IndexError(f"index out of range for {n} sets.")
        return np.where(arr < 0, arr + n, arr).astype(np.int64)

    # ------------------------------------------------------------------ pickling
    def __getstate__(self):
        self.points  # noqa: B018 -- gather a lazy view's contacts; never pickle its parent's
        state = self.__dict__.copy()
        # Drop anything cached on the instance (attributes starting with "_cache").
        for key in [k for k in state if k.startswith("_cache")]:
            del state[key]
        root = state.pop("_root", None)
        if root is not None:
            # A view pickles its own rows only. Its root stays reachable in this process through
            # a weak registry, so that a view unpickled here is a view again (and the Gram cache,
            # keyed by the root's token, still serves it).
            _PICKLED_ROOTS[root.source] = root
            state["_root_n_samples"] = len(root)
        return state

    def __setstate__(self, state):
        state = dict(state)
        n_root = state.pop("_root_n_samples", None)
        state.setdefault("_root", None)
        self.__dict__.update(state)
        if n_root is None:
            return
        root = _PICKLED_ROOTS.get(self.source)
        if root is not None and len(root) == n_root and root.n_features == self.n_features:
            self._root = root
            return
        # The root is not in this process (another worker) or is gone: this object becomes a
        # dataset of its own. Its token is derived from the root's token and the rows it holds,
        # so two unpickled copies of the same rows still share Gram blocks, while different rows
        # of one dataset never pass as the same dataset.
        rows = np.ascontiguousarray(self._root_rows, dtype=np.int64)
        self.source = _derive_token(self.source, "rows:" + hashlib.sha1(rows).hexdigest())
        self._root = None
        self._root_rows = None
