"""Tests of the Bhattacharyya kernel: independent references, properties, scikit-learn API."""

import pickle
import warnings

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.testing import assert_allclose
from scipy import integrate
from scipy.stats import multivariate_normal
from sklearn.base import clone
from sklearn.model_selection import GridSearchCV, KFold, cross_val_score
from sklearn.pipeline import make_pipeline
from sklearn.svm import SVC

from skcontact import ContactSets
from skcontact.kernels import (
    BhattacharyyaKernel,
    _codegen,
    _engine,
    ard_grid,
    bhattacharyya_kernel,
    build_sigma0,
    iso_grid,
    set_moments,
)

# ----------------------------------------------------------------------------- references


def _gaussian(x, sigma0_var, reg):
    """Mean and covariance of one set, written out directly."""
    x = np.asarray(x, dtype=float)
    d = x.shape[1]
    mu = x.mean(axis=0)
    diff = x - mu
    C = diff.T @ diff / x.shape[0]
    return mu, C + np.diag(sigma0_var) + reg * np.eye(d)


def ref_paper(mu_i, S_i, mu_j, S_j):
    """The paper's closed form C exp(-M/4) with explicit inverses and determinants."""
    d = mu_i.size
    Si_inv = np.linalg.inv(S_i)
    Sj_inv = np.linalg.inv(S_j)
    S_hat = np.linalg.inv(Si_inv + Sj_inv)
    mu_hat = Si_inv @ mu_i + Sj_inv @ mu_j
    C = (
        0.5 ** (-d / 2)
        * np.linalg.det(S_hat) ** 0.5
        * np.linalg.det(S_i) ** -0.25
        * np.linalg.det(S_j) ** -0.25
    )
    M = mu_i @ Si_inv @ mu_i + mu_j @ Sj_inv @ mu_j - mu_hat @ S_hat @ mu_hat
    return C * np.exp(-M / 4)


def ref_db(mu_i, S_i, mu_j, S_j):
    """exp(-D_B) with the Bhattacharyya distance, via inv and slogdet."""
    S = (S_i + S_j) / 2
    dm = mu_i - mu_j
    maha = dm @ np.linalg.inv(S) @ dm
    _, ld = np.linalg.slogdet(S)
    _, ldi = np.linalg.slogdet(S_i)
    _, ldj = np.linalg.slogdet(S_j)
    return np.exp(-maha / 8 - 0.5 * (ld - 0.5 * (ldi + ldj)))


def ref_gram(X, Y, sigma0_var, reg, form=ref_paper):
    out = np.zeros((len(X), len(Y)))
    for a, x in enumerate(X):
        for b, y in enumerate(Y):
            if len(x) == 0 or len(y) == 0:
                out[a, b] = float(len(x) == 0 and len(y) == 0)
                continue
            out[a, b] = form(*_gaussian(x, sigma0_var, reg), *_gaussian(y, sigma0_var, reg))
    return out


def random_sets(rng, n, d, low=1, high=8, empty=0, scale=1.0):
    sets = [scale * rng.normal(size=(int(rng.integers(low, high + 1)), d)) for _ in range(n)]
    for i in rng.choice(n, size=empty, replace=False) if empty else []:
        sets[i] = np.empty((0, d))
    return sets


# ----------------------------------------------------------------------------- exactness

STRUCTURES = ["zero", "iso", "ard"]


def _structure_params(structure, d, rng):
    if structure == "zero":
        return {"sigma_p": 0.0, "sigma_n": 0.0}
    if structure == "iso":
        return {"sigma_p": 0.3, "sigma_n": 0.7}
    return {"sigma0": rng.uniform(0.0, 1.0, size=d).round(2)}


@pytest.mark.parametrize("d", [1, 2, 3, 6, 9])
@pytest.mark.parametrize("structure", STRUCTURES)
def test_engine_matches_paper_formula(d, structure):
    rng = np.random.default_rng(d * 7 + len(structure))
    params = _structure_params(structure, d, rng)
    # Zero Sigma0 needs sets that span R^d for the explicit-inverse reference to be accurate;
    # one-contact and empty sets are included for the other structures.
    if structure == "zero":
        X = random_sets(rng, 12, d, low=d + 3, high=d + 8)
        X += [np.empty((0, d)), rng.normal(size=(1, d)), X[2][:1] + 1e-2]
        reg = 1e-3
    else:
        X = random_sets(rng, 14, d, low=1, high=6, empty=2)
        X[3] = rng.normal(size=(1, d))
        reg = 1e-6
    Y = [*random_sets(rng, 5, d, low=d + 2, high=d + 6), np.empty((0, d)), X[0]]
    var = build_sigma0(d, **params)
    K = bhattacharyya_kernel(X, **params, reg_covar=reg)
    assert_allclose(K, ref_gram(X, X, var, reg), rtol=1e-11, atol=1e-12)
    KY = bhattacharyya_kernel(X, Y, **params, reg_covar=reg)
    assert_allclose(KY, ref_gram(X, Y, var, reg), rtol=1e-11, atol=1e-12)


