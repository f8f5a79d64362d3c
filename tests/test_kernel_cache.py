"""Tests of the Gram-matrix cache shared by the kernel transformers."""

import threading

import numpy as np
import pytest
from sklearn.model_selection import GridSearchCV, KFold
from sklearn.pipeline import make_pipeline
from sklearn.svm import SVC

from skcontact import ContactSets
from skcontact._cache import DERIVED_ROOTS, SET_STATISTICS
from skcontact.kernels import (
    BhattacharyyaKernel,
    cache_info,
    clear_cache,
    iso_grid,
    set_cache_limit,
)
from skcontact.kernels._base import _SetKernelBase
from skcontact.kernels._cache import GRAM_CACHE, GramCache

_BH_KEY = (BhattacharyyaKernel.__module__, "BhattacharyyaKernel")


@pytest.fixture(autouse=True)
def _fresh_cache():
    previous = set_cache_limit(512 * 2**20)
    clear_cache()
    yield
    clear_cache()
    set_cache_limit(previous)


def _problem(n=60, seed=0):
    rng = np.random.default_rng(seed)
    y = np.arange(n) % 2
    sets = []
    for label in y:
        x = rng.normal(scale=0.03, size=(int(rng.integers(1, 8)), 6))
        x[:, 1] += 0.02 * label
        x[:, 3:] += rng.normal(scale=0.3, size=3) + np.array([0, 0, 1])
        sets.append(x)
    return ContactSets.from_list(sets), y


def _strip_times(results):
    return {k: v for k, v in results.items() if not k.endswith("_time")}


@pytest.mark.slow
def test_grid_search_cached_equals_uncached_and_hits():
    X, y = _problem()
    grid = iso_grid(prefix="bhattacharyyakernel__")
    cv = KFold(5, shuffle=True, random_state=0)

    def run(cache):
        pipe = make_pipeline(BhattacharyyaKernel(cache=cache), SVC(kernel="precomputed"))
        return GridSearchCV(pipe, grid, cv=cv, return_train_score=True).fit(X, y)

    clear_cache()
    uncached = run(False)
    assert cache_info()["hits"] == 0 and cache_info()["entries"] == 0
    cached = run(True)
    info = cache_info()
    # 36 settings: one root Gram each (computed on its first fold), every other call hits.
    assert info["entries"] == 36
    assert info["hits"] >= 36 * (5 * 3 - 1)
    a, b = _strip_times(uncached.cv_results_), _strip_times(cached.cv_results_)
    assert a.keys() == b.keys()
    for key in a:
        if not isinstance(a[key], np.ndarray) or a[key].dtype == object:
            assert list(a[key]) == list(b[key]), key
        else:
            assert np.array_equal(a[key], b[key]), key
    assert uncached.best_params_ == cached.best_params_


def test_cached_slices_equal_direct_bitwise():
    X, _ = _problem(80)
    rng = np.random.default_rng(1)
    train = X[rng.permutation(80)[:50]]
    test = X[rng.permutation(80)[:30]]
    params = {"sigma_p": 0.02, "sigma_n": 0.2}
    direct = BhattacharyyaKernel(**params, cache=False).fit(train)
    cached = BhattacharyyaKernel(**params).fit(train)
    assert np.array_equal(cached.fit_transform(train), direct.fit_transform(train))
    assert cache_info()["entries"] == 1
    for Z in (test, X, train, X[::3], X[[5, 5, 7]]):
        assert np.array_equal(cached.transform(Z), direct.transform(Z))
    # Unrelated data with the same values is never sliced from the cache.
    hits = cache_info()["hits"]
    copy = ContactSets(X.points.copy(), X.offsets.copy())
    assert np.array_equal(cached.transform(copy), direct.transform(copy))
    assert cache_info()["hits"] == hits


