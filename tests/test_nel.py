"""Tests of the normalized expected likelihood kernel and its compiled engine."""

import math
import pickle

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy import integrate
from sklearn.base import clone
from sklearn.model_selection import GridSearchCV, ShuffleSplit, StratifiedKFold, cross_val_score
from sklearn.pipeline import make_pipeline
from sklearn.svm import SVC

from skcontact import ContactSets
from skcontact.kernels import _nel_engine as engine
from skcontact.kernels import clear_cache
from skcontact.kernels._nel import NormalizedExpectedLikelihoodKernel as NEL


def _random_sets(rng, n=10, d=6, low=1, high=8, scale=1.0):
    return [rng.normal(scale=scale, size=(int(rng.integers(low, high)), d)) for _ in range(n)]


def _gauss_density(x, mean, cov):
    """Multivariate normal density, written out."""
    d = len(mean)
    diff = x - mean
    quad = diff @ np.linalg.solve(cov, diff)
    return math.exp(-0.5 * quad) / math.sqrt((2 * math.pi) ** d * np.linalg.det(cov))


def _expected_likelihood(A, B, sigma0_diag):
    """<f_A, f_B> = 1/(n_A n_B) sum_h sum_l N(a_h | b_l, 2 Sigma0), by brute force."""
    cov = 2.0 * np.diag(sigma0_diag)
    total = 0.0
    for a in A:
        for b in B:
            total += _gauss_density(a, b, cov)
    return total / (len(A) * len(B))


def _brute_nel(sets_a, sets_b, sigma0_diag):
    K = np.empty((len(sets_a), len(sets_b)))
    for i, A in enumerate(sets_a):
        for j, B in enumerate(sets_b):
            if len(A) == 0 or len(B) == 0:
                K[i, j] = 1.0 if len(A) == len(B) else 0.0
                continue
            K[i, j] = _expected_likelihood(A, B, sigma0_diag) / math.sqrt(
                _expected_likelihood(A, A, sigma0_diag) * _expected_likelihood(B, B, sigma0_diag)
            )
    return K


def _two_class_sets(rng, n_per_class=20, d=6):
    sets, y = [], []
    for label in (0, 1):
        for _ in range(n_per_class):
            pts = rng.normal(scale=0.4, size=(int(rng.integers(2, 7)), d))
            pts[:, 0] += 1.0 if label else -1.0
            sets.append(pts)
            y.append(label)
    return sets, np.array(y)


# --------------------------------------------------------------------------- engine
def test_engine_exp_matches_numpy():
    t = -np.concatenate([np.linspace(0.0, 1.0, 20001), np.linspace(0.0, 760.0, 200001)])
    got = engine.exp_neg(t)
    ref = np.exp(t)
    normal = ref > 1e-300
    np.testing.assert_allclose(got[normal], ref[normal], rtol=2e-15, atol=0)
    assert np.all(got[t < -708.0] == 0.0)
    assert np.all(np.abs(got - ref) <= 1e-300 + 2e-15 * ref)
    assert engine.exp_neg([-np.inf])[0] == 0.0
    assert engine.exp_neg([0.0])[0] == 1.0


def _pack(sets):
    cs = ContactSets.from_list(sets)
    Z = np.ascontiguousarray(cs.points.T)
    return Z, np.empty((0, Z.shape[1])), cs.offsets


def _brute_raw(A, B):
    return sum(math.exp(-float(np.sum((a - b) ** 2))) for a in A for b in B)


def test_engine_raw_sums_equal_brute_force():
    rng = np.random.default_rng(0)
    sets = _random_sets(rng, n=9, d=3, low=0, high=6, scale=0.6)
    Z, E, off = _pack(sets)
    R = engine.nel_sym_sums(Z, E, off)
    ref = np.array([[_brute_raw(a, b) for b in sets] for a in sets])
    np.testing.assert_allclose(R, ref, rtol=1e-13, atol=1e-300)
    np.testing.assert_allclose(engine.nel_self_sums(Z, E, off), np.diag(ref), rtol=1e-13)
    Zb, Eb, offb = _pack(sets[2:5])
    C = engine.nel_cross_sums(Z, E, off, Zb, Eb, offb)
    np.testing.assert_allclose(C, ref[:, 2:5], rtol=1e-13, atol=1e-300)


def test_engine_values_do_not_depend_on_tiling_or_threads(monkeypatch):
    rng = np.random.default_rng(1)
    sets = _random_sets(rng, n=40, d=6, low=0, high=31)
    Z, E, off = _pack(sets)
    ref = engine.nel_sym_sums(Z, E, off)
    for block in (1, 7, 50, 333):
        np.testing.assert_array_equal(engine.nel_sym_sums(Z, E, off, block_points=block), ref)
        got = engine.nel_cross_sums(Z, E, off, Z, E, off, block_points=block)
        np.testing.assert_array_equal(np.triu(got), np.triu(ref))
    monkeypatch.setattr(engine, "_SERIAL_PAIRS", 0)
    np.testing.assert_array_equal(engine.nel_sym_sums(Z, E, off, n_jobs=2, block_points=64), ref)
    got = engine.nel_cross_sums(Z, E, off, Z, E, off, n_jobs=2, block_points=64)
    np.testing.assert_array_equal(np.triu(got), np.triu(ref))


