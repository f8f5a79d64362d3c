"""Tests for the ContactSets container and check_contact_sets."""

import pickle

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from sklearn.model_selection import KFold, StratifiedKFold
from sklearn.utils import _safe_indexing

from skcontact import ContactSets
from skcontact.utils import check_contact_sets


@st.composite
def ragged_sets(draw, min_samples=0, max_samples=8):
    d = draw(st.sampled_from([3, 6, 9]))
    n = draw(st.integers(min_samples, max_samples))
    counts = draw(st.lists(st.integers(0, 5), min_size=n, max_size=n))
    seed = draw(st.integers(0, 2**31 - 1))
    rng = np.random.default_rng(seed)
    return [rng.normal(size=(c, d)) for c in counts], d


def _assert_same_sets(a, b):
    assert len(a) == len(b)
    for x, y in zip(a, b):
        np.testing.assert_array_equal(x, y)


@settings(max_examples=60, deadline=None)
@given(ragged_sets())
def test_round_trips_list_padded_table(data):
    sets, d = data
    cs = ContactSets.from_list(sets, n_features=d)
    assert len(cs) == len(sets)
    assert cs.n_features == d
    np.testing.assert_array_equal(cs.counts, [len(s) for s in sets])
    _assert_same_sets(cs.to_list(), sets)

    padded = cs.to_padded()
    assert padded.shape[0] == len(sets)
    _assert_same_sets(ContactSets.from_padded(padded).to_list(), sets)

    ids, values = cs.to_table()
    back = ContactSets.from_table(values, sample_ids=ids, n_samples=len(sets))
    _assert_same_sets(back.to_list(), sets)
    _assert_same_sets(list(back), sets)


@settings(max_examples=25, deadline=None)
@given(ragged_sets(min_samples=1))
def test_round_trip_pandas_table(data):
    pd = pytest.importorskip("pandas")
    sets, d = data
    cs = ContactSets.from_list(sets, n_features=d)
    ids, values = cs.to_table()
    frame = pd.DataFrame(values, columns=[f"f{k}" for k in range(d)])
    # Shuffle rows: the table constructor groups by sample id, keeping order within a sample.
    frame.insert(0, "grasp", ids)
    order = np.random.default_rng(0).permutation(len(frame))
    shuffled = frame.iloc[order]
    back = ContactSets.from_table(shuffled, sample_column="grasp", n_samples=len(sets))
    for i, s in enumerate(sets):
        rows = order[ids[order] == i]
        np.testing.assert_array_equal(back[i], values[np.sort(rows)][np.argsort(np.argsort(rows))])
        np.testing.assert_array_equal(np.sort(back[i], axis=0), np.sort(s, axis=0))


def test_empty_sets_and_empty_dataset():
    cs = ContactSets.from_list([np.empty((0, 6)), np.ones((2, 6)), []])
    np.testing.assert_array_equal(cs.counts, [0, 2, 0])
    assert cs[2].shape == (0, 6)
    empty = ContactSets.from_list([], n_features=3)
    assert len(empty) == 0 and empty.n_features == 3
    assert empty.to_padded().shape == (0, 0, 3)
    assert "n_samples=0" in repr(empty)


@st.composite
def sets_and_key(draw):
    sets, d = draw(ragged_sets(min_samples=1, max_samples=10))
    n = len(sets)
    kind = draw(st.sampled_from(["slice", "array", "mask", "ellipsis"]))
    if kind == "slice":
        start = draw(st.integers(-n, n))
        stop = draw(st.integers(-n, n))
        step = draw(st.sampled_from([1, 2, -1, 3]))
        key = slice(start, stop, step)
    elif kind == "mask":
        key = np.array(draw(st.lists(st.booleans(), min_size=n, max_size=n)))
    else:
        key = np.array(draw(st.lists(st.integers(-n, n - 1), max_size=12)), dtype=np.int64)
        if kind == "ellipsis":
            key = (key, Ellipsis)
    return sets, d, key


