"""Parsing and checking contact-set input into packed ``(points, offsets)`` arrays.

The conversions from a list of ``(n_i, d)`` arrays, a NaN-padded ``(n_samples, max_n, d)``
array and a long table (features plus a sample id per row), and the checks on points and
metadata that every construction applies. Nothing here builds a container: it sits below
:mod:`skcontact._contact_sets` (which wraps the arrays in a ``ContactSets``), so the container
and its validation function import it and it imports neither (only the view mechanics
below both, to recognise a ``ContactSets`` inside a list).
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from ._contact_views import _ViewMechanics


def _check_dense_ids(n, n_rows, what):
    """Refuse sample ids that would create far more empty sets than the table has rows.

    Non-negative integer ids are sample positions; ids missing from the table become empty
    sets. A single row with id 50,000,000 would otherwise build 50 M empty sets, so the number
    of implied empty sets is limited to ``max(n_rows, 1000)`` unless ``n_samples`` is given.
    """
    if n - n_rows > max(n_rows, 1000):
        raise ValueError(
            f"{what} go up to {n - 1} but the table has only {n_rows} rows: as positions they "
            f"would create at least {n - n_rows} empty sets. Pass n_samples={n} if that is "
            "intended, or use skcontact.io.from_dataframe(..., ids='labels') to number the "
            "samples in order of first appearance (keeping the ids as metadata)."
        )


def _check_metadata(metadata, n):
    if metadata is None:
        return {}
    if not isinstance(metadata, Mapping):
        raise TypeError(
            f"metadata must be a mapping of name -> array, got {type(metadata).__name__}."
        )
    out = {}
    for name, value in metadata.items():
        arr = np.asarray(value)
        if arr.ndim == 0 or arr.shape[0] != n:
            raise ValueError(
                f"metadata[{name!r}] must have one row per sample ({n}), got shape {arr.shape}."
            )
        if arr.dtype == object:
            raise TypeError(f"metadata[{name!r}] must be a numeric or string array, not object.")
        out[str(name)] = arr
    return out


def _check_finite_rows(points, offsets, name):
    finite = np.isfinite(points).all(axis=1)
    if not finite.all():
        row = int(np.flatnonzero(~finite)[0])
        sample = int(np.searchsorted(offsets, row, side="right") - 1)
        raise ValueError(
            f"{name}: sample {sample} contains a non-finite value (NaN or inf) in contact "
            f"{row - int(offsets[sample])}."
        )


def _pack_table(table, sample_ids, n_samples):
    """Pack a plain ``(n_contacts_total, d)`` table with a sample id per row (``from_table``)."""
    values = np.asarray(table, dtype=np.float64)
    ids = np.asarray(sample_ids)
    if values.ndim != 2:
        raise ValueError(f"table must be 2-D (one row per contact), got shape {values.shape}.")
    if ids.shape != (values.shape[0],):
        raise ValueError(
            f"sample_ids must have one entry per row ({values.shape[0]}), got shape {ids.shape}."
        )
    if ids.size and (
        not np.all(np.isfinite(ids.astype(np.float64)))
        or np.any(ids.astype(np.float64) != np.round(ids.astype(np.float64)))
        or ids.min() < 0
    ):
        raise ValueError("sample ids must be non-negative integers.")
    ids = ids.astype(np.int64)
    n = int(ids.max()) + 1 if ids.size else 0
    if n_samples is not None:
        if n_samples < n:
            raise ValueError(f"n_samples={n_samples} is smaller than the largest id + 1 ({n}).")
        n = int(n_samples)
    else:
        _check_dense_ids(n, ids.size, "sample_ids")
    order = np.argsort(ids, kind="stable")
    counts = np.bincount(ids, minlength=n)
    offsets = np.concatenate([[0], np.cumsum(counts)])
    bad = ~np.all(np.isfinite(values), axis=1)
    if np.any(bad):
        row = int(np.flatnonzero(bad)[0])
        raise ValueError(
            f"sample {int(ids[row])}: contact in table row {row} contains a non-finite value."
        )
    return values[order], offsets


def _pack_padded(X, name):
    """Pack a NaN-padded ``(n_samples, max_n, d)`` array; all-NaN rows are padding."""
    if not np.issubdtype(X.dtype, np.number) and X.dtype != bool:
        raise TypeError(f"{name} must hold numbers, got dtype {X.dtype}.")
    if X.dtype.kind == "c":
        imag = np.nan_to_num(X.imag).reshape(X.shape[0], -1) != 0 if X.ndim >= 1 else None
        sample = int(np.flatnonzero(imag.any(axis=1))[0]) if imag is not None and imag.any() else 0
        raise TypeError(
            f"{name}: sample {sample} is complex (dtype {X.dtype}); contacts must be real. Pass "
            "the real part explicitly (X.real) if the imaginary part is meaningless."
        )
    if X.ndim == 2:
        raise ValueError(
            f"{name} is a 2-D array of shape {X.shape}; contact sets need a NaN-padded 3-D array "
            "(n_samples, max_n, d), a list of (n_i, d) arrays or a ContactSets. For a single set "
            "use [X]; for a long table use ContactSets.from_table."
        )
    if X.ndim != 3:
        raise ValueError(
            f"{name} must be a NaN-padded (n_samples, max_n, d) array, got shape {X.shape}."
        )
    X = X.astype(np.float64, copy=False)
    nan = np.isnan(X)
    pad = nan.all(axis=2)
    partial = nan.any(axis=2) & ~pad
    if partial.any():
        sample, row = map(int, np.argwhere(partial)[0])
        raise ValueError(
            f"{name}: sample {sample} has a contact (row {row}) with some but not all values NaN."
        )
    keep = ~pad
    inf = ~np.isfinite(np.where(nan, 0.0, X)).all(axis=2)
    if inf.any():
        sample, row = map(int, np.argwhere(inf)[0])
        raise ValueError(f"{name}: sample {sample} contains an infinite value in contact {row}.")
    counts = keep.sum(axis=1)
    offsets = np.concatenate([[0], np.cumsum(counts)]).astype(np.int64)
    return X[keep], offsets


def _pack_sequence(X, name, n_features):
    """Pack a sequence of ``(n_i, d)`` arrays (empty lists are empty sets of the common width)."""
    arrays = []
    width = n_features
    width_from = "n_features" if n_features is not None else None
    pending_empty = []
    for i, item in enumerate(X):
        if isinstance(item, _ViewMechanics):  # a ContactSets
            raise TypeError(f"{name}: sample {i} is a ContactSets; use ContactSets.concatenate.")
        if type(item) is np.ndarray and item.dtype == np.float64 and item.ndim == 2:
            # The common case (float64 arrays): no conversion, and complex is impossible.
            arr = item
        elif np.iscomplexobj(item):
            raise TypeError(
                f"{name}: sample {i} is complex; contacts must be real. Pass the real part "
                "explicitly (np.real(sample)) if the imaginary part is meaningless."
            )
        else:
            try:
                arr = np.asarray(item, dtype=np.float64)
            except (TypeError, ValueError) as exc:
                raise TypeError(
                    f"{name}: sample {i} cannot be converted to a numeric (n_i, d) array ({exc})."
                ) from None
        if arr.ndim == 1 and arr.size == 0:
            pending_empty.append(i)
            arrays.append(None)
            continue
        if arr.ndim != 2:
            raise ValueError(
                f"{name}: sample {i} must be a 2-D (n_contacts, n_features) array, got shape "
                f"{arr.shape}. A single contact is an array of shape (1, d)."
            )
        if width is None:
            width, width_from = arr.shape[1], f"sample {i}"
        elif arr.shape[1] != width:
            raise ValueError(
                f"{name}: sample {i} has contacts with {arr.shape[1]} features, but {width_from} "
                f"has {width}; all sets must have the same number of features."
            )
        if not np.isfinite(arr).all():
            row = int(np.flatnonzero(~np.isfinite(arr).all(axis=1))[0])
            raise ValueError(
                f"{name}: sample {i} contains a non-finite value (NaN or inf) in contact {row}."
            )
        arrays.append(arr)
    if width is None:
        if X and n_features is None:
            raise ValueError(
                f"{name}: every set is empty and has no width; pass (0, d) arrays or n_features."
            )
        width = 0 if n_features is None else n_features
    for i in pending_empty:
        arrays[i] = np.empty((0, width))
    offsets = np.zeros(len(arrays) + 1, dtype=np.int64)
    # A copy even for one set: the contact sets never share memory with the caller's arrays.
    if len(arrays) == 1:  # one candidate in a control loop: skip the list conversions
        offsets[1] = arrays[0].shape[0]
        return arrays[0].copy(), offsets
    np.cumsum([a.shape[0] for a in arrays], out=offsets[1:])
    points = np.concatenate(arrays) if arrays else np.empty((0, width))
    return points, offsets