@pytest.mark.parametrize("d", [1, 4, 10, 12])
def test_generic_and_unrolled_paths(d):
    # d = 10, 12 take the loop (generic) path, the others the unrolled one.
    rng = np.random.default_rng(d)
    X = random_sets(rng, 20, d, low=1, high=2 * d, empty=1)
    var = build_sigma0(d, sigma0=np.full(d, 0.4))
    K = bhattacharyya_kernel(X, sigma0=np.full(d, 0.4))
    assert_allclose(K, ref_gram(X, X, var, 1e-6, form=ref_db), rtol=1e-11, atol=1e-12)


def test_paper_form_equals_bhattacharyya_distance_form():
    rng = np.random.default_rng(1)
    for d in (1, 2, 3, 6):
        for _ in range(20):
            A = rng.normal(size=(d, d))
            B = rng.normal(size=(d, d))
            S_i = A @ A.T + 0.1 * np.eye(d)
            S_j = B @ B.T + 0.1 * np.eye(d)
            mu_i, mu_j = rng.normal(size=d), rng.normal(size=d)
            assert_allclose(
                ref_paper(mu_i, S_i, mu_j, S_j), ref_db(mu_i, S_i, mu_j, S_j), rtol=1e-11
            )


def test_numerical_integration_1d():
    X = [np.array([[0.0], [0.5], [2.0]]), np.array([[1.0], [1.2]])]
    sigma = 0.4
    K = bhattacharyya_kernel(X, sigma0=[sigma], reg_covar=0.0)
    (m1, v1), (m2, v2) = [(x.mean(), x.var() + sigma**2) for x in X]

    def integrand(t):
        p = np.exp(-((t - m1) ** 2) / (2 * v1)) / np.sqrt(2 * np.pi * v1)
        q = np.exp(-((t - m2) ** 2) / (2 * v2)) / np.sqrt(2 * np.pi * v2)
        return np.sqrt(p * q)

    value, _ = integrate.quad(integrand, -np.inf, np.inf, epsabs=1e-13, epsrel=1e-13)
    assert_allclose(K[0, 1], value, rtol=1e-10)
    assert K[0, 0] == 1.0


@pytest.mark.slow
def test_numerical_integration_2d():
    X = [np.array([[0.0, 0.0], [1.0, 0.3], [0.2, 1.0]]), np.array([[0.8, 0.1], [1.1, 0.9]])]
    s0 = np.array([0.3, 0.5])
    K = bhattacharyya_kernel(X, X[::-1], sigma0=s0, reg_covar=0.0)
    g = [_gaussian(x, s0**2, 0.0) for x in X]
    p = multivariate_normal(*g[0])
    q = multivariate_normal(*g[1])
    value, _ = integrate.dblquad(
        lambda y, x: np.sqrt(p.pdf([x, y]) * q.pdf([x, y])), -8, 9, -8, 9, epsabs=1e-11
    )
    assert_allclose(K[0, 0], value, rtol=1e-8)


def test_empty_and_single_contact_sets():
    e = np.empty((0, 6))
    one = np.ones((1, 6))
    K = bhattacharyya_kernel([e, e, one, one + 1e-3])
    assert_allclose(K[:2, :2], 1.0)
    assert np.all(K[:2, 2:] == 0.0) and np.all(K[2:, :2] == 0.0)
    assert K[2, 2] == 1.0 and 0.0 < K[2, 3] < 1.0
    # One contact: covariance = Sigma0 + reg I, so k depends only on the mean difference.
    var = build_sigma0(6) + 1e-6
    expected = np.exp(-np.sum(1e-6 / var) / 8)
    assert_allclose(K[2, 3], expected, rtol=1e-12)