@settings(max_examples=80, deadline=None)
@given(sets_and_key())
def test_indexing_matches_list_semantics(data):
    sets, d, key = data
    meta = np.arange(len(sets) * 3, dtype=float).reshape(len(sets), 3)
    cs = ContactSets.from_list(sets, n_features=d, metadata={"origin": meta})
    plain_key = key[0] if isinstance(key, tuple) else key
    positions = np.arange(len(sets))[plain_key]
    expected = [sets[i] for i in positions]
    view = cs[key]
    assert isinstance(view, ContactSets)
    _assert_same_sets(view.to_list(), expected)
    np.testing.assert_array_equal(view.indices, positions)
    np.testing.assert_array_equal(view.metadata["origin"], meta[positions])
    assert view.source == cs.source
    assert view.root is cs
    assert view.shape == (len(expected),)


@settings(max_examples=60, deadline=None)
@given(ragged_sets(min_samples=2, max_samples=10), st.data())
def test_views_of_views_keep_global_indices(data, draw):
    sets, d = data
    n = len(sets)
    meta = np.random.default_rng(1).normal(size=(n, 3, 3))
    cs = ContactSets.from_list(sets, n_features=d, metadata={"rotation": meta})
    first = np.array(draw.draw(st.lists(st.integers(0, n - 1), min_size=1, max_size=8)))
    view = cs[first]
    second = np.array(draw.draw(st.lists(st.integers(0, len(first) - 1), max_size=8)), dtype=int)
    vv = view[second]
    glob = first[second]
    np.testing.assert_array_equal(vv.indices, glob)
    np.testing.assert_array_equal(vv.root_rows, glob)
    np.testing.assert_array_equal(vv.metadata["rotation"], meta[glob])
    _assert_same_sets(vv.to_list(), [sets[i] for i in glob])
    assert vv.root is cs and vv.source == cs.source
    # Integer indexing on a view returns the set itself.
    if len(glob):
        np.testing.assert_array_equal(vv[0], sets[glob[0]])
        np.testing.assert_array_equal(vv[-1], sets[glob[-1]])


def test_int_indexing_and_errors():
    cs = ContactSets.from_list([np.zeros((1, 3)), np.ones((2, 3))])
    np.testing.assert_array_equal(cs[1], np.ones((2, 3)))
    np.testing.assert_array_equal(cs[np.int64(-2)], np.zeros((1, 3)))
    with pytest.raises(IndexError):
        cs[2]
    with pytest.raises(IndexError):
        cs[np.array([0, 5])]
    with pytest.raises(IndexError):
        cs[np.array([True])]
    with pytest.raises(IndexError):
        cs[np.array([0.5])]


def test_safe_indexing_and_kfold_views():
    rng = np.random.default_rng(0)
    sets = [rng.normal(size=(rng.integers(0, 6), 6)) for _ in range(23)]
    cs = ContactSets.from_list(sets)
    view = _safe_indexing(cs, np.array([3, 1, 4]))
    assert isinstance(view, ContactSets)
    np.testing.assert_array_equal(view.indices, [3, 1, 4])
    mask_view = _safe_indexing(cs, np.arange(23) % 2 == 0)
    assert isinstance(mask_view, ContactSets)
    seen = []
    for train, test in KFold(5, shuffle=True, random_state=0).split(cs):
        tr, te = _safe_indexing(cs, train), _safe_indexing(cs, test)
        assert isinstance(tr, ContactSets) and isinstance(te, ContactSets)
        assert tr.source == te.source == cs.source
        assert not set(tr.indices) & set(te.indices)
        seen.extend(te.indices.tolist())
        # Views of views (inner CV) keep global indices.
        inner = _safe_indexing(tr, np.array([0, 2]))
        np.testing.assert_array_equal(inner.indices, tr.indices[[0, 2]])
    assert sorted(seen) == list(range(23))
    y = np.arange(23) % 2
    for train, _ in StratifiedKFold(3).split(cs, y):
        assert isinstance(_safe_indexing(cs, train), ContactSets)


def test_pickle_round_trip_drops_caches():
    cs = ContactSets.from_list([np.eye(3), np.ones((1, 3))], metadata={"axis": np.eye(3)[:2]})
    cs._cache_moments = np.zeros(1000)
    view = cs[[1]]
    for obj in (cs, view):
        back = pickle.loads(pickle.dumps(obj))
        _assert_same_sets(back.to_list(), obj.to_list())
        np.testing.assert_array_equal(back.indices, obj.indices)
        assert back.source == obj.source
        assert not any(k.startswith("_cache") for k in vars(back))
        np.testing.assert_array_equal(back.metadata["axis"], obj.metadata["axis"])


