"""Long-table CSV files that round-trip contact sets exactly, dtypes included.

Layout: the long table of :func:`skcontact.io.to_dataframe`, preceded by one comment line
``# skcontact-table {"version": 1, "dtypes": {column: dtype, ...}}``. Dtypes are NumPy dtype
strings (``"<f4"``, ``"|i1"``, ``"<M8[s]"``), ``"str"`` or ``"bytes"`` (written as hexadecimal).
CSV files without that line (from elsewhere) are read as plain CSV.
"""

from __future__ import annotations

import json
import os

import numpy as np

from ._table import _import_pandas, from_dataframe, to_dataframe

__all__ = ["read_contacts_csv", "write_contacts_csv"]

_CSV_HEADER = "# skcontact-table "


def _csv_frame(X, columns, sample_column, metadata):
    """The DataFrame to write as CSV, and the typed header that restores its dtypes."""
    df = to_dataframe(X, columns, sample_column=sample_column, metadata=metadata)
    dtypes = {}
    for col in df.columns:
        dtype = df[col].dtype
        if not isinstance(dtype, np.dtype) or dtype.kind == "O":
            values = df[col].to_numpy()
            kind = np.asarray(values.tolist()).dtype.kind if len(values) else "U"
            if kind == "S":
                dtypes[col] = "bytes"
                df[col] = [v.hex() for v in values]  # bytes as hex: exact, any content
            else:
                dtypes[col] = "str"
            continue
        np_dtype = np.dtype(dtype)
        if np_dtype.kind in "mM":
            dtypes[col] = np_dtype.str
            df[col] = (
                np.datetime_as_string(df[col].to_numpy())
                if np_dtype.kind == "M"
                else (df[col].to_numpy().astype(np.int64).astype(str))
            )
        elif np_dtype.kind in "biuf":
            dtypes[col] = np_dtype.str
        else:
            raise TypeError(
                f"column {col!r} has dtype {np_dtype}, which a CSV file cannot store exactly; "
                "write the data with skcontact.io.save_contact_sets (.npz), or convert the "
                "metadata (e.g. complex to two real arrays) first."
            )
    return df, dtypes


def write_contacts_csv(path, X, columns=None, *, sample_column="sample", metadata=True):
    """Write contact sets to a CSV file in the long-table layout of :func:`to_dataframe`.

    The round trip through :func:`read_contacts_csv` is exact, dtypes included: the first
    line is a comment ``# skcontact-table {...}`` holding each column's dtype (JSON), floats
    are written with full precision, bytes as hexadecimal, datetimes as ISO 8601 strings, and
    empty sets as one row of empty fields. Dtypes a CSV cannot store exactly (complex,
    objects) are refused.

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

    Raises
    ------
    TypeError
        If a metadata array has a dtype that CSV cannot keep exactly (e.g. complex).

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
    # skcontact-table {"version": 1, "dtypes": {"sample": "<i8", "x": "<f8", "y": "<f8", "z": "<f8"}}
    sample,x,y,z
    0,0.5,0.25,1.0
    >>> _ = buf.seek(0)
    >>> read_contacts_csv(buf).counts.tolist()
    [1]
    """
    df, dtypes = _csv_frame(X, columns, sample_column, metadata)
    header = _CSV_HEADER + json.dumps({"version": 1, "dtypes": dtypes}) + "\n"
    if isinstance(path, str | os.PathLike):
        with open(path, "w", encoding="utf-8", newline="") as handle:
            handle.write(header)
            df.to_csv(handle, index=False, float_format=None)
    else:
        path.write(header)
        df.to_csv(path, index=False, float_format=None)


def _read_csv_header(handle, where):
    """The column dtypes of a file written by :func:`write_contacts_csv`, else ``None``."""
    start = handle.tell()
    line = handle.readline()
    if isinstance(line, bytes):
        line = line.decode("utf-8", errors="replace")
    if not line.startswith(_CSV_HEADER):
        handle.seek(start)
        return None
    try:
        header = json.loads(line[len(_CSV_HEADER) :])
        dtypes = header["dtypes"]
        if not isinstance(dtypes, dict) or not all(isinstance(v, str) for v in dtypes.values()):
            raise TypeError("dtypes must map column names to strings")
    except (ValueError, TypeError, KeyError) as exc:
        raise ValueError(f"{where}: malformed skcontact-table header line ({exc}).") from None
    if header.get("version") != 1:
        raise ValueError(
            f"{where} uses skcontact table version {header.get('version')!r}; this version "
            "of skcontact reads version 1. Upgrade skcontact to read it."
        )
    return dtypes