def test_far_apart_sets_give_zero_not_nan():
    X = [np.zeros((3, 6)), np.full((2, 6), 1e6), np.full((1, 6), -1e150)]
    for kwargs in ({}, {"sigma_p": 0.0, "sigma_n": 0.0}, {"sigma0": np.ones(6) * 1e-3}):
        K = bhattacharyya_kernel(X, **kwargs)
        assert np.all(np.isfinite(K))
        assert K[0, 1] == 0.0 and K[1, 2] == 0.0
        assert np.all(np.diag(K) == 1.0)


@pytest.mark.parametrize("scale", [1e-150, 1e-9, 1e9, 1e100])
def test_huge_and_tiny_scales_finite(scale):
    rng = np.random.default_rng(3)
    X = random_sets(rng, 10, 6, low=1, high=9, scale=scale)
    for sigma in (0.0, scale):
        K = bhattacharyya_kernel(X, sigma_p=sigma, sigma_n=sigma, reg_covar=1e-6)
        assert np.all(np.isfinite(K)) and np.all((K >= 0) & (K <= 1))
        assert np.all(np.diag(K) == 1.0)
        assert np.all(K == K.T)
    # Scaling data and Sigma0 together (and reg_covar by scale^2) leaves the kernel unchanged;
    # huge determinants take the log-domain path.
    base = random_sets(np.random.default_rng(4), 10, 6, low=2, high=9)
    K1 = bhattacharyya_kernel(base, sigma_p=0.5, sigma_n=0.5, reg_covar=1e-6)
    K2 = bhattacharyya_kernel(
        [scale * x for x in base],
        sigma_p=0.5 * scale,
        sigma_n=0.5 * scale,
        reg_covar=1e-6 * scale**2,
    )
    assert_allclose(K1, K2, rtol=1e-9, atol=1e-12)


def test_log_domain_path_matches_reference():
    # Sigma0 = 0, reg_covar tiny: whitened variances ~1e+40 per dim exceed the direct range.
    rng = np.random.default_rng(5)
    X = random_sets(rng, 8, 6, low=7, high=12, scale=1e3)
    reg = 1e-34
    stats = _engine.prepare_stats(*set_moments(ContactSets.from_list(X)), np.full(6, reg))
    assert stats.BIG[: len(X)].all()
    K = bhattacharyya_kernel(X, sigma_p=0.0, sigma_n=0.0, reg_covar=reg)
    assert_allclose(K, ref_gram(X, X, np.zeros(6), reg, form=ref_db), rtol=1e-9, atol=1e-12)


def test_singular_covariance_without_regularisation_names_sample():
    X = [np.random.default_rng(0).normal(size=(10, 3)), np.zeros((2, 3))]
    with pytest.raises(ValueError, match="sample 1"):
        bhattacharyya_kernel(X, sigma_p=0.0, sigma_n=0.0, reg_covar=0.0)
    # A flat (rank-2) set in 3-D with zero Sigma0: the documented reg_covar keeps it defined.
    flat = np.c_[np.random.default_rng(1).normal(size=(6, 2)), np.zeros(6)]
    K = bhattacharyya_kernel([flat, flat + np.array([0, 0, 1e-4])], sigma_p=0.0, sigma_n=0.0)
    assert np.isfinite(K).all() and 0 < K[0, 1] < 1


def test_exact_symmetry_diagonal_and_tiling_independence():
    rng = np.random.default_rng(6)
    X = ContactSets.from_list(random_sets(rng, 70, 6, low=1, high=12, empty=3))
    K = bhattacharyya_kernel(X)
    assert np.all(K == K.T)
    assert np.all(np.diag(K) == 1.0)
    # Rectangular blocks at arbitrary offsets, threaded and serial, equal the Gram bitwise.
    rows = rng.permutation(70)[:23]
    cols = rng.permutation(70)[:41]
    assert np.array_equal(bhattacharyya_kernel(X[rows], X[cols]), K[np.ix_(rows, cols)])
    old = _engine.PARALLEL_MIN_PAIRS
    _engine.PARALLEL_MIN_PAIRS = 1
    try:
        assert np.array_equal(bhattacharyya_kernel(X, n_jobs=2), K)
        assert np.array_equal(bhattacharyya_kernel(X[rows], X, n_jobs=2), K[rows])
    finally:
        _engine.PARALLEL_MIN_PAIRS = old
    stats = _engine.prepare_stats(*set_moments(X), build_sigma0(6) + 1e-6)
    assert np.array_equal(_engine.gram_block(stats, stats, 5, 17), K[5:17])


