"""Long-table (one row per contact) conversions: pandas DataFrames and Parquet files.

CSV files, which add a typed header line to the same layout, live in :mod:`skcontact.io._csv`.

Table layout
------------
One row per contact: a sample-id column (default ``"sample"``), the contact features (default
names ``x, y, z`` for positions, then ``nx, ny, nz`` for normals, ``fx, fy, fz`` for forces and
``tx, ty, tz`` for torques; ``f0, f1, ...`` for other widths), and per-sample metadata repeated
on each row of its sample, in columns named ``"meta:<name>"`` (1-D metadata) or
``"meta:<name>[i,j]"`` (one column per entry of higher-dimensional metadata such as a
``(3, 3)`` rotation). A 1-D metadata name that itself ends in ``"]"`` (``"x[0]"``) is written
with a trailing ``"[]"`` (``"meta:x[0][]"``), so that it never reads back as an entry of an
array ``x``. An empty set is written as one row whose features are all NaN, so that
the sample and its metadata survive a round trip; :func:`from_dataframe` reads such rows back
as empty sets.
"""

from __future__ import annotations

import re

import numpy as np

from .._contact_input import _check_dense_ids
from .._contact_sets import ContactSets, check_contact_sets
from .._optional import import_optional

__all__ = [
    "conventional_feature_columns",
    "default_feature_columns",
    "from_dataframe",
    "read_contacts_parquet",
    "to_dataframe",
    "write_contacts_parquet",
]

META_PREFIX = "meta:"
_INDEXED = re.compile(r"^(?P<name>.*)\[(?P<index>\d+(?:,\d+)*)\]$")
_BLOCKS = (("x", "y", "z"), ("nx", "ny", "nz"), ("fx", "fy", "fz"), ("tx", "ty", "tz"))


def _import_pandas():
    return import_optional("pandas", extra="io", purpose="Reading and writing contact tables")


def _require_pyarrow():
    import_optional("pyarrow", extra="io", purpose="Parquet files")


