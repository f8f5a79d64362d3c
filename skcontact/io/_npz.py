"""Saving and loading :class:`~skcontact.ContactSets` as pickle-free ``.npz`` archives.

File layout (format version 1)
------------------------------
An uncompressed or deflate-compressed NumPy ``.npz`` archive holding only plain arrays, so that
it loads with ``numpy.load(path, allow_pickle=False)``:

``__skcontact_format__``
    0-d unicode array ``"skcontact.ContactSets"`` (identifies the file).
``__skcontact_version__``
    0-d int64 array, the format version (currently ``1``).
``points``
    ``(n_contacts_total, n_features)`` float64, all contacts packed set after set.
``offsets``
    ``(n_samples + 1,)`` int64, set ``i`` is ``points[offsets[i]:offsets[i + 1]]``.
``meta__<name>``
    One entry per metadata array, ``n_samples`` rows, stored with its own dtype. Strings are
    fixed-width unicode (``<U``) or bytes (``S``) arrays, never object arrays.

Other entries are ignored when loading. Provenance (the :attr:`~skcontact.ContactSets.source`
token and view indices) is not stored: a loaded file is a new dataset.
"""

from __future__ import annotations

import math
import numbers
import os
import pathlib
import struct
import zipfile
import zlib

import numpy as np

from .._contact_sets import ContactSets, check_contact_sets

__all__ = ["FORMAT_VERSION", "load_contact_sets", "save_contact_sets"]

FORMAT_NAME = "skcontact.ContactSets"
FORMAT_VERSION = 1
_META_PREFIX = "meta__"
_FORMAT_KEY = "__skcontact_format__"
_VERSION_KEY = "__skcontact_version__"
DEFAULT_MAX_BYTES = 4 * 2**30


def _describe(path):
    if isinstance(path, str | os.PathLike):
        return repr(os.fspath(path))
    return repr(getattr(path, "name", path))


def save_contact_sets(path, X, *, compress=False):
    """Save contact sets and their metadata to a pickle-free ``.npz`` file.

    The layout is documented in :mod:`skcontact.io._npz` (points, offsets, one
    ``meta__<name>`` array per metadata entry, a format name and version); every entry is a
    plain array, so the file loads with ``allow_pickle=False``. String metadata must be a
    unicode or bytes array (which :class:`~skcontact.ContactSets` guarantees).

    Parameters
    ----------
    path : str, path-like or file-like
        Destination. As with :func:`numpy.savez`, ``".npz"`` is appended to a str or path
        that does not already end with it.
    X : ContactSets, list of array-like of shape (n_i, d) or ndarray (n, max_n, d)
        The contact sets; a view is saved as the sets it holds (provenance is not stored).
    compress : bool, default=False
        Use :func:`numpy.savez_compressed` (smaller, slower).

    Returns
    -------
    path : str, pathlib.Path or file-like
        Where the file was written: ``path`` with the ``".npz"`` suffix added if it was
        missing (a ``pathlib.Path`` for a non-str path-like), or the file object itself.

    Raises
    ------
    TypeError
        If a metadata array would need pickling (object dtype).

    See Also
    --------
    load_contact_sets : The inverse.

    Examples
    --------
    >>> import os, tempfile
    >>> import numpy as np
    >>> from skcontact import ContactSets
    >>> from skcontact.io import load_contact_sets, save_contact_sets
    >>> X = ContactSets.from_list([np.ones((2, 6)), np.empty((0, 6))],
    ...                           metadata={"label": ["push", "lift"]})
    >>> path = save_contact_sets(os.path.join(tempfile.mkdtemp(), "trials.npz"), X)
    >>> Y = load_contact_sets(path)
    >>> Y.counts.tolist(), Y.metadata["label"].tolist()
    ([2, 0], ['push', 'lift'])
    """
    X = check_contact_sets(X)
    arrays = {
        _FORMAT_KEY: np.array(FORMAT_NAME),
        _VERSION_KEY: np.array(FORMAT_VERSION, dtype=np.int64),
        "points": np.ascontiguousarray(X.points, dtype=np.float64),
        "offsets": np.ascontiguousarray(X.offsets, dtype=np.int64),
    }
    for name, value in X.metadata.items():
        value = np.asarray(value)
        if value.dtype.hasobject:
            raise TypeError(
                f"metadata[{name!r}] has dtype {value.dtype}, which would need pickling; store "
                "strings as a fixed-width unicode array (np.asarray(list_of_str))."
            )
        arrays[_META_PREFIX + name] = np.ascontiguousarray(value)
    if isinstance(path, str | os.PathLike):
        name = os.fsdecode(path)
        name = name if name.endswith(".npz") else name + ".npz"
        path = name if isinstance(path, str) else pathlib.Path(name)
    (np.savez_compressed if compress else np.savez)(path, **arrays)
    return path


