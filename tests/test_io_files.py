"""Tests for skcontact.io file formats: pickle-free .npz, pandas long tables, CSV and Parquet."""

import io
import zipfile

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from skcontact import ContactSets
from skcontact.io import (
    default_feature_columns,
    from_dataframe,
    load_contact_sets,
    read_contacts_csv,
    read_contacts_parquet,
    save_contact_sets,
    to_dataframe,
    write_contacts_csv,
    write_contacts_parquet,
)

pd = pytest.importorskip("pandas")

WORDS = ["push", "lift", "", "NA", "null", 'a "quoted", comma', "Grüße ✓", "nan", "0"]


@st.composite
def datasets(draw, max_samples=7, strings=True, words=WORDS):
    d = draw(st.sampled_from([3, 6, 9]))
    n = draw(st.integers(0, max_samples))
    counts = draw(st.lists(st.integers(0, 4), min_size=n, max_size=n))
    seed = draw(st.integers(0, 2**31 - 1))
    scale = draw(st.sampled_from([1.0, 1e-12, 1e9]))
    rng = np.random.default_rng(seed)
    sets = [rng.normal(size=(c, d)) * scale for c in counts]
    meta = {
        "stamp": rng.normal(size=n),
        "label": rng.integers(-3, 3, size=n),
        "ok": rng.random(n) < 0.5,
        "origin": rng.normal(size=(n, 3)),
        "rotation": rng.normal(size=(n, 3, 3)),
    }
    if strings:
        meta["name"] = np.array([words[i] for i in rng.integers(0, len(words), size=n)], dtype=str)
    return ContactSets(
        np.concatenate(sets) if sets else np.empty((0, d)),
        np.concatenate([[0], np.cumsum(counts)]).astype(np.int64),
        metadata=meta,
    )


def _assert_same(X, Y, *, dtypes=True):
    assert len(X) == len(Y)
    assert X.n_features == Y.n_features
    np.testing.assert_array_equal(X.offsets, Y.offsets)
    np.testing.assert_array_equal(X.points, Y.points)
    assert set(X.metadata) == set(Y.metadata)
    for key, value in X.metadata.items():
        other = Y.metadata[key]
        assert other.shape == value.shape, key
        if dtypes:
            assert other.dtype.kind == value.dtype.kind, key
        np.testing.assert_array_equal(other, value, err_msg=key)


# ---------------------------------------------------------------- .npz
@settings(max_examples=30, deadline=None)
@given(X=datasets(), compress=st.booleans())
def test_npz_round_trip(tmp_path_factory, X, compress):
    path = tmp_path_factory.mktemp("npz") / "data.npz"
    assert save_contact_sets(path, X, compress=compress) == path
    Y = load_contact_sets(path)
    _assert_same(X, Y)
    assert Y.metadata["name"].dtype.kind == "U"
    assert Y.source != X.source
    # The documented layout loads with plain numpy and allow_pickle=False.
    with np.load(path, allow_pickle=False) as raw:
        assert str(raw["__skcontact_format__"]) == "skcontact.ContactSets"
        assert int(raw["__skcontact_version__"]) == 1
        np.testing.assert_array_equal(raw["points"], X.points)
        np.testing.assert_array_equal(raw["offsets"], X.offsets)
        np.testing.assert_array_equal(raw["meta__rotation"], X.metadata["rotation"])
        assert all(raw[k].dtype != object for k in raw.files)


def test_npz_empty_sets_zero_samples_suffix_and_file_objects(tmp_path):
    nothing = ContactSets(np.empty((0, 6)), [0])
    out = save_contact_sets(str(tmp_path / "nothing"), nothing)
    assert out == str(tmp_path / "nothing.npz")
    Y = load_contact_sets(out)
    assert len(Y) == 0 and Y.n_features == 6 and Y.metadata == {}

    empties = ContactSets.from_list(
        [np.empty((0, 3))] * 3, metadata={"tag": ["a", "bb", "ccc"], "k": [1, 2, 3]}
    )
    buf = io.BytesIO()
    assert save_contact_sets(buf, empties) is buf
    buf.seek(0)
    _assert_same(empties, load_contact_sets(buf))

    X = ContactSets.from_list(
        [np.ones((2, 3)), np.zeros((1, 3)), np.full((3, 3), 2.0)], metadata={"y": [0, 1, 2]}
    )
    view = X[[2, 0]]
    Y = load_contact_sets(save_contact_sets(tmp_path / "view.npz", view))
    _assert_same(view, Y)
    assert Y.metadata["y"].tolist() == [2, 0] and not Y.is_view