@pytest.mark.parametrize("d", range(1, 13))
def test_bitwise_consistency_every_dimension(d):
    # Diagonal exactly 1, rectangular == symmetric bit for bit, for every generated d and
    # the generic path; includes flat sets whose whitened covariances are ill-conditioned.
    rng = np.random.default_rng(100 + d)
    X = random_sets(rng, 75, d, low=1, high=d + 3, empty=2)
    X[5] = np.c_[rng.normal(size=(4, 1)) * 10.0, np.zeros((4, d - 1))]
    for kwargs in ({}, {"sigma_p": 0.0, "sigma_n": 0.0}, {"sigma0": np.full(d, 0.3)}):
        K = bhattacharyya_kernel(X, **kwargs)
        assert np.all(np.diag(K) == 1.0)
        assert np.array_equal(K, K.T)
        assert np.array_equal(bhattacharyya_kernel(X, [x.copy() for x in X], **kwargs), K)


def test_generated_module_is_up_to_date():
    from pathlib import Path

    path = Path(_codegen.__file__).with_name("_unrolled.py")
    assert path.read_text() == _codegen.generate_source()


def test_generated_module_imports_only_the_leaf():
    # The generated loops import their helpers from the leaf module, never from _engine
    # (which imports them): no import cycle, and every helper name stays in _engine.
    import ast

    from skcontact.kernels import _engine, _pair_math

    tree = ast.parse(_codegen.generate_source())
    modules = {node.module for node in ast.walk(tree) if isinstance(node, ast.ImportFrom)}
    assert modules == {"_pair_math"}
    for name in ("BLOCK", "block_generic", "exp_times", "ldl_generic", "special_value"):
        assert getattr(_engine, name) is getattr(_pair_math, name)


# ----------------------------------------------------------------------------- properties

contact_sets = st.integers(1, 6).flatmap(
    lambda d: st.lists(
        st.integers(0, 7).flatmap(
            lambda n: st.lists(
                st.lists(st.floats(-3, 3, allow_nan=False), min_size=d, max_size=d),
                min_size=n,
                max_size=n,
            )
        ),
        min_size=1,
        max_size=9,
    ).map(lambda sets: [np.array(s, dtype=float).reshape(-1, d) for s in sets])
)
sigmas = st.floats(0.0, 2.0)


@settings(max_examples=60, deadline=None)
@given(X=contact_sets, sp=sigmas, sn=sigmas)
def test_property_gram(X, sp, sn):
    K = bhattacharyya_kernel(X, sigma_p=sp, sigma_n=sn)
    n = len(X)
    assert np.all(K == K.T)
    assert np.all(np.diag(K) == 1.0)
    assert np.all((K >= 0.0) & (K <= 1.0))
    assert np.linalg.eigvalsh(K).min() > -1e-9 * n


@settings(max_examples=40, deadline=None)
@given(X=contact_sets, sp=sigmas, sn=sigmas, seed=st.integers(0, 2**32 - 1))
def test_property_permutation_of_contacts(X, sp, sn, seed):
    rng = np.random.default_rng(seed)
    P = [x[rng.permutation(len(x))] for x in X]
    assert_allclose(
        bhattacharyya_kernel(P, X, sigma_p=sp, sigma_n=sn),
        bhattacharyya_kernel(X, sigma_p=sp, sigma_n=sn),
        rtol=1e-9,
        atol=1e-10,
    )


@settings(max_examples=40, deadline=None)
@given(X=contact_sets, seed=st.integers(0, 2**32 - 1))
def test_property_common_translation(X, seed):
    rng = np.random.default_rng(seed)
    d = X[0].shape[1]
    s0 = rng.uniform(0.05, 1.0, size=d) * (rng.random(d) < 0.7)  # some dimensions zero
    shift = rng.uniform(-5, 5, size=d)
    T = [x + shift for x in X]
    assert_allclose(
        bhattacharyya_kernel(T, sigma0=s0),
        bhattacharyya_kernel(X, sigma0=s0),
        rtol=1e-8,
        atol=1e-9,
    )


@settings(max_examples=40, deadline=None)
@given(X=contact_sets, seed=st.integers(0, 2**32 - 1), s=st.floats(0.05, 2.0))
def test_property_common_rotation_isotropic(X, seed, s):
    rng = np.random.default_rng(seed)
    d = X[0].shape[1]
    Q, _ = np.linalg.qr(rng.normal(size=(d, d)))
    R = [x @ Q.T for x in X]
    assert_allclose(
        bhattacharyya_kernel(R, sigma0=s),
        bhattacharyya_kernel(X, sigma0=s),
        rtol=1e-8,
        atol=1e-9,
    )