def test_derived_datasets_share_a_root():
    X, _ = _problem(40)

    def shift(sets):
        return sets.points + 1.0, sets.offsets, None

    a = X[:30].map(shift, tag="shift-by-one")
    b = X[20:].map(shift, tag="shift-by-one")
    assert a.source == b.source
    kern = BhattacharyyaKernel().fit(a)
    K = kern.transform(b)
    assert cache_info()["entries"] == 1
    assert np.array_equal(K, BhattacharyyaKernel(cache=False).fit(a).transform(b))


def test_small_views_of_a_large_root_are_computed_directly_first():
    X, _ = _problem(400)
    kern = BhattacharyyaKernel()
    small = X[:10]
    kern.fit(small).transform(X[10:20])
    assert cache_info()["entries"] == 0  # 100 values requested, the root has 80,200
    # Repeated requests add up; once they reach the size of the root Gram it is computed.
    for start in range(20, 400, 10):
        kern.transform(X[start : start + 10])
    views = 0
    while cache_info()["entries"] == 0 and views < 1000:
        kern.transform(X[(views % 39) * 10 : (views % 39) * 10 + 10])
        views += 1
    assert cache_info()["entries"] == 1
    ref = BhattacharyyaKernel(cache=False).fit(small)
    assert np.array_equal(kern.transform(X[100:150]), ref.transform(X[100:150]))


def test_switching_off():
    X, _ = _problem(30)
    BhattacharyyaKernel(cache=False).fit(X[:20]).transform(X[20:])
    assert cache_info()["entries"] == 0 and cache_info()["misses"] == 0
    set_cache_limit(0)
    K = BhattacharyyaKernel().fit(X[:20]).transform(X[20:])
    assert cache_info()["entries"] == 0
    set_cache_limit(2**20)
    assert np.array_equal(BhattacharyyaKernel().fit(X[:20]).transform(X[20:]), K)
    assert cache_info()["entries"] == 1
    with pytest.raises(ValueError):
        set_cache_limit(-1)


def test_lru_eviction_and_byte_bound():
    cache = GramCache(max_bytes=3 * 800)
    for i in range(5):
        assert cache.put(("k", i), np.zeros(100))
    info = cache.info()
    assert info["entries"] == 3 and info["bytes"] == 2400
    assert cache.get(("k", 0)) is None and cache.get(("k", 1)) is None
    assert cache.get(("k", 2)) is not None  # now most recently used
    cache.put(("k", 5), np.zeros(100))
    assert cache.get(("k", 3)) is None and cache.get(("k", 2)) is not None
    assert not cache.put(("big",), np.zeros(1000))
    cache.set_limit(800)
    assert cache.info()["entries"] == 1
    assert cache.info()["hits"] == 2 and cache.info()["misses"] == 3


