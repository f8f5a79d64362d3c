"""Blocked, float32, streaming and multi-process paths of the kernel matrices.

Every path must reproduce the direct float64 computation bit for bit (float32: the float64
result cast), whatever the tiling, the thread count or the joblib backend.
"""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from joblib import parallel_config
from sklearn import config_context

from skcontact import ContactSets
from skcontact.kernels import (
    BhattacharyyaKernel,
    NormalizedExpectedLikelihoodKernel,
    _engine,
    bhattacharyya_kernel,
    clear_cache,
)
from skcontact.kernels import _nel_engine as nel_engine
from skcontact.kernels._blocks import dispatch, iter_gram_blocks


def _sets(n, d=6, seed=0, max_contacts=8, scale=0.05):
    rng = np.random.default_rng(seed)
    sets = [rng.normal(size=(int(rng.integers(0, max_contacts + 1)), d)) * scale for _ in range(n)]
    return ContactSets.from_list(sets, n_features=d)


def _bhat(**kw):
    return BhattacharyyaKernel(sigma_p=0.03, sigma_n=0.05, **kw)


def _nel(**kw):
    return NormalizedExpectedLikelihoodKernel(sigma_p=0.05, sigma_n=0.08, **kw)


def _numpy_bhattacharyya(A, B, diag_add):
    """Independent NumPy reference: closed-form Bhattacharyya coefficient of Gaussian fits."""
    K = np.zeros((len(A), len(B)))
    for a, x in enumerate(A):
        for b, y in enumerate(B):
            if len(x) == 0 or len(y) == 0:
                K[a, b] = float(len(x) == 0 and len(y) == 0)
                continue
            cx = np.cov(x.T, bias=True).reshape(x.shape[1], -1) + np.diag(diag_add)
            cy = np.cov(y.T, bias=True).reshape(y.shape[1], -1) + np.diag(diag_add)
            s = 0.5 * (cx + cy)
            dm = x.mean(0) - y.mean(0)
            db = dm @ np.linalg.solve(s, dm) / 8 + 0.5 * (
                np.linalg.slogdet(s)[1]
                - 0.5 * (np.linalg.slogdet(cx)[1] + np.linalg.slogdet(cy)[1])
            )
            K[a, b] = np.exp(-db)
    return K


@pytest.fixture(autouse=True)
def _fresh_cache():
    clear_cache()
    yield
    clear_cache()


def test_float32_equals_float64_cast_and_reference():
    X, Y = _sets(90, seed=1), _sets(30, seed=2)
    k64 = _bhat(cache=False).fit(X)
    k32 = _bhat(cache=False, dtype=np.float32).fit(X)
    K = k64.transform(X)
    # The float64 values themselves agree with an independent NumPy reference.
    diag = np.array([0.03**2] * 3 + [0.05**2] * 3) + 1e-6
    np.testing.assert_allclose(K[:12, :15], _numpy_bhattacharyya(X[:12], X[:15], diag), atol=1e-10)
    for got, ref in [
        (k32.fit_transform(X), k64.fit_transform(X)),
        (k32.transform(Y), k64.transform(Y)),
        (k32.transform(X[5:40]), k64.transform(X[5:40])),
    ]:
        assert got.dtype == np.float32
        assert np.array_equal(got, ref.astype(np.float32))
    got = bhattacharyya_kernel(Y, X, sigma_p=0.03, sigma_n=0.05, dtype=np.float32)
    assert np.array_equal(got, k64.transform(Y).astype(np.float32))


@pytest.mark.parametrize("make", [_bhat, _nel], ids=["bhattacharyya", "nel"])
def test_float32_symmetric_and_cached_paths(make):
    X = _sets(150, seed=3)
    ref = make(cache=False).fit_transform(X)
    # Uncached symmetric (Bhattacharyya: native strips; NEL: generic blocks).
    K32 = make(cache=False, dtype=np.float32).fit_transform(X)
    assert K32.dtype == np.float32 and np.array_equal(K32, ref.astype(np.float32))
    # Cached: folds sliced from the float64 root Gram, cast.
    train, test = np.arange(0, 150, 2), np.arange(1, 150, 2)
    k = make(dtype=np.float32).fit(X[train])
    for rows in (test, train):
        got = k.transform(X[rows])
        assert got.dtype == np.float32
        assert np.array_equal(got, ref[np.ix_(rows, train)].astype(np.float32))


@pytest.mark.parametrize("make", [_bhat, _nel], ids=["bhattacharyya", "nel"])
def test_generic_blocked_symmetric_matches(make, monkeypatch):
    # Force the base's generic float32 path (row blocks of cross Grams) for both kernels.
    X = _sets(200, seed=4)
    ref = make(cache=False).fit_transform(X)
    kern = make(cache=False, dtype=np.float32)
    monkeypatch.setattr(type(kern), "_native_dtype", False)
    with config_context(working_memory=0.01):  # 10 KiB blocks: many small row blocks
        K = kern.fit_transform(X)
    assert np.array_equal(K, ref.astype(np.float32))


@pytest.mark.parametrize("make", [_bhat, _nel], ids=["bhattacharyya", "nel"])
def test_transform_blocks_are_bitwise_identical(make):
    X, Y = _sets(120, seed=5), _sets(70, seed=6)
    k = make(cache=False).fit(X)
    refs = [k.transform(Y), k.transform(X[::-3]), k.transform(X[10:50])]
    calls = []
    original = k._set_statistics

    def counting(Z):
        calls.append(len(Z))
        return original(Z)

    k._set_statistics = counting
    # working_memory in MiB: 0.002 MiB ~ 2 KiB, i.e. one row of 120 values per block.
    for memory in (0.002, 0.05):
        calls.clear()
        with config_context(working_memory=memory):
            got = [k.transform(Y), k.transform(X[::-3]), k.transform(X[10:50])]
        assert len(calls) > 3 and max(calls) < 70  # really computed in several row blocks
        for g, r in zip(got, refs):
            assert np.array_equal(g, r)


