"""Regression tests for hostile or corrupt input to skcontact.io (issue #20, items 2 and 4)."""

import io
import struct
import tracemalloc
import zipfile

import numpy as np
import pytest

from skcontact import ContactSets
from skcontact.io import load_contact_sets, save_contact_sets


def _good_archive(compress):
    buf = io.BytesIO()
    X = ContactSets.from_list(
        [np.arange(30.0).reshape(10, 3), np.ones((2, 3))], metadata={"y": [1, 2]}
    )
    save_contact_sets(buf, X, compress=compress)
    return X, bytearray(buf.getvalue())


def _central_record(data, name):
    """Offset of the central-directory record of entry ``name``."""
    pos = data.find(b"PK\x01\x02")
    while pos >= 0:
        n = struct.unpack_from("<H", data, pos + 28)[0]
        if bytes(data[pos + 46 : pos + 46 + n]) == name.encode():
            return pos
        pos = data.find(b"PK\x01\x02", pos + 4)
    raise AssertionError(name)


def _local_record(data, name):
    with zipfile.ZipFile(io.BytesIO(bytes(data))) as zf:
        return zf.getinfo(name).header_offset


def _corrupt_deflate(data):
    with zipfile.ZipFile(io.BytesIO(bytes(data))) as zf:
        info = zf.getinfo("points.npy")
    start = info.header_offset + 30 + len(info.filename)
    for k in range(start + 2, start + min(info.compress_size, 40)):
        data[k] = 0xFF
    return data


def _unknown_method(data):
    struct.pack_into("<H", data, _central_record(data, "points.npy") + 10, 99)
    struct.pack_into("<H", data, _local_record(data, "points.npy") + 8, 99)
    return data


def _encrypted(data):
    rec = _central_record(data, "points.npy")
    flags = struct.unpack_from("<H", data, rec + 8)[0]
    struct.pack_into("<H", data, rec + 8, flags | 0x1)
    loc = _local_record(data, "points.npy")
    struct.pack_into("<H", data, loc + 6, flags | 0x1)
    return data


def _renamed_local_header(data):
    # The local header names another file than the central directory (zipfile: BadZipFile).
    loc = _local_record(data, "points.npy")
    data[loc + 30] ^= 0x20
    return data


@pytest.mark.parametrize(
    "corrupt, compress",
    [
        (_corrupt_deflate, True),  # zlib.error or a CRC error
        (_unknown_method, False),  # NotImplementedError
        (_encrypted, False),  # RuntimeError ("password required")
        (_renamed_local_header, False),
    ],
)
def test_every_archive_error_is_a_value_error_naming_the_file(tmp_path, corrupt, compress):
    _, data = _good_archive(compress)
    path = tmp_path / "hostile.npz"
    path.write_bytes(bytes(corrupt(data)))
    with pytest.raises(ValueError, match="hostile.npz"):
        load_contact_sets(path)


def test_entries_outside_the_layout_are_never_decompressed(tmp_path):
    X, data = _good_archive(compress=True)
    # Append a junk entry whose deflate stream is garbage: reading it would raise.
    with zipfile.ZipFile(io.BytesIO(bytes(data))) as zf:
        entries = {n: zf.read(n) for n in zf.namelist()}
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", compression=zipfile.ZIP_DEFLATED) as zf:
        for name, blob in entries.items():
            zf.writestr(name, blob)
        zf.writestr("junk.npy", np.zeros(50_000_000 // 8).tobytes())
    path = tmp_path / "junk.npz"
    path.write_bytes(buf.getvalue())
    assert path.stat().st_size < 1_000_000  # 50 MB of zeros compress to about 50 kB
    tracemalloc.start()
    try:
        Y = load_contact_sets(path)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    np.testing.assert_array_equal(Y.points, X.points)
    assert peak < 5_000_000, peak


def _npy_header(shape, dtype="<f8"):
    buf = io.BytesIO()
    np.lib.format.write_array_header_1_0(
        buf, {"descr": dtype, "fortran_order": False, "shape": shape}
    )
    return buf.getvalue()


def test_declared_shapes_are_checked_before_allocating(tmp_path):
    buf = io.BytesIO()
    np.savez(
        buf,
        __skcontact_format__=np.array("skcontact.ContactSets"),
        __skcontact_version__=np.array(1),
        offsets=np.array([0, 2]),
    )
    with zipfile.ZipFile(io.BytesIO(buf.getvalue())) as zf:
        entries = {n: zf.read(n) for n in zf.namelist()}
    # points.npy claims 10**9 x 6 float64 (48 GB) but carries 48 bytes.
    entries["points.npy"] = _npy_header((10**9, 6)) + np.zeros(6).tobytes()
    out = io.BytesIO()
    with zipfile.ZipFile(out, "w") as zf:
        for name, blob in entries.items():
            zf.writestr(name, blob)
    path = tmp_path / "liar.npz"
    path.write_bytes(out.getvalue())
    with pytest.raises(ValueError, match=r"liar\.npz.*'points' declares shape"):
        load_contact_sets(path)


def test_max_bytes_limits_what_is_loaded(tmp_path):
    X, data = _good_archive(compress=False)
    path = tmp_path / "big.npz"
    path.write_bytes(bytes(data))
    with pytest.raises(ValueError, match=r"big\.npz.*max_bytes=100"):
        load_contact_sets(path, max_bytes=100)
    np.testing.assert_array_equal(load_contact_sets(path, max_bytes=None).points, X.points)
    with pytest.raises(ValueError, match="max_bytes must be"):
        load_contact_sets(path, max_bytes=-1)
