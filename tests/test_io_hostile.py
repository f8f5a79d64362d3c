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


# ---------------------------------------------------------------- tables: exact or refuse
pd = pytest.importorskip("pandas")  # a third-party extra, not skcontact's own module


def _tricky():
    """One metadata array per reproducer of issue #20, item 2."""
    return ContactSets.from_list(
        [np.full((2, 3), 0.1), np.empty((0, 3)), np.ones((1, 3))],
        metadata={
            "code": np.array(["007", "042", "7"]),  # numeric-looking strings
            "blank": np.array(["", "", ""]),  # all-empty strings
            "f32": np.array([0.1, 0.2, 1e-8], dtype=np.float32),
            "i8": np.array([-128, 0, 127], dtype=np.int8),
            "raw": np.array([b"x", b"\x00\xffz", b""], dtype=bytes),
            "when": np.array(["2024-01-02T03:04:05", "NaT", "1970-01-01"], dtype="M8[s]"),
            "took": np.array([5, -1, 0], dtype="m8[ms]"),
            "x[0]": np.array([1.0, 2.0, 3.0]),  # a plain name that looks indexed
            "a[]": np.array([4, 5, 6]),
            "grid": np.arange(6).reshape(3, 2),  # a real indexed array, for contrast
        },
    )


def _assert_exact(X, Y):
    assert len(X) == len(Y)
    np.testing.assert_array_equal(X.offsets, Y.offsets)
    np.testing.assert_array_equal(X.points, Y.points)
    assert sorted(X.metadata) == sorted(Y.metadata)
    for key, value in X.metadata.items():
        other = Y.metadata[key]
        assert other.dtype == value.dtype, (key, other.dtype, value.dtype)
        np.testing.assert_array_equal(other, value, err_msg=key)


def _via_csv(X, tmp_path):
    from skcontact.io import read_contacts_csv, write_contacts_csv

    write_contacts_csv(tmp_path / "t.csv", X)
    return read_contacts_csv(tmp_path / "t.csv")


def _via_parquet(X, tmp_path):
    pytest.importorskip("pyarrow")
    from skcontact.io import read_contacts_parquet, write_contacts_parquet

    write_contacts_parquet(tmp_path / "t.parquet", X)
    return read_contacts_parquet(tmp_path / "t.parquet")


def _via_dataframe(X, tmp_path):
    from skcontact.io import from_dataframe, to_dataframe

    return from_dataframe(to_dataframe(X))


@pytest.mark.parametrize("trip", [_via_dataframe, _via_csv, _via_parquet])
def test_table_round_trips_keep_values_and_dtypes(trip, tmp_path):
    X = _tricky()
    Y = trip(X, tmp_path)
    _assert_exact(X, Y)


def test_csv_in_memory_round_trip_and_empty_dataset(tmp_path):
    import io as _io

    from skcontact.io import read_contacts_csv, write_contacts_csv

    X = _tricky()
    buf = _io.StringIO()
    write_contacts_csv(buf, X)
    buf.seek(0)
    _assert_exact(X, read_contacts_csv(buf))
    # Without rows, the header still tells numbers from text (string widths are unknown).
    empty = _via_csv(X[np.array([], dtype=int)], tmp_path)
    assert len(empty) == 0 and empty.n_features == 3
    for key in ["code", "blank", "f32", "i8", "when", "took", "x[0]", "grid"]:
        assert empty.metadata[key].dtype.kind == X.metadata[key].dtype.kind, key
    assert empty.metadata["f32"].dtype == np.float32 and empty.metadata["i8"].dtype == np.int8


def test_complex_metadata_is_kept_or_refused(tmp_path):
    X = ContactSets.from_list([np.ones((1, 3))], metadata={"z": np.array([1 + 2j])})
    _assert_exact(X, _via_dataframe(X, tmp_path))
    with pytest.raises(TypeError, match="'meta:z'.*CSV file cannot store"):
        _via_csv(X, tmp_path)
    pytest.importorskip("pyarrow")
    with pytest.raises(TypeError, match="'meta:z' is complex.*Parquet"):
        _via_parquet(X, tmp_path)


def test_huge_integer_id_does_not_build_millions_of_empty_sets(tmp_path):
    from skcontact.io import read_contacts_csv

    path = tmp_path / "huge.csv"
    path.write_text("sample,x,y,z\n50000000,0.1,0.2,0.3\n")
    assert path.stat().st_size < 60
    with pytest.raises(ValueError, match=r"up to 50000000 but the table has only 1 rows"):
        read_contacts_csv(path)
    X = read_contacts_csv(path, ids="labels")
    assert X.counts.tolist() == [1] and X.metadata["sample"].tolist() == [50000000]
    assert X.metadata["sample"].dtype == np.int64
    with pytest.raises(ValueError, match="up to 50000000"):
        ContactSets.from_table(np.zeros((1, 3)), sample_ids=[50_000_000])
    # Asked for explicitly, dense ids are honoured.
    assert len(ContactSets.from_table(np.zeros((1, 3)), sample_ids=[5000], n_samples=5001)) == 5001


def test_malformed_csv_header_is_a_clear_error(tmp_path):
    from skcontact.io import read_contacts_csv

    path = tmp_path / "bad.csv"
    path.write_text('# skcontact-table {"version": 1, "dtypes": 3}\nsample,x,y,z\n0,1,2,3\n')
    with pytest.raises(ValueError, match=r"bad\.csv.*malformed skcontact-table header"):
        read_contacts_csv(path)
    path.write_text('# skcontact-table {"version": 9, "dtypes": {}}\nsample,x,y,z\n0,1,2,3\n')
    with pytest.raises(ValueError, match="version 9.*Upgrade"):
        read_contacts_csv(path)
    path.write_text(
        '# skcontact-table {"version": 1, "dtypes": {"sample": "<i8", "x": "<i1", "y": "<f8",'
        ' "z": "<f8"}}\nsample,x,y,z\n0,1000,2,3\n'
    )
    with pytest.raises(ValueError, match=r"bad\.csv"):
        read_contacts_csv(path)


@pytest.mark.parametrize("bad", ["inf", "1e300"])
def test_csv_ids_beyond_int64_are_labels_not_positions(tmp_path, bad):
    # Found by the deep fuzz run: a sample id "inf" was cast to int64 (-2**63) and indexed.
    from skcontact.io import read_contacts_csv

    path = tmp_path / "t.csv"
    path.write_text(f"sample,x,y,z,nx,ny,nz,label\n{bad},,,,,,,\n-0,0,0,0,0,0,1,1\n")
    X = read_contacts_csv(path)
    assert len(X) == 2
    assert list(X.metadata["sample"]) == [float(bad), 0.0]
    assert [len(s) for s in X] == [0, 1]
    with pytest.raises(ValueError, match="ids='positions' needs non-negative integer"):
        read_contacts_csv(path, ids="positions")