# ----------------------------------------------------------------------------- API


def _labelled(n=60, d=6, seed=0):
    rng = np.random.default_rng(seed)
    y = np.arange(n) % 2
    sets = []
    for label in y:
        k = int(rng.integers(2, 7))
        x = rng.normal(scale=0.05, size=(k, d))
        x[:, 0] += 0.05 * label
        x[:, 3:] += np.array([0.0, 0.0, 1.0]) * (0.5 + label)
        sets.append(x)
    return ContactSets.from_list(sets), y


def test_transform_fit_transform_and_function_agree():
    X, _ = _labelled()
    kern = BhattacharyyaKernel(sigma_p=0.02, sigma_n=0.3)
    K = kern.fit_transform(X)
    assert np.array_equal(K, bhattacharyya_kernel(X, sigma_p=0.02, sigma_n=0.3))
    assert np.array_equal(kern.transform(X.to_list()), K)
    assert kern.transform(X[:0]).shape == (0, 60)
    assert kern.X_fit_ is X and kern.n_contact_features_ == 6
    mu, C, n = kern.fit_statistics_
    assert mu.shape == (60, 6) and C.shape == (60, 6, 6) and n.shape == (60,)


def test_hyperparameter_validation():
    X = [np.zeros((2, 6))]
    with pytest.raises(ValueError, match="sigma_p"):
        BhattacharyyaKernel(sigma_p=-1.0).fit(X)
    with pytest.raises(ValueError, match="sigma_n"):
        BhattacharyyaKernel(sigma_n=np.nan).fit(X)
    with pytest.raises(ValueError, match="one standard deviation per feature"):
        BhattacharyyaKernel(sigma0=[1.0, 2.0]).fit(X)
    with pytest.raises(ValueError, match="non-negative"):
        BhattacharyyaKernel(sigma0=[1.0, 2.0, 3.0, -1.0, 0.0, 0.0]).fit(X)
    with pytest.raises(ValueError, match="reg_covar"):
        BhattacharyyaKernel(reg_covar=-1e-3).fit(X)
    with pytest.raises(ValueError, match="n_position_dims"):
        BhattacharyyaKernel(n_position_dims=-1).fit(X)
    kern = BhattacharyyaKernel().fit(X)
    with pytest.raises(ValueError, match="features"):
        kern.transform([np.zeros((2, 3))])
    with pytest.raises(ValueError, match="sample 1"):
        kern.transform([np.zeros((2, 6)), np.full((1, 6), np.nan)])
    with pytest.raises(ValueError, match="features"):
        bhattacharyya_kernel([np.zeros((1, 6))], [np.zeros((1, 5))])


@pytest.mark.parametrize("n_jobs", ["x", 0, 2.5])
def test_n_jobs_validated_at_fit_for_small_inputs(n_jobs):
    # Issue #20 item 5: a bad n_jobs was accepted for small inputs and failed only at about
    # 700 sets with an internal TypeError; now it is refused at fit whatever the size.
    X = [np.zeros((2, 6)), np.ones((1, 6))]
    with pytest.raises((ValueError, TypeError), match="'n_jobs' parameter of BhattacharyyaKernel"):
        BhattacharyyaKernel(n_jobs=n_jobs).fit(X)
    with pytest.raises((ValueError, TypeError), match="'n_jobs' parameter"):
        BhattacharyyaKernel(n_jobs=n_jobs).fit_transform(X)
    with pytest.raises((ValueError, TypeError), match="'n_jobs' parameter"):
        BhattacharyyaKernel(n_jobs=n_jobs).pairwise(X)
    # The plain function validates its arguments too.
    with pytest.raises((ValueError, TypeError), match="'n_jobs' parameter"):
        bhattacharyya_kernel(X, n_jobs=n_jobs)
    with pytest.raises(ValueError, match="reg_covar"):
        bhattacharyya_kernel(X, reg_covar=-1.0)
    assert BhattacharyyaKernel(n_jobs=-1).fit_transform(X).shape == (2, 2)
    # Settings that passed validation once are remembered; a changed one is checked again.
    kern = BhattacharyyaKernel().fit(X)
    with pytest.raises((ValueError, TypeError), match="'n_jobs' parameter"):
        kern.set_params(n_jobs=n_jobs).fit(X)
    with pytest.raises(ValueError, match="'sigma_p' parameter"):
        kern.set_params(n_jobs=None, sigma_p=-1.0).fit(X)