def test_engine_exact_dimensions():
    A = [np.array([[0.0, 1.0], [0.5, 2.0]]), np.array([[0.0, 2.0]]), np.array([[0.3, 1.0]])]
    cs = ContactSets.from_list(A)
    Z = np.ascontiguousarray(cs.points[:, :1].T)
    E = np.ascontiguousarray(cs.points[:, 1:].T)
    R = engine.nel_sym_sums(Z, E, cs.offsets)
    # Pairs count only where the second coordinate is equal.
    ref = np.zeros((3, 3))
    for i, a in enumerate(A):
        for j, b in enumerate(A):
            ref[i, j] = sum(math.exp(-((p[0] - q[0]) ** 2)) for p in a for q in b if p[1] == q[1])
    np.testing.assert_allclose(R, ref, rtol=1e-14)


# --------------------------------------------------------------------------- kernel values
def test_equals_brute_force_expected_likelihood():
    rng = np.random.default_rng(2)
    sets = _random_sets(rng, n=7, d=6, low=1, high=6, scale=0.3)
    sets[3] = np.empty((0, 6))
    kern = NEL(sigma_p=0.2, sigma_n=0.35)
    K = kern.fit_transform(sets)
    var = np.array([0.04] * 3 + [0.35**2] * 3)
    np.testing.assert_allclose(K, _brute_nel(sets, sets, var), rtol=1e-11, atol=1e-14)
    new = _random_sets(rng, n=4, d=6, low=1, high=6, scale=0.3)
    np.testing.assert_allclose(kern.transform(new), _brute_nel(new, sets, var), rtol=1e-11)


def test_ard_structure_equals_brute_force():
    rng = np.random.default_rng(3)
    sets = _random_sets(rng, n=5, d=3, scale=0.5)
    sigma0 = np.array([0.3, 1.2, 0.05])
    K = NEL(sigma0=sigma0).fit_transform(sets)
    np.testing.assert_allclose(K, _brute_nel(sets, sets, sigma0**2), rtol=1e-11, atol=1e-14)


def test_equals_numerical_integral_in_one_dimension():
    sets = [np.array([[0.0], [0.7]]), np.array([[0.2]]), np.array([[-0.4], [1.1], [0.3]])]
    sigma = 0.45

    def mixture(X):
        return lambda x: np.mean(
            [math.exp(-0.5 * ((x - c) / sigma) ** 2) / (sigma * math.sqrt(2 * math.pi)) for c in X]
        )

    f = [mixture(X[:, 0]) for X in sets]

    def inner(a, b):
        return integrate.quad(lambda x: f[a](x) * f[b](x), -np.inf, np.inf, epsabs=1e-13)[0]

    expected = np.array(
        [[inner(a, b) / math.sqrt(inner(a, a) * inner(b, b)) for b in range(3)] for a in range(3)]
    )
    K = NEL(sigma_p=sigma, n_position_dims=1).fit_transform(sets)
    np.testing.assert_allclose(K, expected, rtol=1e-8)


def test_gram_is_psd_symmetric_with_unit_diagonal():
    rng = np.random.default_rng(4)
    sets = _random_sets(rng, n=40, d=6, low=0, high=12, scale=0.5)
    sets[5] = np.empty((0, 6))
    K = NEL(sigma_p=0.4, sigma_n=0.6).fit_transform(sets)
    assert np.array_equal(K, K.T)
    assert np.all(np.diag(K) == 1.0)
    assert np.all((K >= 0) & (K <= 1))
    assert np.linalg.eigvalsh(K).min() > -1e-10
    empty = np.array([len(s) == 0 for s in sets])
    assert np.all(K[5, ~empty] == 0.0) and np.all(K[5, empty] == 1.0)


def test_empty_set_conventions_and_single_contacts():
    sets = [np.empty((0, 2)), np.empty((0, 2)), np.array([[0.0, 0.0]]), np.array([[1.0, 0.0]])]
    K = NEL(sigma_p=1.0, n_position_dims=2).fit_transform(sets)
    np.testing.assert_array_equal(K[:2, :2], 1.0)
    np.testing.assert_array_equal(K[:2, 2:], 0.0)
    # Two single contacts: k = exp(-|x - y|^2 / (4 sigma^2)).
    np.testing.assert_allclose(K[2, 3], math.exp(-0.25), rtol=1e-14)
    kern = NEL(sigma_p=1.0, n_position_dims=2).fit(sets[2:])
    np.testing.assert_array_equal(kern.transform([np.empty((0, 2))]), [[0.0, 0.0]])


