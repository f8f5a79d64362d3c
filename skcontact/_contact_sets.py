"""The ragged contact-set container and the single input-validation entry point.

:class:`ContactSets` and :func:`check_contact_sets` live here together: the container's
constructors validate through the function and the function builds the container. What both
rely on sits below, in modules that import neither: :mod:`skcontact._contact_views` (provenance
tokens and the private view mechanics) and :mod:`skcontact._contact_input` (parsing lists,
padded arrays and tables into packed arrays, and the point and metadata checks).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

# The derived-roots LRU is one of the caches behind skcontact.kernels.clear_cache().
from ._cache import DERIVED_ROOTS as _DERIVED_ROOTS
from ._cache import DerivedRootCache as _DerivedRootCache  # noqa: F401
from ._contact_input import (
    _check_finite_rows,
    _check_metadata,
    _pack_padded,
    _pack_sequence,
    _pack_table,
)
from ._contact_views import _derive_token, _new_token, _ViewMechanics

__all__ = ["ContactSets", "check_contact_sets"]


# File formats live in skcontact.io, one layer above this module. io installs its readers and
# writers here when it is imported (``import skcontact`` imports it), so that the thin methods
# ContactSets.save / load / from_table delegate to io without any import running upward.
_IO_HOOKS = {}


def _register_io_hooks(**hooks):
    """Install the file-format functions of :mod:`skcontact.io` (called by ``skcontact.io``)."""
    _IO_HOOKS.update(hooks)


def _io_hook(name):
    try:
        return _IO_HOOKS[name]
    except KeyError:
        raise RuntimeError(
            f"ContactSets.{name} needs skcontact.io, which registers it on import; "
            "import skcontact (or skcontact.io) first."
        ) from None


class ContactSets(_ViewMechanics):
    """Ragged collection of contact sets, one set per sample.

    All contacts are packed into one ``(n_contacts_total, d)`` float64 array and a vector of
    ``n_samples + 1`` offsets, so that set ``i`` is ``points[offsets[i]:offsets[i + 1]]``.
    Each contact is a row of ``d`` features, e.g. a 3-D position followed by a 3-D surface
    normal (``d = 6``). Empty sets are allowed.

    Indexing with an integer returns that set as an ``(n_i, d)`` array. Indexing with a slice,
    an integer array or a boolean mask returns a *view*: a new ``ContactSets`` holding the
    selected sets that remembers the dataset it came from (:attr:`source`, :attr:`root`) and
    the global row :attr:`indices` of its sets in it. Because the container exposes
    ``shape == (n_samples,)``, scikit-learn's cross-validation splitters, ``GridSearchCV``
    and ``cross_val_score`` hand such views to estimators, which lets kernel transformers
    reuse Gram matrices computed once for the whole dataset.

    Parameters
    ----------
    points : array-like of shape (n_contacts_total, n_features)
        All contacts, packed set after set.
    offsets : array-like of int of shape (n_samples + 1,)
        Start of each set in ``points``; ``offsets[0] == 0``, non-decreasing,
        ``offsets[-1] == len(points)``.
    metadata : mapping of str to array-like, default=None
        Per-sample information indexed together with the sets, each value with
        ``n_samples`` rows (e.g. ``"origin"`` (n, 3), ``"axis"`` (n, 3),
        ``"rotation"`` (n, 3, 3)).

    Attributes
    ----------
    points : ndarray of shape (n_contacts_total, n_features)
        Packed contacts (float64, C-contiguous).
    offsets : ndarray of shape (n_samples + 1,)
        Set boundaries (int64).
    metadata : dict of str to ndarray
        Per-sample metadata.
    source : str
        Opaque token identifying the dataset this object belongs to; equal for all views of
        one dataset.
    indices : ndarray of shape (n_samples,)
        Global row index of each set in :attr:`root`.
    root : ContactSets
        The full dataset these sets were selected from (``self`` for a dataset that is not a
        view).

    See Also
    --------
    check_contact_sets : Converts the accepted input formats to ``ContactSets``.

    Notes
    -----
    A view pickles its own contacts only, never its root (what process-based joblib or dask
    workers receive is the fold, not the dataset). Unpickled in the same process while its
    root is alive, it is again a view of that root, so the Gram cache still serves it.
    Unpickled anywhere else, it is a dataset of its own: it keeps its global
    :attr:`indices`, and its :attr:`source` token is derived from the root's token and the
    rows it holds, so different rows of one dataset never pass as the same dataset there.

    Examples
    --------
    >>> import numpy as np
    >>> from skcontact import ContactSets
    >>> X = ContactSets.from_list([np.zeros((2, 3)), np.ones((1, 3)), np.empty((0, 3))])
    >>> len(X), X.n_features, X.counts.tolist()
    (3, 3, [2, 1, 0])
    >>> view = X[[2, 0]]
    >>> view.indices.tolist(), view.source == X.source
    ([2, 0], True)
    """

    # Keep NumPy from treating the container as an array-like in mixed operations.
    __array_priority__ = -1

    def __init__(self, points, offsets, metadata=None):
        if np.iscomplexobj(points):
            raise TypeError(
                "points must be real; got a complex array. Pass the real part (or split real and "
                "imaginary parts into separate features) explicitly."
            )
        points = np.ascontiguousarray(points, dtype=np.float64)
        offsets = np.ascontiguousarray(offsets, dtype=np.int64)
        if points.ndim != 2:
            raise ValueError(
                f"points must be a 2-D array (n_contacts_total, n_features), got shape {points.shape}."
            )
        if offsets.ndim != 1 or offsets.size < 1:
            raise ValueError("offsets must be a 1-D array of length n_samples + 1.")
        if offsets[0] != 0 or offsets[-1] != points.shape[0] or np.any(np.diff(offsets) < 0):
            raise ValueError(
                "offsets must start at 0, be non-decreasing and end at len(points) "
                f"({points.shape[0]}); got offsets[0]={offsets[0]}, offsets[-1]={offsets[-1]}."
            )
        _check_finite_rows(points, offsets, "points")
        self._points = points
        self._lazy = None
        self.offsets = offsets
        n = offsets.size - 1
        self.metadata = _check_metadata(metadata, n)
        self.source = _new_token()
        self.indices = np.arange(n, dtype=np.int64)
        self._root = None
        self._root_rows = None

    # ------------------------------------------------------------------ constructors

    @classmethod
    def from_list(cls, sets, metadata=None, n_features=None):
        """Build from a sequence of ``(n_i, d)`` arrays.

        Parameters
        ----------
        sets : sequence of array-like of shape (n_i, n_features)
            One array per sample; ``(0, d)`` arrays (or empty lists when ``n_features`` is
            given) denote empty sets.
        metadata : mapping of str to array-like, default=None
            Per-sample metadata, see :class:`ContactSets`.
        n_features : int, default=None
            Number of features per contact; required only when every set is empty.

        Returns
        -------
        ContactSets
            The packed sets.

        Examples
        --------
        >>> import numpy as np
        >>> from skcontact import ContactSets
        >>> ContactSets.from_list([np.zeros((2, 6))]).counts.tolist()
        [2]
        """
        return check_contact_sets(list(sets), n_features=n_features, metadata=metadata)

    @classmethod
    def from_padded(cls, padded, metadata=None):
        """Build from a NaN-padded ``(n_samples, max_n, d)`` array.

        Rows that are entirely NaN are padding; a row with some but not all values NaN is an
        error.

        Parameters
        ----------
        padded : array-like of shape (n_samples, max_n, n_features)
            Sets padded with rows of NaN.
        metadata : mapping of str to array-like, default=None
            Per-sample metadata.

        Returns
        -------
        ContactSets
            The packed sets.

        Examples
        --------
        >>> import numpy as np
        >>> from skcontact import ContactSets
        >>> arr = np.full((2, 2, 3), np.nan); arr[0, 0] = 1.0
        >>> ContactSets.from_padded(arr).counts.tolist()
        [1, 0]
        """
        return check_contact_sets(np.asarray(padded, dtype=np.float64), metadata=metadata)

    @classmethod
    def from_table(
        cls,
        table,
        sample_ids=None,
        *,
        sample_column="sample",
        feature_columns=None,
        n_samples=None,
        metadata=None,
    ):
        """Build from a long table with one row per contact.

        A pandas DataFrame is read by :func:`skcontact.io.from_dataframe`, with its safe
        defaults: the contact features are the conventionally named columns (``x, y, z``,
        then ``nx, ny, nz`` and so on) unless ``feature_columns`` names them, and every other
        column becomes per-sample metadata, never a feature. String (or any other
        non-position) sample ids number the samples in order of first appearance and are kept
        as metadata ``sample_column`` with their dtype.

        Parameters
        ----------
        table : pandas.DataFrame or array-like of shape (n_contacts_total, n_features)
            The contacts. For a DataFrame, ``sample_column`` holds the sample id of each row
            and ``feature_columns`` the features; a plain array holds the features only.
        sample_ids : array-like of int of shape (n_contacts_total,), default=None
            Sample id of each row when ``table`` is a plain array. Ids must be non-negative
            integers; they are sample positions (ids without rows become empty sets, at most
            ``max(n_rows, 1000)`` of them unless ``n_samples`` is given).
        sample_column : str, default="sample"
            Name of the sample-id column of a DataFrame.
        feature_columns : list of str, default=None
            Feature columns of a DataFrame; default: the conventional names present (an error
            lists the columns when there are none).
        n_samples : int, default=None
            Total number of samples for integer position ids; ids without rows become empty
            sets. Defaults to ``max(id) + 1``.
        metadata : mapping of str to array-like, default=None
            Per-sample metadata (added to the metadata columns of a DataFrame).

        Returns
        -------
        ContactSets
            The packed sets; within a sample the table's row order is kept.

        See Also
        --------
        skcontact.io.from_dataframe : The DataFrame import, with all its options.

        Examples
        --------
        >>> import numpy as np
        >>> from skcontact import ContactSets
        >>> X = ContactSets.from_table(np.eye(3), sample_ids=[1, 1, 0])
        >>> X.counts.tolist()
        [1, 2]
        >>> import pandas as pd
        >>> df = pd.DataFrame({"grasp": ["g1", "g1", "g0"], "x": [0.0, 0.1, 0.2],
        ...                    "y": [0.0] * 3, "z": [0.0] * 3, "label": [1, 1, 0]})
        >>> X = ContactSets.from_table(df, sample_column="grasp")
        >>> X.n_features, X.metadata["grasp"].tolist(), X.metadata["label"].tolist()
        (3, ['g1', 'g0'], [1, 0])
        """
        if hasattr(table, "columns") and hasattr(table, "to_numpy"):
            if sample_ids is not None:
                raise ValueError("Pass sample ids either as sample_ids or as a column, not both.")
            out = _io_hook("from_dataframe")(
                table,
                sample_column=sample_column,
                feature_columns=feature_columns,
                n_samples=n_samples,
            )
            if metadata:
                out = cls(out.points, out.offsets, metadata={**out.metadata, **dict(metadata)})
            return out
        if sample_ids is None:
            raise ValueError("sample_ids is required when table is not a DataFrame.")
        return cls(*_pack_table(table, sample_ids, n_samples), metadata=metadata)

    # ------------------------------------------------------------------ files
    def save(self, path, *, compress=False):
        """Save to a pickle-free ``.npz`` file (see :func:`skcontact.io.save_contact_sets`).

        Parameters
        ----------
        path : str or path-like
            Destination file.
        compress : bool, default=False
            Use ``numpy.savez_compressed``.

        Returns
        -------
        path : str
            The path written.
        """
        return _io_hook("save")(path, self, compress=compress)

    @classmethod
    def load(cls, path):
        """Load a file written by :meth:`save` (see :func:`skcontact.io.load_contact_sets`).

        Parameters
        ----------
        path : str or path-like
            The ``.npz`` file.

        Returns
        -------
        ContactSets
            The sets and their metadata (a new dataset: provenance is not stored).
        """
        return _io_hook("load")(path)

    # ------------------------------------------------------------------ conversions
    def to_list(self):
        """Return the sets as a list of ``(n_i, d)`` arrays (copies).

        Returns
        -------
        list of ndarray
            One array per sample.
        """
        return [self.points[a:b].copy() for a, b in zip(self.offsets[:-1], self.offsets[1:])]

    def to_padded(self, max_contacts=None, fill_value=np.nan):
        """Return a padded ``(n_samples, max_n, d)`` array.

        Parameters
        ----------
        max_contacts : int, default=None
            Padded length; defaults to the largest set. Must not be smaller than it.
        fill_value : float, default=nan
            Value of padding rows.

        Returns
        -------
        ndarray of shape (n_samples, max_contacts, n_features)
            The sets, padded.
        """
        counts = self.counts
        longest = int(counts.max()) if counts.size else 0
        if max_contacts is None:
            max_contacts = longest
        if max_contacts < longest:
            raise ValueError(
                f"max_contacts={max_contacts} is smaller than the largest set ({longest})."
            )
        out = np.full((len(self), max_contacts, self.n_features), fill_value, dtype=np.float64)
        sample = np.repeat(np.arange(len(self)), counts)
        within = np.arange(self.points.shape[0]) - np.repeat(self.offsets[:-1], counts)
        out[sample, within] = self.points
        return out

    def to_table(self):
        """Return the long-table form ``(sample_ids, values)``.

        Returns
        -------
        sample_ids : ndarray of shape (n_contacts_total,)
            Sample index of each contact.
        values : ndarray of shape (n_contacts_total, n_features)
            The contacts.
        """
        return np.repeat(np.arange(len(self), dtype=np.int64), self.counts), self.points.copy()

    @classmethod
    def concatenate(cls, parts):
        """Stack several ``ContactSets`` with equal ``n_features`` into a new dataset.

        Parameters
        ----------
        parts : sequence of ContactSets
            The pieces, in order. Metadata keys present in every part are kept.

        Returns
        -------
        ContactSets
            A new dataset (a new :attr:`source`).
        """
        parts = [check_contact_sets(p) for p in parts]
        if not parts:
            raise ValueError("concatenate needs at least one ContactSets.")
        widths = {p.n_features for p in parts}
        if len(widths) > 1:
            raise ValueError(
                f"Cannot concatenate sets with different n_features: {sorted(widths)}."
            )
        points = np.concatenate([p.points for p in parts])
        counts = np.concatenate([p.counts for p in parts])
        offsets = np.concatenate([[0], np.cumsum(counts)])
        keys = set(parts[0].metadata)
        for p in parts[1:]:
            keys &= set(p.metadata)
        metadata = {k: np.concatenate([p.metadata[k] for p in parts]) for k in sorted(keys)}
        return cls(points, offsets, metadata=metadata)

    def derive(self, points, offsets=None, *, tag, metadata=None):
        """Return new sets computed from these sets, keeping provenance.

        The result has the same :attr:`indices` and a :attr:`source` token derived
        deterministically from this object's token and ``tag``; it is its own root. Prefer
        :meth:`map`, which also gives views of one dataset a shared derived root.

        Parameters
        ----------
        points : array-like of shape (n_contacts_total_new, n_features_new)
            The new packed contacts.
        offsets : array-like of shape (n_samples + 1,), default=None
            New set boundaries; defaults to the current ones.
        tag : str
            Deterministic description of the mapping (e.g. a hash of fitted parameters).
        metadata : mapping, default=None
            New metadata; defaults to the current metadata.

        Returns
        -------
        ContactSets
            The derived sets.
        """
        offsets = self.offsets if offsets is None else offsets
        out = ContactSets(points, offsets, metadata=self.metadata if metadata is None else metadata)
        if len(out) != len(self):
            raise ValueError(
                f"derive must keep the number of samples ({len(self)}), got {len(out)}."
            )
        out.source = _derive_token(self.source, tag)
        out.indices = self.indices.copy()
        return out

    def map(self, func, *, tag):
        """Apply a set-by-set mapping while keeping the link to the source dataset.

        ``func`` receives a ``ContactSets`` and returns ``(points, offsets, metadata)`` for
        the same samples in the same order (``metadata`` may be ``None`` to keep it). When
        this object is a view of a dataset of comparable size, the mapping is applied once to
        the whole root (and remembered in a small bounded cache keyed by ``(source, tag)``),
        and the result is the matching view of the mapped root. Two folds of one dataset
        mapped alike are thus views of one derived dataset, which is what lets a kernel
        downstream reuse a Gram matrix across folds.

        Parameters
        ----------
        func : callable
            ``func(sets) -> (points, offsets, metadata)``; must treat every set independently.
        tag : str
            Deterministic description of ``func`` and everything it depends on (e.g. a
            ``joblib.hash`` of the transformer's fitted parameters).

        Returns
        -------
        ContactSets
            The mapped sets, with derived :attr:`source` and the same :attr:`indices`.
        """

        def apply(sets):
            points, offsets, metadata = func(sets)
            return sets.derive(points, offsets, tag=tag, metadata=metadata)

        if not self.is_view:
            out = apply(self)
            _DERIVED_ROOTS.put((self.source, tag), out)
            return out
        root = self.root
        if len(root) > max(4 * len(self), 10_000):
            # Mapping a huge root for a small view would cost more than it saves.
            return apply(self)
        key = (root.source, tag)
        mapped_root = _DERIVED_ROOTS.get(key)
        if mapped_root is None:
            mapped_root = apply(root)
            _DERIVED_ROOTS.put(key, mapped_root)
        return mapped_root.take(self._root_rows)

    # ------------------------------------------------------------------ properties
    @property
    def root(self):
        """The full dataset these sets are a view of (``self`` if not a view)."""
        return self if self._root is None else self._root

    @property
    def root_rows(self):
        """Positions of these sets in :attr:`root` (``arange(n)`` if not a view)."""
        if self._root_rows is None:
            return np.arange(len(self), dtype=np.int64)
        return self._root_rows

    @property
    def is_view(self):
        """Whether this object is a view of a larger dataset."""
        return self._root is not None

    @property
    def counts(self):
        """Number of contacts in each set, shape ``(n_samples,)``."""
        offsets = self.offsets
        return offsets[1:] - offsets[:-1]  # np.diff, without its overhead per call

    @property
    def points(self):
        """Packed contacts, shape ``(n_contacts_total, n_features)``.

        Views gather their contacts from the parent's array on first access: cross-validation
        hands out many views whose kernel values come from a cached Gram matrix and which
        never need their own copy of the contacts.
        """
        points = self._points
        if points is None:
            base, starts = self._lazy
            counts = self.counts
            gather = np.repeat(starts - self.offsets[:-1], counts) + np.arange(self.offsets[-1])
            points = base[gather]
            self._points, self._lazy = points, None
        return points

    @points.setter
    def points(self, value):
        self._points, self._lazy = value, None

    @property
    def n_features(self):
        """Number of features per contact ``d``."""
        points = self._points if self._points is not None else self._lazy[0]
        return points.shape[1]

    @property
    def n_samples(self):
        """Number of sets."""
        return self.offsets.size - 1

    def __len__(self):
        return self.offsets.size - 1

    def __iter__(self):
        for a, b in zip(self.offsets[:-1], self.offsets[1:]):
            yield self.points[a:b]

    def __repr__(self):
        n = len(self)
        counts = self.counts
        if n:
            stats = f"contacts per set {int(counts.min())}..{int(counts.max())} (mean {counts.mean():.1f})"
        else:
            stats = "no sets"
        meta = f", metadata={sorted(self.metadata)}" if self.metadata else ""
        view = ", view" if self.is_view else ""
        return f"ContactSets(n_samples={n}, n_features={self.n_features}, {stats}{meta}{view})"

    def __eq__(self, other):
        return NotImplemented if not isinstance(other, ContactSets) else self is other

    __hash__ = object.__hash__

    def take(self, rows):
        """Return the view holding the sets at positions ``rows``.

        Parameters
        ----------
        rows : array-like of int
            Positions (may repeat, any order).

        Returns
        -------
        ContactSets
            A view that keeps :attr:`source`, :attr:`root` and the global :attr:`indices`.
        """
        rows = np.asarray(rows, dtype=np.int64)
        counts = self.counts[rows]
        offsets = np.zeros(rows.size + 1, dtype=np.int64)
        np.cumsum(counts, out=offsets[1:])
        base, base_starts = self._base_and_starts()
        starts = base_starts[rows]
        metadata = {k: v[rows] for k, v in self.metadata.items()}
        root_rows = rows if self._root_rows is None else self._root_rows[rows]
        view = ContactSets._make(
            None, offsets, metadata, self.source, self.indices[rows], self.root, root_rows
        )
        if rows.size and np.all(np.diff(rows) == 1) and self._points is not None:
            # Contiguous selection: share memory with the parent.
            view._points = base[starts[0] : starts[0] + offsets[-1]]
        else:
            view._lazy = (base, starts)
        return view


def check_contact_sets(
    X, *, n_features=None, ensure_non_empty=False, metadata=None, name="X", copy=False
):
    """Validate contact-set input and convert it to :class:`ContactSets`.

    The single entry conversion used by every public method of skcontact.

    Parameters
    ----------
    X : ContactSets, sequence of array-like, or ndarray of shape (n_samples, max_n, d)
        The contact sets: a :class:`ContactSets` (returned as is, or copied with
        ``copy=True``); a list or tuple with one ``(n_i, d)`` array per sample (``(0, d)``
        arrays, or empty lists, for empty sets); or a NaN-padded 3-D array whose all-NaN rows
        are padding.
    n_features : int, default=None
        Required number of features per contact (e.g. the value seen in ``fit``).
    ensure_non_empty : bool, default=False
        Raise if ``X`` holds no samples at all.
    metadata : mapping, default=None
        Metadata to attach when ``X`` is not already a ``ContactSets``.
    name : str, default="X"
        Name used in error messages.
    copy : bool, default=False
        Return a copy (with a new source token) of a ``ContactSets`` input.

    Returns
    -------
    ContactSets
        The validated sets.

    Raises
    ------
    TypeError
        If ``X`` is none of the accepted types, or a set is not numeric.
    ValueError
        If a set is not 2-D, its width differs from the others (or from ``n_features``),
        or it contains NaN or infinity; the message names the sample index.

    Examples
    --------
    >>> import numpy as np
    >>> from skcontact.utils import check_contact_sets
    >>> check_contact_sets([np.zeros((2, 3)), np.zeros((0, 3))]).counts.tolist()
    [2, 0]
    """
    if isinstance(X, ContactSets):
        out = X
        if copy:
            out = ContactSets(X.points.copy(), X.offsets.copy(), metadata=dict(X.metadata))
    elif isinstance(X, np.ndarray) and X.dtype != object:
        out = ContactSets(*_pack_padded(X, name), metadata=metadata)
    elif (isinstance(X, Sequence) and not isinstance(X, str | bytes)) or (
        isinstance(X, np.ndarray) and X.dtype == object
    ):
        points, offsets = _pack_sequence(X, name, n_features)
        # Packing checked every set (shape, width, finiteness): build without re-checking,
        # since a control loop calls this for one or a few sets at a time.
        n = offsets.size - 1
        out = ContactSets._make(
            points,
            offsets,
            _check_metadata(metadata, n),
            _new_token(),
            np.arange(n, dtype=np.int64),
            None,
            None,
        )
    else:
        raise TypeError(
            f"{name} must be a ContactSets, a list of (n_i, d) arrays or a NaN-padded "
            f"(n_samples, max_n, d) array; got {type(X).__name__}."
        )
    if ensure_non_empty and len(out) == 0:
        raise ValueError(f"{name} holds no samples; at least one is required.")
    if len(out) and out.n_features == 0:
        raise ValueError(
            f"{name}: sample 0 has contacts with 0 features; every contact needs at least one "
            "feature (e.g. a 3-D position, shape (n_i, 3))."
        )
    if n_features is not None and len(out) and out.n_features != n_features:
        raise ValueError(
            f"{name} has contacts with {out.n_features} features, but {n_features} are expected "
            "(as seen in fit)."
        )
    return out