def load_contact_sets(path, *, max_bytes=DEFAULT_MAX_BYTES):
    """Load contact sets written by :func:`save_contact_sets`.

    Nothing in the file is ever unpickled (object arrays are refused), so loading a file from
    an untrusted source cannot execute code. Only the entries of the layout are read; other
    entries are skipped without being decompressed. Before any array is allocated, its
    declared shape and dtype are checked against the zip entry's declared size, against the
    other arrays (``offsets`` against ``points``, metadata rows against ``n_samples``) and
    against ``max_bytes``, so that a small corrupt or hostile file cannot make the loader
    allocate gigabytes.

    Parameters
    ----------
    path : str, path-like or file-like
        A ``.npz`` file in the layout of :mod:`skcontact.io._npz`.
    max_bytes : int or None, default=4 GiB
        Largest total size of the arrays to load (uncompressed). Raise it to load larger
        datasets; ``None`` removes the limit.

    Returns
    -------
    ContactSets
        The sets and their metadata, as a new dataset (a new source token).

    Raises
    ------
    FileNotFoundError
        If ``path`` does not exist.
    ValueError
        If the file is not a skcontact ``.npz`` archive (not a zip archive, truncated or
        corrupt, missing entries, written by a newer format version, inconsistent offsets or
        sizes, larger than ``max_bytes``), or if it contains an object array (which would
        require unpickling); the message names the file and the problem. Every error of the
        archive layer (``zipfile``, ``zlib``, the ``.npy`` reader) is reported this way.

    See Also
    --------
    save_contact_sets : Writes such files.

    Examples
    --------
    >>> import os, tempfile
    >>> import numpy as np
    >>> from skcontact.io import load_contact_sets, save_contact_sets
    >>> path = save_contact_sets(os.path.join(tempfile.mkdtemp(), "x"), [np.zeros((3, 3))])
    >>> load_contact_sets(path).counts.tolist()
    [3]
    """
    where = _describe(path)
    if max_bytes is not None and (
        not isinstance(max_bytes, numbers.Integral) or isinstance(max_bytes, bool) or max_bytes < 0
    ):
        raise ValueError(f"max_bytes must be a non-negative integer or None, got {max_bytes!r}.")
    if isinstance(path, str | os.PathLike):
        # Open the file here so that it is closed whatever goes wrong while parsing it.
        with open(path, "rb") as handle:
            return _load(handle, where, max_bytes)
    return _load(path, where, max_bytes)


# Every exception the archive layer (zipfile, zlib, numpy's .npy reader) is known to raise on
# corrupt input; all become a ValueError naming the file. RuntimeError covers zipfile's
# unsupported-compression error (a subclass) and encrypted entries.
_ARCHIVE_ERRORS = (
    zipfile.BadZipFile,
    zlib.error,
    RuntimeError,
    KeyError,
    OSError,
    EOFError,
    ValueError,
    TypeError,
    OverflowError,
    SyntaxError,
    struct.error,
    UnicodeDecodeError,
)


def _load(source, where, max_bytes):
    try:
        magic = source.read(6)
        source.seek(-len(magic), os.SEEK_CUR)
    except _ARCHIVE_ERRORS as exc:
        raise ValueError(f"{where} cannot be read ({exc}).") from None
    if magic == b"\x93NUMPY":
        raise ValueError(
            f"{where} is a single .npy array, not a skcontact .npz archive; write files with "
            "skcontact.io.save_contact_sets."
        )
    try:
        archive = zipfile.ZipFile(source)
    except _ARCHIVE_ERRORS as exc:
        raise ValueError(
            f"{where} is not a skcontact .npz file (not a readable .npz archive: {exc})."
        ) from None
    with archive:
        members = {}
        for info in archive.infolist():
            if info.filename.endswith(".npy"):
                members.setdefault(info.filename[:-4], info)
        wanted = [_FORMAT_KEY, _VERSION_KEY, "points", "offsets"]
        wanted += [key for key in members if key.startswith(_META_PREFIX)]
        headers = {}
        for key in wanted:
            if key in members:
                headers[key] = _read_header(archive, members[key], key, where)
        _check_sizes(headers, where, max_bytes)
        arrays = {key: _read_entry(archive, members[key], key, where) for key in headers}
    return _from_arrays(arrays, where)