def test_identical_contacts_and_repeated_sets():
    rng = np.random.default_rng(5)
    A = rng.normal(size=(4, 3))
    sets = [A, np.concatenate([A, A]), A[[0, 0, 0]], A[:1]]
    K = NEL(sigma_p=0.7).fit_transform(sets)
    # The same empirical distribution gives k = 1; a repeated contact equals a single one.
    np.testing.assert_allclose(K[0, 1], 1.0, rtol=1e-14)
    np.testing.assert_allclose(K[2, 3], 1.0, rtol=1e-14)
    assert K[0, 3] < 1.0


@settings(max_examples=30, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), data=st.data())
def test_invariant_to_permuting_contacts(seed, data):
    rng = np.random.default_rng(seed)
    sets = _random_sets(rng, n=5, d=6, low=1, high=9, scale=0.5)
    perms = [np.array(data.draw(st.permutations(range(len(s))))) for s in sets]
    permuted = [s[p] for s, p in zip(sets, perms)]
    kern = NEL(sigma_p=0.4, sigma_n=0.8, cache=False)
    K = kern.fit_transform(sets)
    np.testing.assert_allclose(kern.fit_transform(permuted), K, rtol=1e-12, atol=1e-300)
    np.testing.assert_allclose(kern.fit(sets).transform(permuted), K, rtol=1e-12, atol=1e-300)


@settings(max_examples=20, deadline=None)
@given(
    sigma_p=st.floats(1e-3, 1e3),
    sigma_n=st.floats(1e-3, 1e3),
    seed=st.integers(0, 2**31 - 1),
)
def test_values_match_brute_force_across_scales(sigma_p, sigma_n, seed):
    rng = np.random.default_rng(seed)
    sets = _random_sets(rng, n=4, d=6, low=1, high=5)
    var = np.array([sigma_p**2] * 3 + [sigma_n**2] * 3)
    K = NEL(sigma_p=sigma_p, sigma_n=sigma_n).fit_transform(sets)
    np.testing.assert_allclose(K, _brute_nel(sets, sets, var), rtol=1e-9, atol=1e-12)


def test_zero_sigma_is_exact_match_limit():
    rng = np.random.default_rng(6)
    # Coarse grid values: the sigma -> 0 limit is reached (to double precision) at 1e-3.
    sets = [rng.integers(-2, 3, size=(int(rng.integers(1, 6)), 3)).astype(float) for _ in range(12)]
    K0 = NEL(sigma_p=0.0).fit_transform(sets)
    Ksmall = NEL(sigma_p=1e-3).fit_transform(sets)
    np.testing.assert_allclose(K0, Ksmall, rtol=1e-12, atol=1e-300)
    # With every sigma zero: overlap of the sets as multisets, computed by hand.
    for i, A in enumerate(sets):
        for j, B in enumerate(sets):
            m = sum(float(np.all(a == b)) for a in A for b in B)
            ma = sum(float(np.all(a == b)) for a in A for b in A)
            mb = sum(float(np.all(a == b)) for a in B for b in B)
            assert K0[i, j] == pytest.approx(m / math.sqrt(ma * mb), rel=1e-14)
    # A zero in one dimension only: factor 1 or 0 there, Gaussian in the others.
    mixed = NEL(sigma0=[0.0, 0.8, 0.8]).fit_transform(sets)
    near = NEL(sigma0=[1e-3, 0.8, 0.8]).fit_transform(sets)
    np.testing.assert_allclose(mixed, near, rtol=1e-12, atol=1e-300)
    assert np.linalg.eigvalsh(K0).min() > -1e-10


def test_extreme_scales_are_finite():
    rng = np.random.default_rng(7)
    sets = _random_sets(rng, n=6, d=6)
    for sigma in (1e-310, 1e-200, 1e-20, 1e20, 1e150):
        K = NEL(sigma_p=sigma, sigma_n=sigma).fit_transform(sets)
        assert np.all(np.isfinite(K))
        assert np.all(np.diag(K) == 1.0)
    tiny = NEL(sigma_p=1e-200, sigma_n=1e-200).fit_transform(sets)
    np.testing.assert_array_equal(tiny, np.eye(6))
    huge = NEL(sigma_p=1e150, sigma_n=1e150).fit_transform(sets)
    np.testing.assert_allclose(huge, 1.0, rtol=1e-12)