def _npz_bytes(**arrays):
    buf = io.BytesIO()
    np.savez(buf, **arrays)
    return buf.getvalue()


def _valid_arrays():
    return {
        "__skcontact_format__": np.array("skcontact.ContactSets"),
        "__skcontact_version__": np.array(1),
        "points": np.zeros((2, 3)),
        "offsets": np.array([0, 2]),
    }


@pytest.mark.parametrize("key", ["meta__label", "points"])
def test_npz_object_array_is_refused(tmp_path, key):
    arrays = _valid_arrays()
    arrays[key] = np.array([{"evil": 1}, None], dtype=object)[: 1 if key == "meta__label" else 2]
    path = tmp_path / "object.npz"
    path.write_bytes(_npz_bytes(**arrays))
    with pytest.raises(ValueError, match=rf"object\.npz'.*entry '{key}' is an object array.*refus"):
        load_contact_sets(path)


def test_npz_bad_files_give_clear_errors(tmp_path):
    good = tmp_path / "good.npz"
    good.write_bytes(_npz_bytes(**_valid_arrays()))
    assert load_contact_sets(good).counts.tolist() == [2]

    cases = {}
    garbage = tmp_path / "garbage.npz"
    garbage.write_bytes(np.random.default_rng(0).bytes(1000))
    cases[garbage] = "not a readable .npz archive"
    single = tmp_path / "single.npy"
    np.save(single, np.zeros(3))
    cases[single] = "single .npy array"
    truncated = tmp_path / "truncated.npz"
    truncated.write_bytes(good.read_bytes()[:-200])
    cases[truncated] = "not a readable .npz archive|truncated or corrupt"
    foreign = tmp_path / "foreign.npz"
    foreign.write_bytes(_npz_bytes(a=np.zeros(3)))
    cases[foreign] = "not a skcontact ContactSets file"
    arrays = _valid_arrays()
    arrays["__skcontact_version__"] = np.array(7)
    newer = tmp_path / "newer.npz"
    newer.write_bytes(_npz_bytes(**arrays))
    cases[newer] = "format version 7.*Upgrade"
    arrays = _valid_arrays()
    arrays["offsets"] = np.array([0, 5])
    inconsistent = tmp_path / "inconsistent.npz"
    inconsistent.write_bytes(_npz_bytes(**arrays))
    cases[inconsistent] = "inconsistent contents: offsets must"
    arrays = _valid_arrays()
    del arrays["points"]
    missing = tmp_path / "missing.npz"
    missing.write_bytes(_npz_bytes(**arrays))
    cases[missing] = "required entry 'points' is missing"
    arrays = _valid_arrays()
    arrays["meta__y"] = np.zeros(4)
    badmeta = tmp_path / "badmeta.npz"
    badmeta.write_bytes(_npz_bytes(**arrays))
    cases[badmeta] = r"metadata\['y'\] must have one row per sample"
    for path, pattern in cases.items():
        with pytest.raises(ValueError, match=pattern) as info:
            load_contact_sets(path)
        assert path.name in str(info.value)
    # A corrupted member (bad CRC) inside an otherwise valid zip.
    data = bytearray(good.read_bytes())
    with zipfile.ZipFile(io.BytesIO(bytes(data))) as zf:
        info = zf.getinfo("points.npy")
    data[info.header_offset + 30 + len(info.filename) + 130] ^= 0xFF
    crc = tmp_path / "crc.npz"
    crc.write_bytes(bytes(data))
    with pytest.raises(ValueError, match="crc.npz"):
        load_contact_sets(crc)
    with pytest.raises(FileNotFoundError):
        load_contact_sets(tmp_path / "absent.npz")


# ---------------------------------------------------------------- pandas tables
def _reference_sets(df, sample_column, feature_columns):
    """Slow reference: group rows by first appearance of the sample id, keeping row order."""
    order, groups = [], {}
    for _, row in df.iterrows():
        sid = row[sample_column]
        if sid not in groups:
            order.append(sid)
            groups[sid] = []
        groups[sid].append([float(row[c]) for c in feature_columns])
    return order, [np.array(groups[s]).reshape(-1, len(feature_columns)) for s in order]