def test_thread_safety():
    cache = GramCache(max_bytes=10 * 8000)
    errors = []

    def work(seed):
        rng = np.random.default_rng(seed)
        try:
            for _ in range(300):
                key = int(rng.integers(0, 30))
                if rng.random() < 0.5:
                    cache.put(key, np.full(1000, float(key)))
                else:
                    value = cache.get(key)
                    if value is not None and value[0] != key:
                        errors.append(key)
                cache.add_demand(("d", key), 3)
        except Exception as exc:  # pragma: no cover - reported below
            errors.append(exc)

    threads = [threading.Thread(target=work, args=(s,)) for s in range(6)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert not errors
    info = cache.info()
    assert info["bytes"] == 8000 * info["entries"] <= cache.max_bytes


def test_concurrent_kernels_share_cache_consistently():
    X, _ = _problem(60)
    ref = BhattacharyyaKernel(cache=False).fit(X[:40]).transform(X[40:])
    results = []

    def work():
        results.append(BhattacharyyaKernel().fit(X[:40]).transform(X[40:]))

    threads = [threading.Thread(target=work) for _ in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert all(np.array_equal(r, ref) for r in results)


def test_cache_not_on_instances():
    X, _ = _problem(20)
    kern = BhattacharyyaKernel().fit(X[:10])
    kern.transform(X[10:])
    assert GRAM_CACHE.info()["entries"] == 1
    assert all(not isinstance(v, GramCache) for v in vars(kern).values())
    assert "cache" in kern.get_params() and kern.get_params()["cache"] is True


class _CountKernel(_SetKernelBase):
    """Minimal subclass of the documented base: k(a, b) = exp(-|n_a - n_b|)."""

    _exact_pairs = True

    def __init__(self, scale=1.0, n_jobs=None, cache=True):
        self.scale = scale
        self.n_jobs = n_jobs
        self.cache = cache

    def _set_statistics(self, X):
        return X.counts.astype(float)

    def _effective_params(self, d):
        if self.scale <= 0:
            raise ValueError("scale must be positive.")
        return ("count", float(self.scale))

    def _compute_gram(self, stats_X, stats_Y, params, *, n_jobs):
        other = stats_X if stats_Y is None else stats_Y
        return np.exp(-np.abs(stats_X[:, None] - other[None, :]) / params[1])


def test_base_class_contract_and_opt_out():
    X, _ = _problem(30)
    direct = np.exp(-np.abs(X.counts[:, None] - X.counts[None, :]) / 2.0)
    kern = _CountKernel(scale=2.0).fit(X[:20])
    assert np.array_equal(kern.transform(X[20:]), direct[20:, :20])
    assert np.array_equal(kern.fit_transform(X[5:]), direct[5:, 5:])
    assert cache_info()["entries"] == 1
    with pytest.raises(ValueError, match="scale"):
        _CountKernel(scale=0.0).fit(X)

    class Inexact(_CountKernel):
        _exact_pairs = False

    clear_cache()
    assert np.array_equal(Inexact(scale=2.0).fit(X[:20]).transform(X[20:]), direct[20:, :20])
    assert cache_info()["entries"] == 0 and cache_info()["misses"] == 0


def test_root_statistics_computed_once_per_search_and_after_clear(monkeypatch):
    X, y = _problem()
    calls = []
    original = BhattacharyyaKernel._set_statistics

    def counting(self, sets):
        calls.append(len(sets))
        return original(self, sets)

    monkeypatch.setattr(BhattacharyyaKernel, "_set_statistics", counting)
    grid = {
        "bhattacharyyakernel__sigma_p": [0.01, 0.05],
        "bhattacharyyakernel__sigma_n": [0.1, 1.0],
    }
    pipe = make_pipeline(BhattacharyyaKernel(), SVC(kernel="precomputed"))
    GridSearchCV(pipe, grid, cv=KFold(3)).fit(X, y)
    # One root Gram per setting, all computed from one set of whole-dataset statistics; the
    # final refit on X itself is served from the cache too.
    assert cache_info()["entries"] == 4
    assert calls.count(len(X)) == 1
    # The statistics are read-only: a kernel cannot corrupt them for the next setting.
    means = SET_STATISTICS.get(X, _BH_KEY)[0]
    assert not means.flags.writeable
    # After clear_cache() (e.g. once the dataset was modified in place) they are recomputed,
    # and the values follow the modified contacts.
    X.points[:, 0] += 0.5
    clear_cache()
    calls.clear()
    kern = BhattacharyyaKernel()
    K_cached = kern.fit_transform(X[np.arange(40)])
    direct = BhattacharyyaKernel(cache=False).fit_transform(X[np.arange(40)])
    assert calls.count(len(X)) == 1
    assert np.array_equal(K_cached, direct)


def test_root_statistics_not_written_into_the_dataset_nor_pickled():
    import pickle

    X, _ = _problem()
    BhattacharyyaKernel().fit_transform(X[np.arange(50)])
    assert SET_STATISTICS.get(X, _BH_KEY) is not None
    assert not any(k.startswith("_cache") for k in vars(X))
    restored = pickle.loads(pickle.dumps(X))
    assert SET_STATISTICS.get(restored, _BH_KEY) is None
    assert np.array_equal(restored.points, X.points)


def _map_views(X):
    # A set-by-set mapping of two folds: the mapped root goes to the derived-roots cache.
    def shift(sets):
        return sets.points + 1.0, sets.offsets, None

    return X[np.arange(30)].map(shift, tag="shift"), X[np.arange(30, 60)].map(shift, tag="shift")


def _fill_all_caches():
    X, _ = _problem()
    a, b = _map_views(X)
    assert a.root is b.root
    BhattacharyyaKernel().fit(a).transform(b)
    return X, a.root


def test_clear_cache_empties_all_three_caches():
    X, mapped = _fill_all_caches()
    info = cache_info()
    assert info["entries"] == 1
    assert info["derived_roots"]["entries"] == 1
    assert info["set_statistics"]["entries"] == 1 and info["set_statistics"]["datasets"] == 1
    assert SET_STATISTICS.get(mapped, _BH_KEY) is not None
    clear_cache()
    info = cache_info()
    assert info["entries"] == 0 and info["bytes"] == 0
    assert info["derived_roots"] == {"entries": 0, "bytes": 0, "max_bytes": info["max_bytes"] // 2}
    assert info["set_statistics"]["entries"] == 0 and info["set_statistics"]["bytes"] == 0
    assert SET_STATISTICS.get(mapped, _BH_KEY) is None
    assert DERIVED_ROOTS.get((X.source, "shift")) is None


def test_set_cache_limit_bounds_all_three_caches():
    X, mapped = _fill_all_caches()
    stats_bytes = cache_info()["set_statistics"]["bytes"]
    assert stats_bytes > 0
    # A limit below each cache's content evicts from all three.
    set_cache_limit(min(stats_bytes, mapped.points.nbytes) - 1)
    info = cache_info()
    assert info["entries"] == 0
    assert info["derived_roots"]["entries"] == 0
    assert info["set_statistics"]["entries"] == 0
    # And nothing above the limit is stored afterwards; results stay the same.
    a, b = _map_views(X)
    assert a.root is not b.root
    assert np.array_equal(
        BhattacharyyaKernel().fit(a).transform(b),
        BhattacharyyaKernel(cache=False).fit(a).transform(b),
    )
    info = cache_info()
    assert info["derived_roots"]["entries"] == 0 and info["set_statistics"]["entries"] == 0
    set_cache_limit(512 * 2**20)
    _fill_all_caches()
    assert cache_info()["set_statistics"]["entries"] == 1


def test_set_statistics_cache_evicts_least_recently_used():
    store = type(SET_STATISTICS)(max_bytes=3 * 800)
    roots = [ContactSets.from_list([np.zeros((1, 2))]) for _ in range(4)]
    for i, root in enumerate(roots[:3]):
        assert store.put(root, "k", np.zeros(100) + i)
    assert store.get(roots[0], "k")[0] == 0.0  # roots[0] is now the most recently used
    assert store.put(roots[3], "k", np.zeros(100))
    assert store.get(roots[1], "k") is None
    assert all(store.get(r, "k") is not None for r in (roots[0], roots[2], roots[3]))
    assert not store.put(roots[0], "big", np.zeros(301))
    # A computation begun before a clear() does not store its (possibly stale) result.
    generation = store.generation
    store.clear()
    assert not store.put(roots[0], "k", np.zeros(1), generation)
    assert store.info()["entries"] == 0


def test_set_statistics_freed_with_the_dataset():
    import gc
    import weakref

    X, _ = _problem()
    BhattacharyyaKernel().fit_transform(X[np.arange(50)])
    stats = SET_STATISTICS.get(X, _BH_KEY)
    assert stats is not None and cache_info()["set_statistics"]["datasets"] == 1
    stats_ref = weakref.ref(stats[0])
    del X, stats
    gc.collect()
    assert cache_info()["set_statistics"] == {
        "datasets": 0,
        "entries": 0,
        "bytes": 0,
        "max_bytes": GRAM_CACHE.max_bytes,
    }
    assert stats_ref() is None