def default_feature_columns(n_features):
    """Default column names for contacts with ``n_features`` features.

    Widths 3, 6, 9 and 12 get position, normal, force and torque names (``x, y, z, nx, ny,
    nz, fx, fy, fz, tx, ty, tz``); any other width gets ``f0, f1, ...``.

    Parameters
    ----------
    n_features : int
        Number of features per contact.

    Returns
    -------
    list of str
        The column names.

    Examples
    --------
    >>> from skcontact.io import default_feature_columns
    >>> default_feature_columns(6)
    ['x', 'y', 'z', 'nx', 'ny', 'nz']
    >>> default_feature_columns(2)
    ['f0', 'f1']
    """
    n_features = int(n_features)
    if n_features in (3, 6, 9, 12):
        return [c for block in _BLOCKS[: n_features // 3] for c in block]
    return [f"f{j}" for j in range(n_features)]


def to_dataframe(X, columns=None, *, sample_column="sample", metadata=True, keep_empty=True):
    """Convert contact sets to a long :class:`pandas.DataFrame`, one row per contact.

    Parameters
    ----------
    X : ContactSets, list of array-like of shape (n_i, d) or ndarray (n, max_n, d)
        The contact sets.
    columns : list of str, default=None
        Names of the ``d`` feature columns; default :func:`default_feature_columns`.
    sample_column : str, default="sample"
        Name of the sample-index column (values ``0 .. n_samples - 1``).
    metadata : bool, default=True
        Add per-sample metadata as ``"meta:<name>"`` / ``"meta:<name>[i,j]"`` columns
        (values repeated on every row of the sample).
    keep_empty : bool, default=True
        Write one all-NaN feature row for each empty set, so that :func:`from_dataframe`
        restores it (with its metadata). With ``False`` empty sets have no rows.

    Returns
    -------
    pandas.DataFrame
        Columns ``[sample_column, *columns, *metadata columns]``.

    See Also
    --------
    from_dataframe : The inverse.

    Examples
    --------
    >>> import numpy as np
    >>> from skcontact import ContactSets
    >>> from skcontact.io import to_dataframe
    >>> X = ContactSets.from_list([np.ones((2, 3)), np.empty((0, 3))], metadata={"y": [1, 0]})
    >>> to_dataframe(X)
       sample    x    y    z  meta:y
    0       0  1.0  1.0  1.0       1
    1       0  1.0  1.0  1.0       1
    2       1  NaN  NaN  NaN       0
    """
    pd = _import_pandas()
    X = check_contact_sets(X)
    d = X.n_features
    if columns is None:
        columns = default_feature_columns(d)
    columns = [str(c) for c in columns]
    if len(columns) != d:
        raise ValueError(f"columns has {len(columns)} names but the contacts have {d} features.")
    if len(set(columns)) != d or sample_column in columns:
        raise ValueError(
            f"feature column names must be distinct and differ from {sample_column!r}; "
            f"got {columns}."
        )
    counts = X.counts
    rows_per_sample = np.where(counts == 0, 1, counts) if keep_empty else counts
    sample = np.repeat(np.arange(len(X), dtype=np.int64), rows_per_sample)
    starts = np.concatenate([[0], np.cumsum(rows_per_sample)])[:-1]
    within = np.arange(sample.size) - np.repeat(starts, rows_per_sample)
    real = within < np.repeat(counts, rows_per_sample)
    values = np.full((sample.size, d), np.nan)
    values[real] = X.points
    data = {sample_column: sample}
    data.update({c: values[:, j] for j, c in enumerate(columns)})
    if metadata:
        for name, arr in X.metadata.items():
            arr = np.asarray(arr)
            if arr.ndim == 1:
                data[META_PREFIX + _escape_plain(name)] = arr[sample]
                continue
            for index in np.ndindex(*arr.shape[1:]):
                label = ",".join(map(str, index))
                data[f"{META_PREFIX}{name}[{label}]"] = arr[(sample, *index)]
    return pd.DataFrame(data)


def _escape_plain(name):
    """Column label of 1-D metadata ``name``: a trailing ``"[]"`` keeps ``"x[0]"`` from reading
    back as entry 0 of an array ``x`` (and ``"a[]"`` from losing its brackets)."""
    return name + "[]" if name.endswith("]") else name


def _is_numeric_dtype(pd, dtype):
    return pd.api.types.is_numeric_dtype(dtype) or pd.api.types.is_bool_dtype(dtype)


def _column_values(pd, series):
    """A metadata column as a plain NumPy array (strings as fixed-width unicode)."""
    if isinstance(series.dtype, pd.DatetimeTZDtype):
        raise TypeError(
            f"column {series.name!r} holds time-zone-aware datetimes, which NumPy metadata cannot "
            "keep exactly; convert them first, e.g. df[col].dt.tz_convert(None)."
        )
    if pd.api.types.is_datetime64_dtype(series.dtype) or pd.api.types.is_timedelta64_dtype(
        series.dtype
    ):
        return series.to_numpy()
    if _is_numeric_dtype(pd, series.dtype):
        if series.isna().any() and not (
            pd.api.types.is_float_dtype(series.dtype) or pd.api.types.is_complex_dtype(series.dtype)
        ):
            return series.to_numpy(dtype=np.float64, na_value=np.nan)
        return series.to_numpy()
    if len(series) == 0 and series.dtype == object:
        return np.empty(0)  # an empty untyped column (e.g. from a CSV without rows)
    missing = series.isna().to_numpy()
    raw = series.to_numpy(dtype=object)
    present = [v for v, m in zip(raw, missing) if not m]
    if present and all(isinstance(v, bytes) for v in present):
        return np.array([b"" if m else v for v, m in zip(raw, missing)], dtype=bytes)
    return np.array(["" if m else str(v) for v, m in zip(raw, missing)], dtype=str)


def _group_metadata_columns(columns):
    """Map metadata columns to ``name -> (shape, [(index, column), ...])``."""
    groups = {}
    for col in columns:
        label = str(col)
        prefixed = label.startswith(META_PREFIX)
        name = label[len(META_PREFIX) :] if prefixed else label
        match = _INDEXED.match(name) if prefixed else None
        if prefixed and name.endswith("[]"):
            key, index = name[:-2], ()  # an escaped plain name, see _escape_plain
        elif match:
            key = match["name"]
            index = tuple(int(i) for i in match["index"].split(","))
        else:
            key, index = name, ()
        groups.setdefault(key, []).append((index, col))
    out = {}
    for key, entries in groups.items():
        ndims = {len(index) for index, _ in entries}
        if len(ndims) != 1 or (() in [i for i, _ in entries] and len(entries) > 1):
            raise ValueError(
                f"metadata {key!r}: columns {[c for _, c in entries]} mix indexed and plain names."
            )
        if entries[0][0] == ():
            out[key] = ((), entries)
            continue
        shape = tuple(max(index[k] for index, _ in entries) + 1 for k in range(ndims.pop()))
        if len(entries) != int(np.prod(shape)) or len({i for i, _ in entries}) != len(entries):
            raise ValueError(
                f"metadata {key!r}: indexed columns {[c for _, c in entries]} do not form a full "
                f"array of shape {shape}."
            )
        out[key] = (shape, entries)
    return out


def _per_sample(values, ids, n, column):
    """One value per sample from a column repeated on every row of its sample."""
    first = np.full(n, -1, dtype=np.int64)
    uniq, first_row = np.unique(ids, return_index=True)
    first[uniq] = first_row
    present = first >= 0
    ref = values[first[ids]]
    same = ref == values
    if values.dtype.kind in "fc":
        same |= np.isnan(ref) & np.isnan(values)
    elif values.dtype.kind in "mM":
        same |= np.isnat(ref) & np.isnat(values)
    if not np.all(same):
        row = int(np.flatnonzero(~same)[0])
        raise ValueError(
            f"sample {int(ids[row])}: metadata column {column!r} is not constant within the "
            f"sample (row {row} has {values[row]!r}, its first row {ref[row]!r}); metadata is "
            "per sample, per-contact values belong in feature_columns."
        )
    if np.all(present):
        return values[first]
    if values.dtype.kind in "US":
        out = np.zeros(n, dtype=values.dtype)
    elif values.dtype.kind in "mM":
        out = np.full(
            n, np.datetime64("NaT") if values.dtype.kind == "M" else np.timedelta64("NaT")
        )
        out = out.astype(values.dtype)
    elif values.dtype.kind in "fc":
        out = np.full(n, np.nan, dtype=values.dtype)
    else:
        out = np.full(n, np.nan)
    out[present] = values[first[present]]
    return out


def conventional_feature_columns(columns):
    """The conventional contact-feature columns present in a table, or ``None``.

    Positions ``x, y, z``, followed by as many of the blocks ``nx, ny, nz`` (normals),
    ``fx, fy, fz`` (forces) and ``tx, ty, tz`` (torques) as are present in that order
    (the names :func:`default_feature_columns` writes); failing that, ``f0, f1, ...``
    as far as they go.

    Parameters
    ----------
    columns : iterable of str
        The table's column names.

    Returns
    -------
    list of str or None
        The feature columns, in order, or ``None`` when the table has neither ``x, y, z``
        nor ``f0``.

    Examples
    --------
    >>> from skcontact.io import conventional_feature_columns
    >>> conventional_feature_columns(["grasp", "x", "y", "z", "nx", "ny", "nz", "label"])
    ['x', 'y', 'z', 'nx', 'ny', 'nz']
    >>> conventional_feature_columns(["grasp", "px", "py"]) is None
    True
    """
    present = set(columns)
    found = []
    for block in _BLOCKS:
        if not present.issuperset(block):
            break
        found.extend(block)
    if found:
        return found
    j = 0
    while f"f{j}" in present:
        found.append(f"f{j}")
        j += 1
    return found or None


def _default_features(columns, sample_column):
    found = conventional_feature_columns(c for c in columns if c != sample_column)
    if found is None:
        raise ValueError(
            "the table has none of the conventional feature columns (x, y, z[, nx, ny, nz, ...] "
            f"or f0, f1, ...); its columns are {columns}. Name the contact features with "
            "feature_columns=[...]; every other column is read as per-sample metadata."
        )
    return found


def _sample_positions(pd, raw_ids, ids_mode, n_samples, sample_column):
    """``(ids, n, id_metadata)``: each row's sample position and the ids to keep, if any."""
    missing = raw_ids.isna().to_numpy()
    if missing.any():
        raise ValueError(f"table row {int(np.flatnonzero(missing)[0])} has no sample id.")
    ids_float = None
    if len(raw_ids) == 0 or (
        pd.api.types.is_numeric_dtype(raw_ids.dtype)
        and not pd.api.types.is_bool_dtype(raw_ids.dtype)
        and not pd.api.types.is_complex_dtype(raw_ids.dtype)
    ):
        ids_float = raw_ids.to_numpy(dtype=np.float64)
    # Positions are non-negative integers an int64 holds exactly (inf or 1e300 are labels).
    positions = ids_float is not None and (
        ids_float.size == 0
        or (
            np.all(ids_float >= 0)
            and np.all(ids_float < 2.0**53)
            and np.all(ids_float == np.round(ids_float))
        )
    )
    if ids_mode == "positions" and not positions:
        raise ValueError(
            f"ids='positions' needs non-negative integer sample ids in column {sample_column!r}; "
            "use ids='labels' (or 'auto') for other ids."
        )
    if positions and ids_mode != "labels":
        ids = ids_float.astype(np.int64)
        n = int(ids.max()) + 1 if ids.size else 0
        if n_samples is not None:
            if n_samples < n:
                raise ValueError(
                    f"n_samples={n_samples} is smaller than the largest sample id + 1 ({n})."
                )
            n = int(n_samples)
        else:
            _check_dense_ids(n, ids.size, f"the integer sample ids in column {sample_column!r}")
        return ids, n, None
    if n_samples is not None:
        raise ValueError(
            "n_samples applies only to non-negative integer sample ids used as positions; "
            "other ids are numbered in order of first appearance."
        )
    codes, _ = pd.factorize(raw_ids, sort=False)
    ids = np.asarray(codes, dtype=np.int64)
    # Codes count up in order of first appearance, so the first row of each code, in code
    # order, holds the samples' original ids (with their original dtype).
    _, first = np.unique(ids, return_index=True)
    id_metadata = _column_values(pd, raw_ids.iloc[first].reset_index(drop=True))
    return ids, int(first.size), id_metadata


def from_dataframe(
    df,
    *,
    sample_column="sample",
    feature_columns=None,
    metadata_columns=None,
    n_samples=None,
    ids="auto",
):
    """Build contact sets from a long :class:`pandas.DataFrame`, one row per contact.

    The defaults are safe for users' own tables: only named (or conventionally named)
    columns become contact features; every other column is per-sample metadata, so a
    ``label`` column never silently becomes a feature.

    Parameters
    ----------
    df : pandas.DataFrame
        The table. Rows of one sample keep their order.
    sample_column : str, default="sample"
        Column holding each row's sample id. Any hashable ids work.
    feature_columns : list of str, default=None
        Contact feature columns, in order. They must be numeric. Default: the conventional
        names when present (``x, y, z``, then ``nx, ny, nz``, ``fx, fy, fz``, ``tx, ty, tz``
        as present, see :func:`conventional_feature_columns`; else ``f0, f1, ...``);
        without them a ``ValueError`` lists the columns and asks for ``feature_columns``.
    metadata_columns : list of str, default=None
        Per-sample columns (constant within a sample) to store as metadata. Default: every
        column that is neither the sample column nor a feature column. Columns named
        ``"meta:<name>"`` (as written by :func:`to_dataframe`) lose the prefix, and
        ``"meta:<name>[i,j]"`` columns are reassembled into one array per name; other
        columns keep their names verbatim. Dtypes are kept (ints of any width, floats,
        booleans, complex, datetimes); strings become fixed-width unicode arrays and bytes
        fixed-width bytes arrays. Samples without rows get NaN (numbers), NaT (datetimes)
        or ``""`` (strings). With an explicit list, the columns not named are ignored.
    n_samples : int, default=None
        Total number of samples when the ids are positions (default ``max(id) + 1``).
    ids : {"auto", "labels", "positions"}, default="auto"
        How sample ids map to samples. ``"labels"``: samples are numbered in order of first
        appearance of their id, and the original ids (with their dtype) are stored as
        metadata ``sample_column``. ``"positions"``: ids are non-negative integer sample
        positions, ids without rows become empty sets (the layout :func:`to_dataframe`
        writes). ``"auto"``: positions for non-negative integer ids, labels otherwise
        (strings, negative or fractional numbers). Positions that would create more than
        ``max(n_rows, 1000)`` empty sets are refused unless ``n_samples`` is given.

    Returns
    -------
    ContactSets
        The sets. A row whose features are all NaN marks a sample without contacts (see
        :func:`to_dataframe`); a row with only some NaN features is an error.

    Raises
    ------
    ValueError
        If a column is missing, no feature column is named or conventional, a feature
        column is not numeric, a sample id is missing, a contact is partly NaN or infinite,
        a metadata column varies within a sample, or integer ids would create a huge number
        of empty sets; the message names the sample and the column.
    TypeError
        If ``df`` is not a DataFrame, or a column holds values that metadata cannot keep
        exactly (time-zone-aware datetimes).

    See Also
    --------
    to_dataframe : The inverse.
    skcontact.ContactSets.from_table : The same import as a ``ContactSets`` constructor.

    Examples
    --------
    >>> import pandas as pd
    >>> from skcontact.io import from_dataframe
    >>> df = pd.DataFrame({"trial": ["b", "a", "b"], "x": [0.0, 1.0, 2.0],
    ...                    "y": [0.0, 0.0, 0.0], "z": [0.0, 0.5, 0.0], "label": [1, 0, 1]})
    >>> X = from_dataframe(df, sample_column="trial")
    >>> X.n_features, X.counts.tolist()
    (3, [2, 1])
    >>> X.metadata["trial"].tolist(), X.metadata["label"].tolist()
    (['b', 'a'], [1, 0])
    """
    pd = _import_pandas()
    if not isinstance(df, pd.DataFrame):
        raise TypeError(f"df must be a pandas DataFrame, got {type(df).__name__}.")
    if ids not in ("auto", "labels", "positions"):
        raise ValueError(f"ids must be 'auto', 'labels' or 'positions', got {ids!r}.")
    columns = list(df.columns)
    if sample_column not in columns:
        raise ValueError(f"table has no sample-id column {sample_column!r}; columns: {columns}.")
    if feature_columns is None:
        feature_columns = _default_features(columns, sample_column)
    else:
        feature_columns = list(feature_columns)
    if metadata_columns is None:
        metadata_columns = [c for c in columns if c != sample_column and c not in feature_columns]
    else:
        metadata_columns = list(metadata_columns)
    for col in [*feature_columns, *metadata_columns]:
        if col not in columns:
            raise ValueError(f"table has no column {col!r}; columns: {columns}.")
    if not feature_columns:
        raise ValueError("feature_columns is empty; name at least one contact feature column.")
    for col in feature_columns:
        dtype = df[col].dtype
        if len(df) and (not _is_numeric_dtype(pd, dtype) or pd.api.types.is_complex_dtype(dtype)):
            raise ValueError(
                f"feature column {col!r} has dtype {dtype}, not real numbers; pass it in "
                "metadata_columns (per-sample values) or leave it out of feature_columns."
            )

    ids_, n, id_metadata = _sample_positions(pd, df[sample_column], ids, n_samples, sample_column)
    values = df[feature_columns].to_numpy(dtype=np.float64, na_value=np.nan)
    nan = np.isnan(values)
    placeholder = nan.all(axis=1)
    partial = nan.any(axis=1) & ~placeholder
    if partial.any():
        row = int(np.flatnonzero(partial)[0])
        raise ValueError(
            f"sample {int(ids_[row])}: contact in table row {row} has some but not all features "
            "NaN (an all-NaN row marks an empty set)."
        )

    metadata = {}
    for name, (shape, entries) in _group_metadata_columns(metadata_columns).items():
        parts = {
            index: _per_sample(_column_values(pd, df[col]), ids_, n, col) for index, col in entries
        }
        if shape == ():
            metadata[name] = parts[()]
            continue
        try:
            dtype = np.result_type(*[p.dtype for p in parts.values()])
        except TypeError:
            raise ValueError(
                f"metadata {name!r}: columns {[c for _, c in entries]} mix strings and numbers."
            ) from None
        arr = np.empty((n, *shape), dtype=dtype)
        for index, part in parts.items():
            arr[(slice(None), *index)] = part
        metadata[name] = arr
    if id_metadata is not None:
        metadata.setdefault(str(sample_column), id_metadata)
    keep = ~placeholder
    return ContactSets.from_table(
        values[keep], sample_ids=ids_[keep], n_samples=n, metadata=metadata
    )


_PARQUET_UNITS = "skcontact_time_units"


def write_contacts_parquet(path, X, columns=None, *, sample_column="sample", metadata=True):
    """Write contact sets to a Parquet file (long-table layout of :func:`to_dataframe`).

    Requires ``pyarrow``. Parquet keeps dtypes natively (ints and floats of every width,
    booleans, strings, bytes, datetimes); complex metadata is refused.

    Parameters
    ----------
    path : str, path-like or file-like
        Destination.
    X : ContactSets, list of array-like of shape (n_i, d) or ndarray (n, max_n, d)
        The contact sets.
    columns : list of str, default=None
        Feature column names; default :func:`default_feature_columns`.
    sample_column : str, default="sample"
        Name of the sample-index column.
    metadata : bool, default=True
        Write per-sample metadata columns.

    See Also
    --------
    read_contacts_parquet : The inverse.

    Examples
    --------
    >>> import numpy as np
    >>> from skcontact.io import read_contacts_parquet, write_contacts_parquet
    >>> path = getfixture("tmp_path") / "contacts.parquet"  # doctest: +SKIP
    >>> write_contacts_parquet(path, [np.zeros((2, 3))])  # doctest: +SKIP
    >>> read_contacts_parquet(path).counts.tolist()  # doctest: +SKIP
    [2]
    """
    _import_pandas()
    _require_pyarrow()
    df = to_dataframe(X, columns, sample_column=sample_column, metadata=metadata)
    for col in df.columns:
        if getattr(df[col].dtype, "kind", "O") == "c":
            raise TypeError(
                f"column {col!r} is complex, which Parquet cannot store; write the data with "
                "skcontact.io.save_contact_sets (.npz), or store real and imaginary parts as "
                "two metadata arrays."
            )
    # Parquet has no second-resolution times: remember NumPy's units, restored on reading.
    df.attrs[_PARQUET_UNITS] = {
        str(col): np.dtype(df[col].dtype).str
        for col in df.columns
        if getattr(df[col].dtype, "kind", "O") in "mM"
    }
    df.to_parquet(path, index=False, engine="pyarrow")


def read_contacts_parquet(
    path,
    *,
    sample_column="sample",
    feature_columns=None,
    metadata_columns=None,
    n_samples=None,
    ids="auto",
):
    """Read contact sets from a long-table Parquet file. Requires ``pyarrow``.

    Parameters
    ----------
    path : str, path-like or file-like
        The Parquet file.
    sample_column, feature_columns, metadata_columns, n_samples, ids
        As in :func:`from_dataframe`.

    Returns
    -------
    ContactSets
        The sets.

    See Also
    --------
    write_contacts_parquet : Writes such files.

    Examples
    --------
    >>> import numpy as np
    >>> from skcontact.io import read_contacts_parquet, write_contacts_parquet
    >>> path = getfixture("tmp_path") / "contacts.parquet"  # doctest: +SKIP
    >>> write_contacts_parquet(path, [np.zeros((1, 3)), np.ones((2, 3))])  # doctest: +SKIP
    >>> read_contacts_parquet(path).counts.tolist()  # doctest: +SKIP
    [1, 2]
    """
    pd = _import_pandas()
    _require_pyarrow()
    df = pd.read_parquet(path, engine="pyarrow")
    units = df.attrs.get(_PARQUET_UNITS)
    if isinstance(units, dict):
        for col, spec in units.items():
            if col in df.columns and isinstance(spec, str) and spec[1:2] in ("m", "M"):
                df[col] = pd.Series(df[col].to_numpy().astype(spec), index=df.index)
    return from_dataframe(
        df,
        sample_column=sample_column,
        feature_columns=feature_columns,
        metadata_columns=metadata_columns,
        n_samples=n_samples,
        ids=ids,
    )