def test_to_dataframe_layout():
    X = ContactSets.from_list(
        [np.arange(12.0).reshape(2, 6), np.empty((0, 6))],
        metadata={"label": ["push", "lift"], "origin": [[1.0, 2.0, 3.0], [4.0, 5.0, 6.0]]},
    )
    df = to_dataframe(X)
    assert list(df.columns) == [
        "sample",
        *default_feature_columns(6),
        "meta:label",
        "meta:origin[0]",
        "meta:origin[1]",
        "meta:origin[2]",
    ]
    assert df["sample"].tolist() == [0, 0, 1]
    np.testing.assert_array_equal(df[["x", "y", "z", "nx", "ny", "nz"]].to_numpy()[:2], X[0])
    assert df.iloc[2][["x", "nz"]].isna().all()
    assert df["meta:label"].tolist() == ["push", "push", "lift"]
    assert df["meta:origin[2]"].tolist() == [3.0, 3.0, 6.0]
    df2 = to_dataframe(
        X, columns=list("abcdef"), sample_column="trial", metadata=False, keep_empty=False
    )
    assert list(df2.columns) == ["trial", *"abcdef"] and len(df2) == 2
    with pytest.raises(ValueError, match="columns has 2 names but the contacts have 6"):
        to_dataframe(X, columns=["a", "b"])
    assert default_feature_columns(12)[-3:] == ["tx", "ty", "tz"]
    assert default_feature_columns(9)[6:] == ["fx", "fy", "fz"]


@settings(max_examples=30, deadline=None)
@given(X=datasets())
def test_dataframe_round_trip(X):
    _assert_same(X, from_dataframe(to_dataframe(X)))


@settings(max_examples=25, deadline=None)
@given(X=datasets())
def test_csv_round_trip_is_exact(tmp_path_factory, X):
    path = tmp_path_factory.mktemp("csv") / "contacts.csv"
    write_contacts_csv(path, X)
    Y = read_contacts_csv(path)
    _assert_same(X, Y, dtypes=len(X) > 0)  # a CSV without rows cannot carry dtypes


@settings(max_examples=15, deadline=None)
@given(X=datasets())
def test_parquet_round_trip(tmp_path_factory, X):
    pytest.importorskip("pyarrow")
    path = tmp_path_factory.mktemp("pq") / "contacts.parquet"
    write_contacts_parquet(path, X)
    _assert_same(X, read_contacts_parquet(path))


def test_user_table_with_string_ids_and_per_sample_columns():
    rng = np.random.default_rng(0)
    trials = ["t3", "t1", "t3", "t2", "t1", "t3"]
    label = {"t1": "lift", "t2": "push", "t3": "lift"}
    df = pd.DataFrame(
        {
            "trial": trials,
            "px": rng.normal(size=6),
            "py": rng.normal(size=6),
            "pz": rng.normal(size=6),
            "outcome": [label[t] for t in trials],
            "note": ["x"] * 6,
        }
    )
    X = from_dataframe(
        df, sample_column="trial", feature_columns=["px", "py", "pz"], metadata_columns=["outcome"]
    )
    order, sets = _reference_sets(df, "trial", ["px", "py", "pz"])
    assert X.metadata["trial"].tolist() == order == ["t3", "t1", "t2"]
    assert X.metadata["outcome"].tolist() == ["lift", "lift", "push"]
    for got, want in zip(X, sets):
        np.testing.assert_array_equal(got, want)
    # Without conventional names, the features must be named (never "every other column").
    with pytest.raises(ValueError, match=r"none of the conventional.*'note'.*feature_columns="):
        from_dataframe(df, sample_column="trial", metadata_columns=["outcome"])
    with pytest.raises(ValueError, match="feature column 'note' has dtype"):
        from_dataframe(df, sample_column="trial", feature_columns=["px", "note"])
    df.loc[4, "outcome"] = "push"
    with pytest.raises(ValueError, match="sample 1: metadata column 'outcome' is not constant"):
        from_dataframe(
            df,
            sample_column="trial",
            feature_columns=["px", "py", "pz"],
            metadata_columns=["outcome"],
        )
    with pytest.raises(ValueError, match="n_samples applies only"):
        from_dataframe(df, sample_column="trial", feature_columns=["px"], n_samples=5)