def test_concatenate_and_repr():
    a = ContactSets.from_list([np.zeros((2, 3))], metadata={"origin": np.zeros((1, 3))})
    b = ContactSets.from_list(
        [np.ones((1, 3)), np.empty((0, 3))], metadata={"origin": np.ones((2, 3))}
    )
    c = ContactSets.concatenate([a, b])
    np.testing.assert_array_equal(c.counts, [2, 1, 0])
    np.testing.assert_array_equal(c.metadata["origin"][:, 0], [0, 1, 1])
    assert c.source not in (a.source, b.source)
    text = repr(c)
    assert "n_samples=3" in text and "n_features=3" in text and "origin" in text
    with pytest.raises(ValueError, match="different n_features"):
        ContactSets.concatenate([a, ContactSets.from_list([np.zeros((1, 6))])])


def test_map_shares_derived_root_between_views():
    rng = np.random.default_rng(0)
    cs = ContactSets.from_list([rng.normal(size=(3, 3)) for _ in range(10)])
    calls = []

    def double(sets):
        calls.append(len(sets))
        return 2 * sets.points, sets.offsets, None

    a = cs[[0, 1, 2]].map(double, tag="double")
    b = cs[[7, 8]].map(double, tag="double")
    assert a.source == b.source != cs.source
    assert a.root is b.root
    np.testing.assert_array_equal(a.indices, [0, 1, 2])
    np.testing.assert_array_equal(b[1], 2 * cs[8])
    assert calls == [10]  # the root was mapped once
    other = cs[[0]].map(double, tag="triple")
    assert other.source != a.source


@pytest.mark.parametrize(
    ("bad", "error", "pattern"),
    [
        ([np.zeros((2, 3)), np.array([[0.0, np.nan, 1.0]])], ValueError, "sample 1.*non-finite"),
        ([np.zeros((2, 3)), np.zeros((1, 3)), np.full((1, 3), np.inf)], ValueError, "sample 2"),
        ([np.zeros((2, 3)), np.zeros((2, 6))], ValueError, "sample 1 has contacts with 6 features"),
        ([np.zeros((2, 3)), np.zeros(3)], ValueError, "sample 1 must be a 2-D"),
        ([np.zeros((2, 3, 1))], ValueError, "sample 0 must be a 2-D"),
        ([np.zeros((1, 3)), [["a", "b", "c"]]], TypeError, "sample 1"),
        (42, TypeError, "must be a ContactSets"),
        ("abc", TypeError, "must be a ContactSets"),
        ({"a": 1}, TypeError, "must be a ContactSets"),
        (np.zeros((4, 3)), ValueError, "2-D array"),
        (np.zeros(4), ValueError, "NaN-padded"),
    ],
)
def test_bad_input_errors_name_the_sample(bad, error, pattern):
    with pytest.raises(error, match=pattern):
        check_contact_sets(bad)


def test_padded_errors():
    arr = np.zeros((3, 2, 3))
    arr[2, 1, 0] = np.nan
    with pytest.raises(ValueError, match="sample 2 .*some but not all"):
        check_contact_sets(arr)
    arr = np.zeros((3, 2, 3))
    arr[1, 0, 2] = np.inf
    with pytest.raises(ValueError, match="sample 1 contains an infinite"):
        check_contact_sets(arr)


def test_n_features_and_non_empty_checks():
    cs = ContactSets.from_list([np.zeros((1, 3))])
    with pytest.raises(ValueError, match="6 are expected"):
        check_contact_sets(cs, n_features=6)
    with pytest.raises(ValueError, match="holds no samples"):
        check_contact_sets([], ensure_non_empty=True, n_features=3)
    with pytest.raises(ValueError, match="every set is empty"):
        check_contact_sets([[], []])
    assert check_contact_sets(cs) is cs


