"""Long-table (one row per contact) conversions: pandas DataFrames, CSV and Parquet files.

Table layout
------------
One row per contact: a sample-id column (default ``"sample"``), the contact features (default
names ``x, y, z`` for positions, then ``nx, ny, nz`` for normals, ``fx, fy, fz`` for forces and
``tx, ty, tz`` for torques; ``f0, f1, ...`` for other widths), and per-sample metadata repeated
on each row of its sample, in columns named ``"meta:<name>"`` (1-D metadata) or
``"meta:<name>[i,j]"`` (one column per entry of higher-dimensional metadata such as a
``(3, 3)`` rotation). An empty set is written as one row whose features are all NaN, so that
the sample and its metadata survive a round trip; :func:`from_dataframe` reads such rows back
as empty sets.
"""

from __future__ import annotations

import re

import numpy as np

from .._contact_sets import ContactSets, check_contact_sets
from .._optional import import_optional

__all__ = [
    "default_feature_columns",
    "from_dataframe",
    "read_contacts_csv",
    "read_contacts_parquet",
    "to_dataframe",
    "write_contacts_csv",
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
                data[META_PREFIX + name] = arr[sample]
                continue
            for index in np.ndindex(*arr.shape[1:]):
                label = ",".join(map(str, index))
                data[f"{META_PREFIX}{name}[{label}]"] = arr[(sample, *index)]
    return pd.DataFrame(data)


def _is_numeric_dtype(pd, dtype):
    return pd.api.types.is_numeric_dtype(dtype) or pd.api.types.is_bool_dtype(dtype)


def _column_values(pd, series):
    """A metadata column as a plain NumPy array (strings as fixed-width unicode)."""
    if _is_numeric_dtype(pd, series.dtype):
        if series.isna().any() and not pd.api.types.is_float_dtype(series.dtype):
            return series.to_numpy(dtype=np.float64, na_value=np.nan)
        return series.to_numpy()
    if len(series) == 0 and series.dtype == object:
        return np.empty(0)  # an empty untyped column (e.g. from a CSV without rows)
    missing = series.isna().to_numpy()
    raw = series.to_numpy(dtype=object)
    return np.array(["" if m else str(v) for v, m in zip(raw, missing)], dtype=str)


def _group_metadata_columns(columns):
    """Map metadata columns to ``name -> (shape, [(index, column), ...])``."""
    groups = {}
    for col in columns:
        label = str(col)
        prefixed = label.startswith(META_PREFIX)
        name = label[len(META_PREFIX) :] if prefixed else label
        match = _INDEXED.match(name) if prefixed else None
        if match:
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
    else:
        out = np.full(n, np.nan)
    out[present] = values[first[present]]
    return out


def from_dataframe(
    df,
    *,
    sample_column="sample",
    feature_columns=None,
    metadata_columns=None,
    n_samples=None,
):
    """Build contact sets from a long :class:`pandas.DataFrame`, one row per contact.

    Parameters
    ----------
    df : pandas.DataFrame
        The table. Rows of one sample keep their order.
    sample_column : str, default="sample"
        Column holding each row's sample id. Non-negative integer ids are sample positions
        (ids without rows become empty sets, as in :meth:`ContactSets.from_table`). Any other
        ids (strings, negative numbers) are numbered in order of first appearance, and the
        original ids are stored as metadata ``sample_column``.
    feature_columns : list of str, default=None
        Contact feature columns, in order; default: every column that is neither the sample
        column nor a metadata column. They must be numeric.
    metadata_columns : list of str, default=None
        Per-sample columns (constant within a sample) to store as metadata; default: the
        columns whose names start with ``"meta:"`` (the prefix is removed, and
        ``"meta:<name>[i,j]"`` columns are reassembled into one array per name). Columns given
        explicitly keep their names verbatim. String columns become fixed-width unicode
        arrays; samples without rows get NaN (numbers) or ``""`` (strings).
    n_samples : int, default=None
        Total number of samples for integer ids (default ``max(id) + 1``).

    Returns
    -------
    ContactSets
        The sets. A row whose features are all NaN marks a sample without contacts (see
        :func:`to_dataframe`); a row with only some NaN features is an error.

    Raises
    ------
    ValueError
        If a column is missing, a feature column is not numeric, a sample id is missing, a
        contact is partly NaN or infinite, or a metadata column varies within a sample; the
        message names the sample and the column.

    See Also
    --------
    to_dataframe : The inverse.
    skcontact.ContactSets.from_table : The array-level constructor used underneath.

    Examples
    --------
    >>> import pandas as pd
    >>> from skcontact.io import from_dataframe
    >>> df = pd.DataFrame({"trial": ["b", "a", "b"], "x": [0.0, 1.0, 2.0],
    ...                    "y": [0.0, 0.0, 0.0], "label": [1, 0, 1]})
    >>> X = from_dataframe(df, sample_column="trial", feature_columns=["x", "y"],
    ...                    metadata_columns=["label"])
    >>> X.counts.tolist(), X.metadata["trial"].tolist(), X.metadata["label"].tolist()
    ([2, 1], ['b', 'a'], [1, 0])
    """
    pd = _import_pandas()
    if not isinstance(df, pd.DataFrame):
        raise TypeError(f"df must be a pandas DataFrame, got {type(df).__name__}.")
    columns = list(df.columns)
    if sample_column not in columns:
        raise ValueError(f"table has no sample-id column {sample_column!r}; columns: {columns}.")
    if metadata_columns is None:
        metadata_columns = [c for c in columns if str(c).startswith(META_PREFIX)]
    else:
        metadata_columns = list(metadata_columns)
    if feature_columns is None:
        feature_columns = [c for c in columns if c != sample_column and c not in metadata_columns]
    else:
        feature_columns = list(feature_columns)
    for col in [*feature_columns, *metadata_columns]:
        if col not in columns:
            raise ValueError(f"table has no column {col!r}; columns: {columns}.")
    if not feature_columns:
        raise ValueError("table has no feature columns.")
    for col in feature_columns:
        if len(df) and not _is_numeric_dtype(pd, df[col].dtype):
            raise ValueError(
                f"feature column {col!r} has dtype {df[col].dtype}, not numeric; pass it in "
                "metadata_columns (per-sample values) or leave it out of feature_columns."
            )

    raw_ids = df[sample_column]
    missing = raw_ids.isna().to_numpy()
    if missing.any():
        raise ValueError(f"table row {int(np.flatnonzero(missing)[0])} has no sample id.")
    id_metadata = None
    ids_float = None
    if len(raw_ids) == 0 or (
        pd.api.types.is_numeric_dtype(raw_ids.dtype)
        and not pd.api.types.is_bool_dtype(raw_ids.dtype)
    ):
        ids_float = raw_ids.to_numpy(dtype=np.float64)
    if ids_float is not None and (
        ids_float.size == 0 or (np.all(ids_float >= 0) and np.all(ids_float == np.round(ids_float)))
    ):
        ids = ids_float.astype(np.int64)
        n = int(ids.max()) + 1 if ids.size else 0
        if n_samples is not None:
            if n_samples < n:
                raise ValueError(
                    f"n_samples={n_samples} is smaller than the largest sample id + 1 ({n})."
                )
            n = int(n_samples)
    else:
        if n_samples is not None:
            raise ValueError(
                "n_samples applies only to non-negative integer sample ids; other ids are "
                "numbered in order of first appearance."
            )
        codes, uniques = pd.factorize(raw_ids, sort=False)
        ids = np.asarray(codes, dtype=np.int64)
        n = len(uniques)
        id_metadata = _column_values(pd, pd.Series(uniques))

    values = df[feature_columns].to_numpy(dtype=np.float64, na_value=np.nan)
    nan = np.isnan(values)
    placeholder = nan.all(axis=1)
    partial = nan.any(axis=1) & ~placeholder
    if partial.any():
        row = int(np.flatnonzero(partial)[0])
        raise ValueError(
            f"sample {int(ids[row])}: contact in table row {row} has some but not all features "
            "NaN (an all-NaN row marks an empty set)."
        )

    metadata = {}
    for name, (shape, entries) in _group_metadata_columns(metadata_columns).items():
        parts = {
            index: _per_sample(_column_values(pd, df[col]), ids, n, col) for index, col in entries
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
        values[keep], sample_ids=ids[keep], n_samples=n, metadata=metadata
    )


def write_contacts_csv(path, X, columns=None, *, sample_column="sample", metadata=True):
    """Write contact sets to a CSV file in the long-table layout of :func:`to_dataframe`.

    Floats are written with full precision (the round trip is exact), empty sets as one
    row of empty fields.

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
        Write per-sample metadata columns (``"meta:<name>"``).

    See Also
    --------
    read_contacts_csv : The inverse.

    Examples
    --------
    >>> import io
    >>> import numpy as np
    >>> from skcontact.io import read_contacts_csv, write_contacts_csv
    >>> buf = io.StringIO()
    >>> write_contacts_csv(buf, [np.array([[0.5, 0.25, 1.0]])])
    >>> print(buf.getvalue().strip())
    sample,x,y,z
    0,0.5,0.25,1.0
    >>> _ = buf.seek(0)
    >>> read_contacts_csv(buf).counts.tolist()
    [1]
    """
    df = to_dataframe(X, columns, sample_column=sample_column, metadata=metadata)
    df.to_csv(path, index=False, float_format=None)


def read_contacts_csv(
    path,
    *,
    sample_column="sample",
    feature_columns=None,
    metadata_columns=None,
    n_samples=None,
    **read_csv_kwargs,
):
    """Read contact sets from a long-table CSV file (one row per contact).

    Parameters
    ----------
    path : str, path-like or file-like
        The CSV file, with a header row.
    sample_column, feature_columns, metadata_columns, n_samples
        As in :func:`from_dataframe`.
    **read_csv_kwargs
        Passed to :func:`pandas.read_csv` (e.g. ``sep=";"``, ``dtype={...}``). By default
        only empty fields are read as missing (``"NA"`` or ``"null"`` stay strings), and
        a missing string metadata value is read back as ``""``. CSV stores no dtypes: a
        string column whose values all look like numbers (``"007"``) or are all empty reads
        back as numbers unless given ``dtype={"meta:<name>": str}``; ``.npz``
        (:func:`save_contact_sets`) and Parquet keep dtypes exactly.

    Returns
    -------
    ContactSets
        The sets.

    See Also
    --------
    write_contacts_csv : Writes such files.
    from_dataframe : The conversion rules.

    Examples
    --------
    >>> import io
    >>> from skcontact.io import read_contacts_csv
    >>> text = "grasp,x,y,z\\n0,0.0,0.1,0.2\\n0,0.1,0.1,0.2\\n2,0.3,0.0,0.0\\n"
    >>> X = read_contacts_csv(io.StringIO(text), sample_column="grasp")
    >>> X.counts.tolist()
    [2, 0, 1]
    """
    pd = _import_pandas()
    read_csv_kwargs.setdefault("keep_default_na", False)
    read_csv_kwargs.setdefault("na_values", [""])
    df = pd.read_csv(path, **read_csv_kwargs)
    return from_dataframe(
        df,
        sample_column=sample_column,
        feature_columns=feature_columns,
        metadata_columns=metadata_columns,
        n_samples=n_samples,
    )


def write_contacts_parquet(path, X, columns=None, *, sample_column="sample", metadata=True):
    """Write contact sets to a Parquet file (long-table layout of :func:`to_dataframe`).

    Requires ``pyarrow``. Parquet keeps dtypes exactly (ints, floats, booleans, strings).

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
    df.to_parquet(path, index=False, engine="pyarrow")


def read_contacts_parquet(
    path, *, sample_column="sample", feature_columns=None, metadata_columns=None, n_samples=None
):
    """Read contact sets from a long-table Parquet file. Requires ``pyarrow``.

    Parameters
    ----------
    path : str, path-like or file-like
        The Parquet file.
    sample_column, feature_columns, metadata_columns, n_samples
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
    return from_dataframe(
        df,
        sample_column=sample_column,
        feature_columns=feature_columns,
        metadata_columns=metadata_columns,
        n_samples=n_samples,
    )