def _apply_csv_dtypes(pd, df, dtypes, where):
    for col, spec in dtypes.items():
        if col not in df.columns:
            raise ValueError(f"{where}: the header names a column {col!r} the table lacks.")
        try:
            if spec == "str" and len(df) == 0:
                df[col] = df[col].astype("string")  # an empty column that is still text
            elif spec == "str":
                df[col] = df[col].astype(object).where(df[col].notna(), "")
            elif spec == "bytes":
                df[col] = [bytes.fromhex(v) if isinstance(v, str) else b"" for v in df[col]]
            else:
                dtype = np.dtype(spec)
                if dtype.kind in "mM":
                    raw = df[col].astype(object).where(df[col].notna(), "NaT").to_numpy()
                    if dtype.kind == "M":
                        df[col] = pd.Series(np.array(raw.tolist(), dtype=dtype), index=df.index)
                    else:
                        arr = np.array([int(v) if v != "NaT" else 0 for v in raw], np.int64)
                        arr = arr.view(dtype)
                        arr[raw == "NaT"] = np.timedelta64("NaT")
                        df[col] = pd.Series(arr, index=df.index)
        except (ValueError, TypeError) as exc:
            raise ValueError(
                f"{where}: column {col!r} does not hold {spec} values ({exc})."
            ) from None
    return df


def read_contacts_csv(
    path,
    *,
    sample_column="sample",
    feature_columns=None,
    metadata_columns=None,
    n_samples=None,
    ids="auto",
    **read_csv_kwargs,
):
    """Read contact sets from a long-table CSV file (one row per contact).

    Parameters
    ----------
    path : str, path-like or file-like
        The CSV file, with a header row. A first line ``# skcontact-table {...}`` (written
        by :func:`write_contacts_csv`) restores every column's dtype exactly.
    sample_column, feature_columns, metadata_columns, n_samples, ids
        As in :func:`from_dataframe`.
    **read_csv_kwargs
        Passed to :func:`pandas.read_csv` (e.g. ``sep=";"``, ``dtype={...}``). By default
        only empty fields are read as missing (``"NA"`` or ``"null"`` stay strings), and
        a missing string metadata value is read back as ``""``. A CSV file from elsewhere
        (without the skcontact header) stores no dtypes: a string column whose values all
        look like numbers (``"007"``) or are all empty reads back as numbers unless given
        ``dtype={"<column>": str}``.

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
    if isinstance(path, str | os.PathLike):
        with open(path, encoding="utf-8", newline="") as handle:
            df = _read_csv(pd, handle, repr(os.fspath(path)), read_csv_kwargs)
    else:
        df = _read_csv(pd, path, repr(getattr(path, "name", path)), read_csv_kwargs)
    return from_dataframe(
        df,
        sample_column=sample_column,
        feature_columns=feature_columns,
        metadata_columns=metadata_columns,
        n_samples=n_samples,
        ids=ids,
    )


def _read_csv(pd, handle, where, read_csv_kwargs):
    dtypes = _read_csv_header(handle, where)
    kwargs = dict(read_csv_kwargs)
    kwargs.setdefault("keep_default_na", False)
    if dtypes is None:
        kwargs.setdefault("na_values", [""])
        return pd.read_csv(handle, **kwargs)
    text = {c for c, spec in dtypes.items() if spec in ("str", "bytes") or spec[1:2] in "mM"}
    typed = {c: (str if c in text else np.dtype(spec)) for c, spec in dtypes.items()}
    typed.update(kwargs.pop("dtype", None) or {})
    # Only numeric columns have missing values; an empty string field stays "".
    kwargs.setdefault("na_values", {c: [""] for c in dtypes if c not in text})
    try:
        df = pd.read_csv(handle, dtype=typed, **kwargs)
    except (ValueError, TypeError, OverflowError) as exc:
        raise ValueError(f"{where}: the values do not match the header's dtypes ({exc}).") from None
    return _apply_csv_dtypes(pd, df, dtypes, where)