def test_constructor_and_metadata_errors():
    with pytest.raises(ValueError, match="offsets must start at 0"):
        ContactSets(np.zeros((3, 3)), [0, 2])
    with pytest.raises(ValueError, match="sample 1 contains a non-finite"):
        ContactSets(np.array([[0.0, 0, 0], [np.nan, 0, 0]]), [0, 1, 2])
    with pytest.raises(ValueError, match=r"metadata\['origin'\] must have one row per sample"):
        ContactSets.from_list([np.zeros((1, 3))], metadata={"origin": np.zeros((2, 3))})
    with pytest.raises(ValueError, match="non-negative integers"):
        ContactSets.from_table(np.zeros((2, 3)), sample_ids=[0, -1])
    with pytest.raises(ValueError, match="sample 1: contact in table row 1"):
        ContactSets.from_table(np.array([[0.0, 0], [np.nan, 1]]), sample_ids=[0, 1])


def test_empty_list_without_width_gives_empty_dataset():
    empty = check_contact_sets([])
    assert len(empty) == 0 and empty.points.shape == (0, 0)


def test_save_load_methods_round_trip(tmp_path):
    meta = {"origin": np.arange(6.0).reshape(2, 3), "kind": np.array(["box", "arch"])}
    cs = ContactSets.from_list([np.ones((2, 3)), np.empty((0, 3))], metadata=meta)
    path = tmp_path / "sets.npz"
    cs.save(path)
    back = ContactSets.load(path)
    _assert_same_sets(back.to_list(), cs.to_list())
    np.testing.assert_array_equal(back.metadata["origin"], meta["origin"])
    np.testing.assert_array_equal(back.metadata["kind"], meta["kind"])


def test_lazy_views_gather_like_eager_copies_and_pickle_alone():
    rng = np.random.default_rng(7)
    sets = [rng.normal(size=(int(rng.integers(0, 6)), 4)) for _ in range(300)]
    cs = ContactSets.from_list(sets)
    rows = rng.permutation(300)[:120]
    view = cs[rows]
    # Views of a not yet gathered view, in every selection kind (contiguous, reversed, mask).
    for key in [slice(10, 40), slice(None, None, -1), rows[:50] % 120, np.arange(120) % 3 == 0]:
        child = view[key]
        expected = [sets[i] for i in rows[np.arange(120)[key]]]
        _assert_same_sets(child.to_list(), expected)
        assert child.n_features == 4 and child.points.shape == (sum(map(len, expected)), 4)
    _assert_same_sets(view.to_list(), [sets[i] for i in rows])
    # Pickles carry the gathered contacts, not a deferred reference into the parent's array.
    small = cs[rows[:5]]
    assert small._points is None  # deferred until needed
    loaded = pickle.loads(pickle.dumps(small))
    assert loaded._lazy is None
    _assert_same_sets(loaded.to_list(), [sets[i] for i in rows[:5]])


@pytest.mark.slow
def test_file_methods_work_after_importing_only_the_container(tmp_path):
    # ContactSets.save / load delegate to skcontact.io without importing it from the
    # container module; a fresh process that imports only the container must still save.
    import subprocess
    import sys

    code = (
        "import sys, numpy as np\n"
        "from skcontact._contact_sets import ContactSets\n"
        "X = ContactSets.from_list([np.ones((2, 3))])\n"
        f"p = X.save({str(tmp_path / 'a.npz')!r})\n"
        "assert ContactSets.load(p).counts.tolist() == [2]\n"
        "assert 'mujoco' not in sys.modules and 'matplotlib' not in sys.modules\n"
    )
    subprocess.run([sys.executable, "-c", code], check=True)


def test_container_module_never_imports_io():
    import ast
    import inspect

    import skcontact._contact_sets as module

    for node in ast.walk(ast.parse(inspect.getsource(module))):
        if isinstance(node, ast.ImportFrom):
            assert node.level == 0 or not (node.module or "").startswith("io")
            assert not (node.module or "").startswith("skcontact")


def test_multichannel_lives_beside_contact_sets():
    import skcontact
    import skcontact.kernels
    from skcontact._multichannel import MultiChannelContactSets, check_multichannel_contact_sets

    assert skcontact.MultiChannelContactSets is MultiChannelContactSets
    assert skcontact.kernels.MultiChannelContactSets is MultiChannelContactSets
    assert skcontact.kernels.check_multichannel_contact_sets is check_multichannel_contact_sets