@settings(max_examples=15, deadline=None)
@given(
    n=st.integers(1, 60),
    block_rows=st.integers(1, 70),
    seed=st.integers(0, 2**16),
    with_y=st.booleans(),
    dtype=st.sampled_from([None, np.float32, np.float64]),
)
def test_iter_gram_blocks_streams_the_direct_matrix(n, block_rows, seed, with_y, dtype):
    X = _sets(n, seed=seed)
    Y = _sets(17, seed=seed + 1) if with_y else None
    kern = _bhat()
    ref = kern.fit(X if Y is None else Y).transform(X) if Y is not None else kern.fit_transform(X)
    pieces = list(iter_gram_blocks(kern, X, Y, block_rows=block_rows, dtype=dtype))
    assert [p[0].start for p in pieces] == list(range(0, n, block_rows))
    assert all(b.shape[0] <= block_rows for _, b in pieces)
    K = np.concatenate([b for _, b in pieces])
    want = ref if dtype is None else ref.astype(dtype)
    assert K.dtype == want.dtype and np.array_equal(K, want)


def test_iter_gram_blocks_nel_default_blocks_and_kernel_untouched():
    X = _sets(80, seed=7)
    kern = _nel(cache=True)
    ref = _nel(cache=False).fit_transform(X)
    with config_context(working_memory=0.01):
        pieces = list(iter_gram_blocks(kern, X))
    assert len(pieces) > 1
    assert np.array_equal(np.concatenate([b for _, b in pieces]), ref)
    assert not hasattr(kern, "X_fit_") and kern.cache is True


def test_iter_gram_blocks_validation():
    X = _sets(5)
    with pytest.raises(ValueError, match="block_rows"):
        next(iter_gram_blocks(_bhat(), X, block_rows=0))
    with pytest.raises(TypeError, match="block_rows"):
        next(iter_gram_blocks(_bhat(), X, block_rows=2.5))
    with pytest.raises(ValueError, match="dtype"):
        next(iter_gram_blocks(_bhat(), X, dtype=np.int32))
    with pytest.raises(ValueError, match="features"):
        next(iter_gram_blocks(_bhat(), X, _sets(3, d=3)))


@pytest.mark.parametrize("dtype", [np.int64, "float16", "banana"])
def test_invalid_dtype_parameter(dtype):
    with pytest.raises(ValueError, match="dtype must be"):
        _bhat(dtype=dtype).fit(_sets(4))
    with pytest.raises(ValueError, match="dtype must be"):
        _nel(dtype=dtype).fit(_sets(4))


def test_empty_transform_keeps_dtype():
    k = _bhat(dtype=np.float32).fit(_sets(4))
    assert k.transform(ContactSets.from_list([], n_features=6)).dtype == np.float32


@pytest.mark.parametrize("backend", ["threading", "multiprocessing"])
def test_engine_backends_agree(backend, monkeypatch):
    # Threads write into the output in place; process workers return their blocks, which
    # the caller assembles (multiprocessing has no result generator: the list fallback).
    X, Y = _sets(260, seed=8), _sets(90, seed=9)
    K_ref = _bhat(cache=False).fit_transform(X)
    C_ref = _bhat(cache=False).fit(X).transform(Y)
    N_ref = _nel(cache=False).fit_transform(X)
    NC_ref = _nel(cache=False).fit(X).transform(Y)
    monkeypatch.setattr(_engine, "PARALLEL_MIN_PAIRS", 1)
    monkeypatch.setattr(nel_engine, "_SERIAL_PAIRS", 0)
    with parallel_config(backend=backend, n_jobs=2):
        assert np.array_equal(_bhat(cache=False).fit_transform(X), K_ref)
        assert np.array_equal(_bhat(cache=False).fit(X).transform(Y), C_ref)
        K32 = _bhat(cache=False, dtype=np.float32).fit_transform(X)
        assert np.array_equal(K32, K_ref.astype(np.float32))
        assert np.array_equal(_nel(cache=False).fit_transform(X), N_ref)
        assert np.array_equal(_nel(cache=False).fit(X).transform(Y), NC_ref)


def _fill_task(out, value, r0, r1):
    if out is not None:
        out[r0:r1] = value
        return None
    return r0, np.full((r1 - r0, 3), value, dtype=np.float64)


def _place(out, result):
    r0, block = result
    out[r0 : r0 + block.shape[0]] = block


@pytest.mark.parametrize("backend", ["threading", "multiprocessing"])
def test_dispatch_in_place_or_returned(backend):
    out = np.zeros((10, 3))
    args = [(float(a + 1), a, a + 1) for a in range(10)]
    with parallel_config(backend=backend, n_jobs=2):
        dispatch(_fill_task, args, out, _place, 2)
    np.testing.assert_array_equal(out[:, 0], np.arange(1, 11))


def test_thread_count_and_task_sizes_do_not_change_values(monkeypatch):
    X = _sets(300, seed=10)
    ref = _bhat(cache=False).fit_transform(X)
    monkeypatch.setattr(_engine, "PARALLEL_MIN_PAIRS", 1)
    for task_bytes in (1, 4096, 2**26):
        monkeypatch.setattr("skcontact.kernels._blocks.TASK_BYTES", task_bytes)
        for n_jobs in (1, 2, 3):
            assert np.array_equal(_bhat(cache=False, n_jobs=n_jobs).fit_transform(X), ref)