def test_reg_covar_adds_to_sigma0():
    rng = np.random.default_rng(8)
    sets = _random_sets(rng, n=5, d=3)
    a = NEL(sigma_p=0.3, reg_covar=0.07).fit_transform(sets)
    b = NEL(sigma_p=math.sqrt(0.09 + 0.07)).fit_transform(sets)
    np.testing.assert_allclose(a, b, rtol=1e-12)
    with pytest.raises(ValueError, match="reg_covar"):
        NEL(reg_covar=-1.0).fit(sets)
    with pytest.raises(TypeError, match="reg_covar"):
        NEL(reg_covar="a").fit(sets)


# --------------------------------------------------------------------------- estimator API
def test_cached_folds_equal_direct_computation_bit_for_bit():
    rng = np.random.default_rng(9)
    X = ContactSets.from_list(_random_sets(rng, n=60, d=6, low=0, high=15, scale=0.5))
    full = NEL(sigma_p=0.3, sigma_n=0.5, cache=False).fit_transform(X)
    clear_cache()
    for train, test in ShuffleSplit(4, test_size=0.3, random_state=0).split(np.zeros(60)):
        for cache in (True, False):
            kern = NEL(sigma_p=0.3, sigma_n=0.5, cache=cache).fit(X[train])
            np.testing.assert_array_equal(kern.transform(X[test]), full[np.ix_(test, train)])
            np.testing.assert_array_equal(kern.transform(X[train]), full[np.ix_(train, train)])
            gram = clone(kern).fit_transform(X[train])
            np.testing.assert_array_equal(gram, full[np.ix_(train, train)])
    boot = rng.integers(0, 60, 40)
    np.testing.assert_array_equal(
        NEL(sigma_p=0.3, sigma_n=0.5, cache=False).fit_transform(X[boot]), full[np.ix_(boot, boot)]
    )


def test_pipeline_grid_search_with_kernel_logistic_regression():
    from skcontact.linear_model import KernelLogisticRegression as klr

    rng = np.random.default_rng(10)
    sets, y = _two_class_sets(rng)
    X = ContactSets.from_list(sets)
    pipe = make_pipeline(NEL(), klr(kernel="precomputed"))
    grid = {
        "normalizedexpectedlikelihoodkernel__sigma_p": [0.3, 1.0],
        "normalizedexpectedlikelihoodkernel__sigma_n": [0.5, 1.0],
        "kernellogisticregression__C": [1.0],
    }
    cv = StratifiedKFold(4, shuffle=True, random_state=0)
    search = GridSearchCV(pipe, grid, cv=cv).fit(X, y)
    assert search.best_score_ > 0.85
    assert search.predict(sets[:3]).shape == (3,)
    # Same scores without the cache.
    no_cache = clone(pipe).set_params(normalizedexpectedlikelihoodkernel__cache=False)
    plain = GridSearchCV(no_cache, grid, cv=cv).fit(X, y)
    np.testing.assert_array_equal(
        search.cv_results_["mean_test_score"], plain.cv_results_["mean_test_score"]
    )


def test_pipeline_with_svc_cross_val_score():
    rng = np.random.default_rng(11)
    sets, y = _two_class_sets(rng, n_per_class=15)
    pipe = make_pipeline(NEL(sigma_p=0.5, sigma_n=1.0), SVC(kernel="precomputed"))
    scores = cross_val_score(pipe, ContactSets.from_list(sets), y, cv=3)
    assert scores.mean() > 0.85


def test_bad_input_errors():
    rng = np.random.default_rng(12)
    sets = _random_sets(rng, n=4, d=6)
    kern = NEL().fit(sets)
    with pytest.raises(ValueError, match="features"):
        kern.transform([np.zeros((2, 3))])
    bad = [s.copy() for s in sets]
    bad[1][0, 0] = np.inf
    with pytest.raises(ValueError, match="sample 1"):
        kern.transform(bad)
    with pytest.raises(ValueError, match="sigma_p"):
        NEL(sigma_p=-0.1).fit(sets)
    with pytest.raises(ValueError, match="sigma0"):
        NEL(sigma0=[1.0, 2.0]).fit(sets)
    with pytest.raises(ValueError, match="no samples"):
        NEL().fit([])


def test_clone_and_pickle():
    rng = np.random.default_rng(13)
    X = ContactSets.from_list(_random_sets(rng, n=10, d=6))
    kern = NEL(sigma_p=0.5, sigma_n=0.7, n_jobs=2).fit(X[:7])
    params = clone(kern).get_params()
    assert params["sigma_p"] == 0.5 and params["n_jobs"] == 2 and params["reg_covar"] == 0.0
    restored = pickle.loads(pickle.dumps(kern))
    # A pickle detaches the training sets from their dataset (new source token), so the
    # restored kernel evaluates pairs with the test set as the outer loop; NEL sums over
    # contact pairs in that order, which may change the last bit. Values agree to rounding.
    np.testing.assert_allclose(
        restored.transform(X[7:]), kern.transform(X[7:]), rtol=1e-13, atol=1e-16
    )