def test_view_pickles_only_its_rows_and_keeps_provenance():
    rng = np.random.default_rng(0)
    X = ContactSets.from_list([rng.normal(size=(5, 6)) for _ in range(10000)])
    view = X[[3, 7]]
    blob = pickle.dumps(view)
    # Two sets of 5 x 6 float64 are 480 bytes; the whole dataset would be 2.4 MB.
    assert len(blob) < 4000, len(blob)
    back = pickle.loads(blob)
    assert back.is_view and back.root is X and back.source == X.source
    assert back.indices.tolist() == [3, 7] and back.root_rows.tolist() == [3, 7]
    _assert_same_sets(back.to_list(), [X[3], X[7]])


def test_unpickled_view_hits_the_gram_cache_with_identical_values():
    from skcontact.kernels import BhattacharyyaKernel, cache_info, clear_cache

    rng = np.random.default_rng(1)
    X = ContactSets.from_list([rng.normal(size=(int(rng.integers(1, 5)), 3)) for _ in range(40)])
    train, test = X[np.arange(0, 30)], X[np.arange(30, 40)]
    clear_cache()
    kernel = BhattacharyyaKernel(sigma_p=0.7).fit(X)
    kernel.transform(X)  # fills the cache with the whole dataset's Gram matrix
    direct = BhattacharyyaKernel(sigma_p=0.7).fit(train.to_list()).transform(test.to_list())
    hits = cache_info()["hits"]
    train2, test2 = pickle.loads(pickle.dumps((train, test)))
    K = BhattacharyyaKernel(sigma_p=0.7).fit(train2).transform(test2)
    assert cache_info()["hits"] > hits
    np.testing.assert_array_equal(K, BhattacharyyaKernel(sigma_p=0.7).fit(train).transform(test))
    np.testing.assert_allclose(K, direct, rtol=1e-12, atol=0)


def test_view_unpickled_without_its_root_is_its_own_dataset():
    import skcontact._contact_views as module

    X = ContactSets.from_list([np.full((1, 2), float(i)) for i in range(6)])
    a_blob, b_blob = pickle.dumps(X[[0, 1, 2]]), pickle.dumps(X[[3, 4, 5]])
    module._PICKLED_ROOTS.clear()  # as in another process
    a, b, a_again = pickle.loads(a_blob), pickle.loads(b_blob), pickle.loads(a_blob)
    assert not a.is_view and a.indices.tolist() == [0, 1, 2]
    # Different rows of one dataset must never share a token (the cache would mix them up);
    # the same rows may.
    assert a.source != b.source and a.source == a_again.source != X.source
    _assert_same_sets(b.to_list(), [X[3], X[4], X[5]])


@pytest.mark.filterwarnings("error")  # numpy's ComplexWarning would fail the test
@pytest.mark.parametrize(
    "bad",
    [
        [np.ones((2, 3)), np.ones((1, 3)) * (1 + 2j)],
        [np.ones((2, 3)), [[1 + 2j, 0.0, 0.0]]],
        [np.zeros((2, 3)), np.ones((1, 3), dtype=complex)],  # zero imaginary part: still refused
    ],
)
def test_complex_input_is_refused_naming_the_sample(bad):
    with pytest.raises(TypeError, match="sample 1 is complex"):
        check_contact_sets(bad)


@pytest.mark.filterwarnings("error")
def test_complex_padded_array_and_points_are_refused():
    padded = np.zeros((3, 2, 3), dtype=complex)
    padded[2, 1, 0] = 1j
    with pytest.raises(TypeError, match="sample 2 is complex"):
        check_contact_sets(padded)
    with pytest.raises(TypeError, match="must be real"):
        ContactSets(np.ones((1, 3)) * 1j, [0, 1])


@pytest.mark.parametrize("bad", [[np.zeros((3, 0))], [np.zeros((0, 0))], np.zeros((2, 1, 0))])
def test_contacts_without_features_are_refused(bad):
    with pytest.raises(ValueError, match="0 features"):
        check_contact_sets(bad)
    with pytest.raises(ValueError, match="0 features"):
        check_contact_sets(ContactSets(np.zeros((3, 0)), [0, 3]))


def test_kernel_refuses_contacts_without_features():
    from skcontact.kernels import BhattacharyyaKernel

    with pytest.raises(ValueError, match="0 features"):
        BhattacharyyaKernel().fit_transform([np.zeros((2, 0)), np.zeros((1, 0))])