def test_sigma0_structures_and_grids():
    assert_allclose(build_sigma0(6, 0.1, 2.0), [0.01] * 3 + [4.0] * 3)
    assert_allclose(build_sigma0(2, 0.1, 2.0), [0.01, 0.01])
    assert_allclose(build_sigma0(4, 0.1, 2.0, n_position_dims=1), [0.01, 4.0, 4.0, 4.0])
    assert_allclose(build_sigma0(3, sigma0=0.5), [0.25] * 3)
    grid = ard_grid()
    assert len(grid) == 64
    assert len({tuple(g) for g in grid}) == 64
    assert all(set(g[:3]) <= {0.0, 0.1} and set(g[3:]) <= {0.0, 1.0} for g in grid)
    iso = iso_grid()
    assert iso["sigma_p"] == [0.005, 0.01, 0.025, 0.05, 0.10, 0.15]
    assert iso["sigma_n"] == [0.05, 0.1, 0.25, 0.5, 1.0, 1.5]
    assert iso_grid(variant="stacking")["sigma_p"][0] == 0.0
    # ARD with equal values is the ISO structure.
    X, _ = _labelled(10)
    assert np.array_equal(
        bhattacharyya_kernel(X, sigma0=[0.02] * 3 + [0.3] * 3),
        bhattacharyya_kernel(X, sigma_p=0.02, sigma_n=0.3),
    )


def test_pipeline_grid_search_ard_and_cross_val_score():
    X, y = _labelled()
    pipe = make_pipeline(BhattacharyyaKernel(), SVC(kernel="precomputed"))
    scores = cross_val_score(pipe, X, y, cv=KFold(5, shuffle=True, random_state=0))
    scores_list = cross_val_score(pipe, X.to_list(), y, cv=KFold(5, shuffle=True, random_state=0))
    assert_allclose(scores, scores_list)
    assert scores.mean() > 0.8
    search = GridSearchCV(pipe, {"bhattacharyyakernel__sigma0": ard_grid()[:8]}, cv=3)
    search.fit(X, y)
    assert search.best_score_ > 0.5
    assert search.predict(X[:5]).shape == (5,)


def test_kernel_logistic_regression_composition():
    import skcontact.linear_model as linear_model

    KLR = linear_model.KernelLogisticRegression
    X, y = _labelled()
    kern = BhattacharyyaKernel(sigma_p=0.02, sigma_n=0.3)
    pre = make_pipeline(kern, KLR(kernel="precomputed")).fit(X[:40], y[:40])
    obj = KLR(kernel=BhattacharyyaKernel(sigma_p=0.02, sigma_n=0.3)).fit(X[:40], y[:40])
    assert_allclose(pre.predict_proba(X[40:]), obj.predict_proba(X[40:]), rtol=1e-8, atol=1e-10)
    search = GridSearchCV(
        KLR(kernel=BhattacharyyaKernel()), {"kernel__sigma_p": [0.01, 0.05]}, cv=3
    ).fit(X, y)
    assert search.best_params_["kernel__sigma_p"] in (0.01, 0.05)


def test_clone_params_pickle_and_tags():
    kern = BhattacharyyaKernel(sigma_p=0.05, sigma0=np.ones(6), cache=False)
    c = clone(kern)
    assert c.get_params()["sigma_p"] == 0.05 and c.cache is False
    c.set_params(sigma_n=0.7)
    assert c.sigma_n == 0.7
    big = ContactSets.from_list(random_sets(np.random.default_rng(0), 3000, 6, 5, 10))
    X = big[:20]
    kern = BhattacharyyaKernel(sigma_p=0.1).fit(X)
    K = kern.transform(X)
    blob = pickle.dumps(kern)
    # Only the 20 training sets travel, not their 3000-set root, and no Gram cache.
    assert len(blob) < big.points.nbytes / 20
    back = pickle.loads(blob)
    assert np.array_equal(back.transform(X), K)
    assert not back.X_fit_.is_view
    tags = kern.__sklearn_tags__()
    assert tags.input_tags.two_d_array is False
    assert tags.input_tags.three_d_array is True
    assert tags.input_tags.contact_sets is True


def test_padded_input():
    X, _ = _labelled(12)
    padded = X.to_padded()
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert np.array_equal(bhattacharyya_kernel(padded), bhattacharyya_kernel(X))