def _read_header(archive, info, key, where):
    """``(shape, fortran_order, dtype)`` of one ``.npy`` entry, read without its data."""
    try:
        with archive.open(info) as fp:
            version = np.lib.format.read_magic(fp)
            if version == (1, 0):
                shape, _fortran, dtype = np.lib.format.read_array_header_1_0(fp)
            elif version == (2, 0):
                shape, _fortran, dtype = np.lib.format.read_array_header_2_0(fp)
            else:
                raise ValueError(f"unsupported .npy version {version}")
            header_size = fp.tell()
    except _ARCHIVE_ERRORS as exc:
        raise ValueError(
            f"{where}: entry {key!r} cannot be read; the file is truncated or corrupt ({exc})."
        ) from None
    if dtype.hasobject:
        raise ValueError(
            f"{where}: entry {key!r} is an object array. skcontact files never contain object "
            "arrays and loading one would require unpickling, which can execute arbitrary "
            "code; refusing to load it."
        )
    if any(int(n) < 0 for n in shape):
        raise ValueError(f"{where}: entry {key!r} declares a negative shape {shape}.")
    nbytes = math.prod(int(n) for n in shape) * dtype.itemsize
    if header_size + nbytes != info.file_size:
        raise ValueError(
            f"{where}: entry {key!r} declares shape {shape} of {dtype} ({nbytes} bytes) but the "
            f"archive declares {info.file_size - header_size} bytes of data; the file is "
            "truncated or corrupt."
        )
    return shape, dtype, nbytes


def _check_sizes(headers, where, max_bytes):
    """Refuse shapes that disagree with each other or exceed ``max_bytes``, before reading."""
    total = sum(nbytes for _, _, nbytes in headers.values())
    if max_bytes is not None and total > max_bytes:
        raise ValueError(
            f"{where}: the arrays to load take {total} bytes, more than max_bytes={max_bytes}; "
            "pass a larger max_bytes (or None) to load_contact_sets if the file is trusted."
        )
    offsets = headers.get("offsets")
    if offsets is None or len(offsets[0]) != 1 or offsets[0][0] < 1:
        return  # reported with the other content errors once the small entries are read
    n = offsets[0][0] - 1
    for key, (shape, _, _) in headers.items():
        if key.startswith(_META_PREFIX) and (not shape or shape[0] != n):
            raise ValueError(
                f"{where}: inconsistent contents: metadata[{key[len(_META_PREFIX) :]!r}] must "
                f"have one row per sample ({n}), got shape {shape}."
            )


def _read_entry(archive, info, key, where):
    try:
        with archive.open(info) as fp:
            return np.lib.format.read_array(fp, allow_pickle=False)
    except _ARCHIVE_ERRORS as exc:
        raise ValueError(
            f"{where}: entry {key!r} cannot be read; the file is truncated or corrupt ({exc})."
        ) from None


def _from_arrays(arrays, where):
    fmt = arrays.get(_FORMAT_KEY)
    if fmt is None or fmt.shape != () or fmt.dtype.kind != "U" or str(fmt) != FORMAT_NAME:
        raise ValueError(
            f"{where} is a .npz archive but not a skcontact ContactSets file (no "
            f"{_FORMAT_KEY!r} entry equal to {FORMAT_NAME!r})."
        )
    version = arrays.get(_VERSION_KEY)
    if version is None or version.shape != () or version.dtype.kind not in "iu":
        raise ValueError(f"{where}: missing or malformed {_VERSION_KEY!r} entry.")
    if int(version) > FORMAT_VERSION or int(version) < 1:
        raise ValueError(
            f"{where} uses skcontact file format version {int(version)}; this version of "
            f"skcontact reads versions 1..{FORMAT_VERSION}. Upgrade skcontact to read it."
        )
    for key in ("points", "offsets"):
        if key not in arrays:
            raise ValueError(f"{where}: required entry {key!r} is missing.")
    points, offsets = arrays["points"], arrays["offsets"]
    if points.dtype.kind != "f" or points.ndim != 2:
        raise ValueError(
            f"{where}: 'points' must be a 2-D float array, got dtype {points.dtype} and shape "
            f"{points.shape}."
        )
    if offsets.dtype.kind not in "iu" or offsets.ndim != 1:
        raise ValueError(
            f"{where}: 'offsets' must be a 1-D integer array, got dtype {offsets.dtype} and "
            f"shape {offsets.shape}."
        )
    metadata = {
        key[len(_META_PREFIX) :]: value
        for key, value in arrays.items()
        if key.startswith(_META_PREFIX)
    }
    try:
        return ContactSets(points, offsets, metadata=metadata)
    except (ValueError, TypeError) as exc:
        raise ValueError(f"{where}: inconsistent contents: {exc}") from None