def test_integer_ids_with_gaps_partial_nan_and_missing_ids():
    df = pd.DataFrame(
        {
            "sample": [3, 0, 3],
            "a": [1.0, 2.0, 3.0],
            "meta:w": [0.5, 1.5, 0.5],
            "meta:s": ["p", "q", "p"],
        }
    )
    X = from_dataframe(df, feature_columns=["a"], n_samples=5)
    assert X.counts.tolist() == [1, 0, 0, 2, 0]
    np.testing.assert_array_equal(X[3], [[1.0], [3.0]])
    np.testing.assert_array_equal(X.metadata["w"], [1.5, np.nan, np.nan, 0.5, np.nan])
    assert X.metadata["s"].tolist() == ["q", "", "", "p", ""]
    bad = df.assign(b=[1.0, np.nan, 2.0])
    with pytest.raises(ValueError, match="sample 0: contact in table row 1 has some but not all"):
        from_dataframe(bad, feature_columns=["a", "b"])
    with pytest.raises(ValueError, match="table row 2 has no sample id"):
        from_dataframe(df.assign(sample=[1.0, 2.0, np.nan]), feature_columns=["a"])
    with pytest.raises(ValueError, match="no sample-id column 'trial'"):
        from_dataframe(df, sample_column="trial")
    with pytest.raises(ValueError, match="no column 'zz'"):
        from_dataframe(df, feature_columns=["zz"])
    with pytest.raises(ValueError, match="do not form a full array"):
        from_dataframe(df.assign(**{"meta:o[0]": 1.0, "meta:o[2]": 2.0}), feature_columns=["a"])
    with pytest.raises(TypeError, match="pandas DataFrame"):
        from_dataframe({"sample": [0]})
    with pytest.raises(ValueError, match="non-finite"):
        from_dataframe(df.assign(a=[1.0, np.inf, 2.0]), feature_columns=["a"])


def test_csv_user_file_with_options(tmp_path):
    path = tmp_path / "log.csv"
    path.write_text("id;x;y;z;grasp\n0;0.1;0.2;0.3;ok\n0;0.4;0.5;0.6;ok\n2;1;2;3;NA\n")
    X = read_contacts_csv(path, sample_column="id", metadata_columns=["grasp"], sep=";")
    assert X.counts.tolist() == [2, 0, 1]
    assert X.metadata["grasp"].tolist() == ["ok", "", "NA"]
    np.testing.assert_array_equal(X[2], [[1.0, 2.0, 3.0]])


def test_csv_ambiguous_strings_need_a_dtype(tmp_path):
    X = ContactSets.from_list(
        [np.ones((1, 3)), np.empty((0, 3))], metadata={"code": ["007", ""], "w": [1.0, np.nan]}
    )
    path = tmp_path / "codes.csv"
    write_contacts_csv(path, X)
    # The typed header written by write_contacts_csv keeps "007" and "" as strings.
    _assert_same(X, read_contacts_csv(path))
    # A CSV from elsewhere (no header) stores no dtypes: the documented limit, and its way out.
    lines = path.read_text().splitlines(keepends=True)
    assert lines[0].startswith("# skcontact-table ")
    path.write_text("".join(lines[1:]))
    assert read_contacts_csv(path).metadata["code"].dtype.kind == "f"
    _assert_same(X, read_contacts_csv(path, dtype={"meta:code": str}))


def test_users_table_with_string_ids_label_and_extra_column_documented_call():
    # Issue #21: the label must never become a feature; ids, label and extra column are kept.
    rng = np.random.default_rng(3)
    grasps = ["g002", "g000", "g002", "g001", "g000", "g002"]
    label = {"g000": 1, "g001": 0, "g002": 1}
    df = pd.DataFrame(
        {
            "grasp": grasps,
            **{c: rng.normal(size=6) for c in ["x", "y", "z", "nx", "ny", "nz"]},
            "label": np.array([label[g] for g in grasps], dtype=np.int8),
            "operator": ["ann" if g != "g001" else "bob" for g in grasps],
        }
    )
    X = ContactSets.from_table(df, sample_column="grasp")  # the README's call
    assert X.n_features == 6
    order, sets = _reference_sets(df, "grasp", ["x", "y", "z", "nx", "ny", "nz"])
    assert order == ["g002", "g000", "g001"]  # order of first appearance
    for got, want in zip(X, sets):
        np.testing.assert_array_equal(got, want)
    assert X.metadata["grasp"].tolist() == order and X.metadata["grasp"].dtype.kind == "U"
    assert X.metadata["label"].tolist() == [1, 1, 0] and X.metadata["label"].dtype == np.int8
    assert X.metadata["operator"].tolist() == ["ann", "ann", "bob"]
    assert X.metadata["operator"].dtype.kind == "U"
    assert sorted(X.metadata) == ["grasp", "label", "operator"]
    # Integer ids keep their dtype too when used as labels.
    Y = from_dataframe(
        df.assign(grasp=[int(g[1:]) + 10 for g in grasps]), sample_column="grasp", ids="labels"
    )
    assert Y.metadata["grasp"].tolist() == [12, 10, 11] and Y.metadata["grasp"].dtype == np.int64
