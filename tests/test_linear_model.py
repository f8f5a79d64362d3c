"""Tests for skcontact.linear_model.KernelLogisticRegression."""

import functools
import importlib.util
import pickle
import warnings
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.special import expit
from sklearn.base import BaseEstimator, TransformerMixin, clone
from sklearn.exceptions import ConvergenceWarning
from sklearn.linear_model import LogisticRegression
from sklearn.metrics.pairwise import rbf_kernel
from sklearn.model_selection import GridSearchCV, KFold, cross_val_score
from sklearn.multiclass import OneVsRestClassifier
from sklearn.pipeline import Pipeline
from sklearn.utils import get_tags

import skcontact.linear_model._newton as newton
from skcontact.linear_model import KernelLogisticRegression

# sklearn's reference fits: tightest tolerances
_LR = {"solver": "newton-cholesky", "tol": 1e-12, "max_iter": 1000}


def _binary_data(seed, n, d, noise=1.0):
    rng = np.random.default_rng(seed)
    X = rng.normal(size=(n, d))
    y = (X @ rng.normal(size=d) + noise * rng.normal(size=n) > 0).astype(int)
    if y.min() == y.max():
        y[0] = 1 - y[0]
    return X, y


# ---------------------------------------------------------------------------------------------
# equivalence with primal L2 logistic regression (independent reference: sklearn)
# ---------------------------------------------------------------------------------------------
@settings(max_examples=20, deadline=None)
@given(
    seed=st.integers(0, 2**31 - 1),
    n=st.integers(8, 60),
    d=st.integers(1, 8),
    log_c=st.floats(-2, 2),
    fit_intercept=st.booleans(),
)
def test_linear_kernel_equals_primal_logistic_regression(seed, n, d, log_c, fit_intercept):
    X, y = _binary_data(seed, n, d)
    X_test = np.random.default_rng(seed + 1).normal(size=(7, d))
    C = 10.0**log_c
    klr = KernelLogisticRegression(C=C, kernel="linear", fit_intercept=fit_intercept, tol=1e-10)
    klr.fit(X, y)
    lr = LogisticRegression(C=C, fit_intercept=fit_intercept, **_LR).fit(X, y)
    np.testing.assert_allclose(klr.predict_proba(X_test), lr.predict_proba(X_test), atol=1e-5)
    np.testing.assert_allclose(klr.predict_proba(X), lr.predict_proba(X), atol=1e-5)
    # representer theorem: w = X^T theta
    np.testing.assert_allclose(klr.dual_coef_ @ X, lr.coef_, atol=1e-4, rtol=1e-4)
    np.testing.assert_allclose(klr.intercept_, np.atleast_1d(lr.intercept_), atol=1e-4)


@pytest.mark.parametrize("class_weight", [None, "balanced", {0: 3.0, 1: 0.5}])
def test_linear_kernel_weights_match_primal(class_weight):
    X, y = _binary_data(3, 50, 4)
    sw = np.random.default_rng(4).uniform(0.1, 3.0, size=50)
    klr = KernelLogisticRegression(C=2.0, kernel="linear", class_weight=class_weight, tol=1e-10)
    klr.fit(X, y, sample_weight=sw)
    lr = LogisticRegression(C=2.0, class_weight=class_weight, **_LR).fit(X, y, sample_weight=sw)
    np.testing.assert_allclose(klr.predict_proba(X), lr.predict_proba(X), atol=1e-6)


def test_multiclass_is_one_vs_rest():
    rng = np.random.default_rng(0)
    X = rng.normal(size=(70, 3))
    y = np.argmax(X @ rng.normal(size=(3, 4)) + 0.5 * rng.normal(size=(70, 4)), axis=1)
    klr = KernelLogisticRegression(C=0.7, kernel="linear", tol=1e-10).fit(X, y)
    ovr = OneVsRestClassifier(LogisticRegression(C=0.7, **_LR)).fit(X, y)
    X_test = rng.normal(size=(20, 3))
    proba = klr.predict_proba(X_test)
    np.testing.assert_allclose(proba, ovr.predict_proba(X_test), atol=1e-6)
    np.testing.assert_allclose(proba.sum(axis=1), 1.0, atol=1e-12)
    np.testing.assert_allclose(np.log(proba), klr.predict_log_proba(X_test), atol=1e-10)
    np.testing.assert_array_equal(klr.predict(X_test), klr.classes_[proba.argmax(axis=1)])
    assert klr.dual_coef_.shape == (4, 70)
    assert klr.intercept_.shape == (4,) and klr.n_iter_.shape == (4,)
    assert klr.decision_function(X_test).shape == (20, 4)


def test_low_rank_gram_equals_feature_space_logistic_regression():
    # K = Phi Phi^T of rank 4 < n: singular Gram matrix; reference is primal LR on Phi.
    rng = np.random.default_rng(1)
    phi = rng.normal(size=(40, 4))
    phi = np.vstack([phi, phi[:5]])  # duplicated samples as well
    y = (phi[:, 0] + 0.8 * rng.normal(size=45) > 0).astype(int)
    K = phi @ phi.T
    klr = KernelLogisticRegression(C=3.0, tol=1e-10).fit(K, y)
    lr = LogisticRegression(C=3.0, **_LR).fit(phi, y)
    phi_test = rng.normal(size=(10, 4))
    np.testing.assert_allclose(
        klr.predict_proba(phi_test @ phi.T), lr.predict_proba(phi_test), atol=1e-6
    )


def test_rbf_kernel_matches_explicit_features():
    # Reference: LR on features Phi with Phi Phi^T = K (eigendecomposition of the Gram).
    rng = np.random.default_rng(2)
    X = rng.normal(size=(35, 2))
    y = (np.sin(2 * X[:, 0]) + X[:, 1] > 0).astype(int)
    K = rbf_kernel(X, gamma=0.5)
    lam, V = np.linalg.eigh(K)
    keep = lam > 1e-12 * lam.max()
    phi = V[:, keep] * np.sqrt(lam[keep])
    klr = KernelLogisticRegression(C=5.0, kernel="rbf", kernel_params={"gamma": 0.5}, tol=1e-10)
    klr.fit(X, y)
    lr = LogisticRegression(C=5.0, **_LR).fit(phi, y)
    np.testing.assert_allclose(klr.predict_proba(X), lr.predict_proba(phi), atol=1e-6)
    # optimality conditions of the dual: theta = -C (p - y) and sum(theta) = 0
    p = klr.predict_proba(X)[:, 1]
    np.testing.assert_allclose(klr.dual_coef_[0], -5.0 * (p - y), atol=1e-8)
    assert abs(klr.dual_coef_.sum()) < 1e-8


# ---------------------------------------------------------------------------------------------
# the dual Newton solver against the explicit (n+1) x (n+1) Newton system
# ---------------------------------------------------------------------------------------------
@pytest.mark.parametrize("fit_intercept", [True, False])
def test_newton_and_chord_directions_solve_the_newton_system(fit_intercept):
    rng = np.random.default_rng(20)
    n = 30
    X = rng.normal(size=(n, 3))
    K = rbf_kernel(X, gamma=2.0)  # well conditioned
    y = np.where(rng.random(n) < 0.5, 1.0, -1.0)
    s = rng.uniform(0.2, 2.0, size=n)
    C = 3.0
    theta = 0.3 * rng.normal(size=n)
    b = 0.4 if fit_intercept else 0.0
    f = K @ theta + b
    work = np.empty((n, n))
    ok, a, k_a, b_new, S, x2, denom, has_factor = newton._newton_direction(
        K, f, b, y, np.sqrt(s), C, fit_intercept, work
    )
    assert ok and has_factor
    d = np.append(a - theta, b_new - b)
    np.testing.assert_allclose(k_a, K @ a, rtol=1e-12, atol=1e-12)
    # textbook Newton system of C sum s log(1 + exp(-y f)) + theta K theta / 2
    p = expit(f)
    y01 = (y > 0).astype(float)
    w = s * p * (1 - p)
    g_f = C * s * (p - y01)
    H = np.empty((n + 1, n + 1))
    H[:n, :n] = C * K @ (w[:, None] * K) + K
    H[:n, n] = C * K @ w
    H[n, :n] = H[:n, n]
    H[n, n] = C * w.sum()
    g = np.append(K @ (g_f + theta), g_f.sum())
    if not fit_intercept:
        H, g, d = H[:n, :n], g[:n], d[:n]
    np.testing.assert_allclose(H @ d, -g, rtol=1e-8, atol=1e-8 * np.abs(g).max())
    # the factor left in work is the Cholesky factor of B = I + C S K S
    L = np.tril(work)
    B = np.eye(n) + C * S[:, None] * K * S[None, :]
    np.testing.assert_allclose(L @ L.T, B, rtol=1e-12, atol=1e-12)
    # with the factor of the current point, the chord step is the Newton step
    d_theta, d_k_theta, d_b = newton._chord_direction(
        K, work, S, x2, denom, fit_intercept, f, y, s, C, theta
    )
    np.testing.assert_allclose(d_theta, a - theta, rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(d_k_theta, K @ d_theta, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(d_b, b_new - b, rtol=1e-9, atol=1e-12)


def test_cholesky_reports_non_positive_definite():
    rng = np.random.default_rng(22)
    A = rng.normal(size=(12, 12))
    spd = A @ A.T + np.eye(12)
    work = spd.copy()
    assert newton._cholesky(work)
    np.testing.assert_allclose(np.tril(work), np.linalg.cholesky(spd), rtol=1e-12, atol=1e-12)
    work = spd - 20 * np.eye(12) * np.abs(np.linalg.eigvalsh(spd)).max()
    assert not newton._cholesky(work)
    x = rng.normal(size=12)
    z = x.copy()
    work = spd.copy()
    newton._cholesky(work)
    newton._cho_solve(work, z)
    np.testing.assert_allclose(spd @ z, x, rtol=1e-10, atol=1e-10)


def _solver_inputs(K, y):
    return newton._symmetrize(K)[0], np.where(y == 1, 1.0, -1.0)


def test_chord_steps_save_factorisations():
    rng = np.random.default_rng(21)
    X = rng.normal(size=(150, 4))
    y = (np.sin(X[:, 0]) + 0.5 * rng.normal(size=150) > 0).astype(int)
    K, y_pm = _solver_inputs(rbf_kernel(X, gamma=0.2), y)
    s = np.ones(150)
    work = np.empty((150, 150))
    args = (K, y_pm, s, 1.0, True, 1e-10, 100, work, np.empty(0), 0.0, False)
    theta, b, n_iter, status, n_factor = newton._newton_solve(*args, newton._CHORD_START)
    assert newton._STATUS[status] == "converged"
    assert 0 < n_factor < n_iter
    # newton_binary runs exactly this solve
    theta2, b2, n_iter2, _ = newton.newton_binary(K, y_pm, s, 1.0, True, 1e-10, 100, work)
    np.testing.assert_array_equal(theta2, theta)
    assert (b2, n_iter2) == (b, n_iter)
    # and the result is the Newton-only optimum
    theta_n, b_n, n_iter_n, _, n_factor_n = newton._newton_solve(*args, -1.0)
    assert n_factor_n == n_iter_n
    np.testing.assert_allclose(K @ theta + b, K @ theta_n + b_n, atol=1e-9)


# ---------------------------------------------------------------------------------------------
# the compiled solver against the previous Python solver (kept in benchmarks/bench_klr.py)
# ---------------------------------------------------------------------------------------------
@functools.cache
def _bench_klr():
    path = Path(__file__).resolve().parents[1] / "benchmarks" / "bench_klr.py"
    spec = importlib.util.spec_from_file_location("_bench_klr_reference", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _reference(*args):
    return _bench_klr().reference_newton_binary(*args)


@pytest.mark.parametrize(
    ("case", "C", "fit_intercept", "max_iter"),
    [
        ("rbf", 1.0, True, 100),
        ("rbf", 30.0, False, 100),
        ("weighted", 0.2, True, 100),
        ("separable", 1e6, True, 100),
        ("separable", 1e6, True, 2),
        ("low_rank", 3.0, True, 100),
        ("indefinite", 100.0, True, 100),
    ],
)
def test_compiled_solver_matches_previous_solver(case, C, fit_intercept, max_iter):
    rng = np.random.default_rng(23)
    s = np.ones(60)
    if case == "separable":
        X, y = _separable()
        K = rbf_kernel(X, gamma=0.1)
        s = np.ones(40)
    elif case == "low_rank":
        phi = rng.normal(size=(60, 3))
        K = phi @ phi.T
        y = (phi[:, 0] + 0.5 * rng.normal(size=60) > 0).astype(int)
    else:
        X, y = _binary_data(24, 60, 3)
        K = rbf_kernel(X, gamma=0.5)
        if case == "weighted":
            s = rng.uniform(0.0, 3.0, size=60)
        if case == "indefinite":
            K = K - 0.6 * np.eye(60)
    K, y_pm = _solver_inputs(K, y)
    n = K.shape[0]
    new = newton.newton_binary(K, y_pm, s, C, fit_intercept, 1e-8, max_iter, np.empty((n, n)))
    old = _reference(K, y_pm, s, C, fit_intercept, 1e-8, max_iter, np.empty((n, n)))
    assert new[3] == old[3]
    if new[3] == "not_pd":
        assert case == "indefinite" and new[2] == old[2]
        return
    # Rounding differs (compiled loops vs BLAS), which can flip a chord-step decision on an
    # ill-conditioned problem: the iteration counts agree to a step, the optimum to tolerance.
    assert abs(new[2] - old[2]) <= 1
    f_new, f_old = K @ new[0] + new[1], K @ old[0] + old[1]
    np.testing.assert_allclose(f_new, f_old, rtol=0, atol=1e-7 * max(1.0, np.abs(f_old).max()))


def test_solver_releases_the_gil_and_threads_give_identical_fits():
    from concurrent.futures import ThreadPoolExecutor

    assert newton._newton_solve.targetoptions["nogil"]
    problems = []
    for seed in range(6):
        X, y = _binary_data(30 + seed, 50, 3)
        problems.append((rbf_kernel(X, gamma=0.4), y))

    def fit(problem):
        return KernelLogisticRegression(C=5.0).fit(*problem).dual_coef_

    serial = [fit(p) for p in problems]
    with ThreadPoolExecutor(2) as pool:
        threaded = list(pool.map(fit, problems))
    for a, b in zip(serial, threaded):
        np.testing.assert_array_equal(a, b)


# ---------------------------------------------------------------------------------------------
# robustness
# ---------------------------------------------------------------------------------------------
def _separable():
    rng = np.random.default_rng(5)
    X = np.vstack([rng.normal(-3, 0.5, size=(20, 2)), rng.normal(3, 0.5, size=(20, 2))])
    y = np.repeat([0, 1], 20)
    return X, y


@pytest.mark.parametrize("C", [1e3, 1e6, 1e9])
def test_separable_large_C_is_finite(C):
    X, y = _separable()
    K = rbf_kernel(X, gamma=0.1)
    with warnings.catch_warnings():
        warnings.simplefilter("error", ConvergenceWarning)
        clf = KernelLogisticRegression(C=C).fit(K, y)
    assert np.all(np.isfinite(clf.dual_coef_)) and np.isfinite(clf.intercept_).all()
    proba = clf.predict_proba(K)
    assert np.all(proba > 0) and np.all(proba < 1)
    np.testing.assert_array_equal(clf.predict(K), y)
    assert np.all(np.isfinite(clf.predict_log_proba(K)))
    assert 1 <= clf.n_iter_[0] < 100


def test_max_iter_warns_and_records_n_iter():
    X, y = _separable()
    K = rbf_kernel(X, gamma=0.1)
    with pytest.warns(ConvergenceWarning, match="max_iter=2"):
        clf = KernelLogisticRegression(C=1e6, max_iter=2).fit(K, y)
    np.testing.assert_array_equal(clf.n_iter_, [2])
    proba = clf.predict_proba(K)
    assert np.all(np.isfinite(clf.dual_coef_)) and np.all((proba > 0) & (proba < 1))


@pytest.mark.filterwarnings("ignore::scipy.linalg.LinAlgWarning")  # sklearn's reference fit
@pytest.mark.parametrize("scale", [1e-12, 1e-3, 1e3, 1e8])
def test_extreme_kernel_scales(scale):
    X, y = _binary_data(6, 30, 3, noise=0.3)
    K = scale * rbf_kernel(X, gamma=0.3)
    clf = KernelLogisticRegression(C=10.0).fit(K, y)
    # Reference: the same kernel through explicit features.
    lam, V = np.linalg.eigh(K)
    keep = lam > 1e-10 * lam.max()
    phi = V[:, keep] * np.sqrt(lam[keep])
    lr = LogisticRegression(C=10.0, **_LR).fit(phi, y)
    np.testing.assert_allclose(clf.predict_proba(K), lr.predict_proba(phi), atol=1e-5)


def test_zero_kernel_gives_prior():
    # k = 0 everywhere: the model is the (weighted) class prior through the intercept, and a
    # sample unlike every training sample gets sigmoid(theta_0) (paper, Section 2.4).
    y = np.array([0, 1, 1, 1, 0, 1])
    clf = KernelLogisticRegression().fit(np.zeros((6, 6)), y)
    np.testing.assert_allclose(clf.predict_proba(np.zeros((1, 6)))[0, 1], 4 / 6, atol=1e-12)
    X, y = _binary_data(7, 30, 2)
    clf = KernelLogisticRegression(C=3.0).fit(rbf_kernel(X), y)
    np.testing.assert_allclose(
        clf.predict_proba(np.zeros((2, 30)))[:, 1], expit(clf.intercept_[0]), atol=1e-15
    )


def test_indefinite_gram_warns_and_fits():
    X, y = _binary_data(8, 25, 3)
    K = rbf_kernel(X, gamma=0.5) - 0.6 * np.eye(25)
    with pytest.warns(UserWarning, match="not positive semi-definite"):
        clf = KernelLogisticRegression(C=100.0).fit(K, y)
    assert np.all(np.isfinite(clf.dual_coef_))
    assert np.all(np.isfinite(clf.predict_proba(K)))


def test_nearly_symmetric_gram_is_accepted():
    X, y = _binary_data(9, 20, 2)
    K = rbf_kernel(X)
    noisy = K + 1e-13 * np.random.default_rng(0).normal(size=K.shape)
    a = KernelLogisticRegression(tol=1e-10).fit(K, y).predict_proba(K)
    b = KernelLogisticRegression(tol=1e-10).fit(noisy, y).predict_proba(K)
    np.testing.assert_allclose(a, b, atol=1e-9)


# ---------------------------------------------------------------------------------------------
# sample weights
# ---------------------------------------------------------------------------------------------
@settings(max_examples=15, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), n_classes=st.integers(2, 3))
def test_integer_weights_equal_duplication(seed, n_classes):
    rng = np.random.default_rng(seed)
    X = rng.normal(size=(24, 3))
    y = np.arange(24) % n_classes
    w = rng.integers(0, 4, size=24)
    w[:n_classes] = 1  # every class keeps weight
    idx = np.repeat(np.arange(24), w)
    X_test = rng.normal(size=(9, 3))
    K, K_test = rbf_kernel(X, gamma=0.4), rbf_kernel(X_test, X, gamma=0.4)
    weighted = KernelLogisticRegression(C=4.0, tol=1e-10).fit(K, y, sample_weight=w)
    duplicated = KernelLogisticRegression(C=4.0, tol=1e-10).fit(K[np.ix_(idx, idx)], y[idx])
    np.testing.assert_allclose(
        weighted.predict_proba(K_test), duplicated.predict_proba(K_test[:, idx]), atol=1e-8
    )
    # zero-weight samples get a zero coefficient
    assert np.all(weighted.dual_coef_[:, w == 0] == 0)


def test_class_weight_balanced_equals_reweighting():
    X, y = _binary_data(10, 40, 2)
    y[:30] = 0
    K = rbf_kernel(X)
    balanced = KernelLogisticRegression(class_weight="balanced", tol=1e-10).fit(K, y)
    counts = np.bincount(y)
    sw = (len(y) / (2 * counts))[y]
    manual = KernelLogisticRegression(tol=1e-10).fit(K, y, sample_weight=sw)
    np.testing.assert_allclose(balanced.predict_proba(K), manual.predict_proba(K), atol=1e-10)


# ---------------------------------------------------------------------------------------------
# kernel modes and model selection
# ---------------------------------------------------------------------------------------------
class _MeanRBF(TransformerMixin, BaseEstimator):
    """Test-local set kernel: RBF between the means of variable-size point sets."""

    def __init__(self, gamma=1.0):
        self.gamma = gamma

    @staticmethod
    def _means(X):
        return np.array([np.mean(x, axis=0) for x in X])

    def fit(self, X, y=None):
        self.means_ = self._means(X)
        return self

    def transform(self, X):
        return rbf_kernel(self._means(X), self.means_, gamma=self.gamma)


def _set_data(n=48, seed=11):
    rng = np.random.default_rng(seed)
    centres = rng.normal(size=(n, 2))
    X = [c + 0.3 * rng.normal(size=(rng.integers(1, 6), 2)) for c in centres]
    y = (np.linalg.norm(centres, axis=1) + 0.3 * rng.normal(size=n) > 1.0).astype(int)
    return X, y


def test_kernel_object_grid_search_matches_precomputed_pipeline():
    X, y = _set_data()
    cv = KFold(4, shuffle=True, random_state=0)
    grid_c = [0.1, 1.0, 10.0]
    grid_g = [0.1, 1.0, 10.0]
    direct = GridSearchCV(
        KernelLogisticRegression(kernel=_MeanRBF()),
        {"kernel__gamma": grid_g, "C": grid_c},
        cv=cv,
        scoring="neg_log_loss",
    ).fit(X, y)
    pipe = GridSearchCV(
        Pipeline([("k", _MeanRBF()), ("klr", KernelLogisticRegression(kernel="precomputed"))]),
        {"k__gamma": grid_g, "klr__C": grid_c},
        cv=cv,
        scoring="neg_log_loss",
    ).fit(X, y)
    direct_scores = {
        (p["kernel__gamma"], p["C"]): score
        for p, score in zip(direct.cv_results_["params"], direct.cv_results_["mean_test_score"])
    }
    pipe_scores = {
        (p["k__gamma"], p["klr__C"]): score
        for p, score in zip(pipe.cv_results_["params"], pipe.cv_results_["mean_test_score"])
    }
    assert direct_scores.keys() == pipe_scores.keys() and len(direct_scores) == 9
    for key, score in direct_scores.items():
        np.testing.assert_allclose(score, pipe_scores[key], rtol=1e-8)
    assert direct.best_params_ == {
        "kernel__gamma": pipe.best_params_["k__gamma"],
        "C": pipe.best_params_["klr__C"],
    }
    # the scores actually depend on the kernel parameter
    assert np.ptp(direct.cv_results_["mean_test_score"]) > 1e-3
    assert direct.best_estimator_.kernel_.gamma == direct.best_params_["kernel__gamma"]


def test_kernel_object_clone_pickle_cross_val():
    X, y = _set_data(30)
    est = KernelLogisticRegression(C=2.0, kernel=_MeanRBF(gamma=0.5))
    assert est.get_params(deep=True)["kernel__gamma"] == 0.5
    est.set_params(kernel__gamma=0.7)
    c = clone(est)
    assert c.kernel is not est.kernel and c.get_params()["kernel__gamma"] == 0.7
    assert not get_tags(est).input_tags.pairwise
    est.fit(X, y)
    assert not hasattr(est, "n_features_in_")
    assert est.kernel_ is not est.kernel and hasattr(est.kernel_, "means_")
    assert not hasattr(est.kernel, "means_")
    restored = pickle.loads(pickle.dumps(est))
    np.testing.assert_array_equal(restored.predict_proba(X), est.predict_proba(X))
    ref = Pipeline([("k", _MeanRBF(gamma=0.7)), ("klr", KernelLogisticRegression(C=2.0))])
    scores = cross_val_score(est, X, y, cv=3, scoring="neg_log_loss")
    scores_ref = cross_val_score(ref, X, y, cv=3, scoring="neg_log_loss")
    np.testing.assert_allclose(scores, scores_ref, rtol=1e-10)


def test_pairwise_tag_is_dynamic_and_cv_slices_gram():
    est = KernelLogisticRegression(kernel="rbf")
    assert not get_tags(est).input_tags.pairwise
    est.set_params(kernel="precomputed")
    assert get_tags(est).input_tags.pairwise
    X, y = _binary_data(12, 40, 3)
    K = rbf_kernel(X, gamma=0.3)
    pre = cross_val_score(KernelLogisticRegression(C=2.0), K, y, cv=4, scoring="neg_log_loss")
    vec = cross_val_score(
        KernelLogisticRegression(C=2.0, kernel="rbf", kernel_params={"gamma": 0.3}),
        X,
        y,
        cv=4,
        scoring="neg_log_loss",
    )
    np.testing.assert_allclose(pre, vec, rtol=1e-10)


def test_callable_kernel():
    X, y = _binary_data(13, 25, 2)

    def kern(a, b, gamma=1.0):
        return np.exp(-gamma * np.sum((a - b) ** 2))

    cal = KernelLogisticRegression(kernel=kern, kernel_params={"gamma": 0.3}).fit(X, y)
    ref = KernelLogisticRegression().fit(rbf_kernel(X, gamma=0.3), y)
    np.testing.assert_allclose(cal.predict_proba(X), ref.predict_proba(rbf_kernel(X, gamma=0.3)))
    np.testing.assert_array_equal(cal.X_fit_, X)


# ---------------------------------------------------------------------------------------------
# errors
# ---------------------------------------------------------------------------------------------
def test_bad_inputs():
    X, y = _binary_data(14, 10, 3)
    K = rbf_kernel(X)
    with pytest.raises(ValueError, match="square training Gram"):
        KernelLogisticRegression().fit(X, y)
    clf = KernelLogisticRegression().fit(K, y)
    with pytest.raises(ValueError, match="9 features, but KernelLogisticRegression is expecting"):
        clf.predict(K[:, :9])
    with pytest.raises(ValueError, match="symmetric"):
        KernelLogisticRegression().fit(np.triu(K), y)
    with pytest.raises(ValueError, match="one class"):
        KernelLogisticRegression().fit(K, np.zeros(10))
    with pytest.raises(ValueError, match="class"):
        KernelLogisticRegression().fit(K, y, sample_weight=y.astype(float))
    with pytest.raises(ValueError, match="sample 2"):
        KernelLogisticRegression().fit(K, y, sample_weight=[1, 1, -1] + [1] * 7)
    with pytest.raises(ValueError, match="sample_weight.shape"):
        KernelLogisticRegression().fit(K, y, sample_weight=np.ones(9))
    for C in [0, -1.0, np.inf, "1"]:
        with pytest.raises(ValueError, match="'C' parameter"):
            KernelLogisticRegression(C=C).fit(K, y)
    with pytest.raises(ValueError, match="max_iter"):
        KernelLogisticRegression(max_iter=0).fit(K, y)
    with pytest.raises(ValueError, match="'kernel' parameter"):
        KernelLogisticRegression(kernel="gaussian").fit(X, y)
    with pytest.raises(ValueError, match="kernel_params"):
        KernelLogisticRegression(kernel_params={"gamma": 1.0}).fit(K, y)
    with pytest.raises(TypeError, match="instance"):
        KernelLogisticRegression(kernel=_MeanRBF).fit(X, y)
    with pytest.raises(ValueError, match="not class labels"):
        KernelLogisticRegression(class_weight={5: 1.0}).fit(K, y)


class _BadKernel(_MeanRBF):
    def transform(self, X):
        return super().transform(X)[:, :-1]


def test_kernel_object_bad_output():
    X, y = _set_data(12)
    with pytest.raises(ValueError, match="expected a square Gram"):
        KernelLogisticRegression(kernel=_BadKernel()).fit(X, y)
    clf = KernelLogisticRegression(kernel=_MeanRBF()).fit(X, y)
    clf.kernel_ = _BadKernel().fit(X)
    with pytest.raises(ValueError, match=r"expected \(n_samples, 12\)"):
        clf.predict(X)
    with pytest.raises(ValueError, match="12 samples"):
        KernelLogisticRegression(kernel=_MeanRBF()).fit(X, y[:-1])


class _PlainLinearKernel:
    """Duck-typed kernel that is not a scikit-learn estimator (no get_params)."""

    def fit(self, X):
        self.X_ = np.asarray(X, dtype=float)
        return self

    def transform(self, X):
        return np.asarray(X, dtype=float) @ self.X_.T


def test_duck_typed_kernel_object_is_copied():
    X, y = _binary_data(15, 20, 3)
    kern = _PlainLinearKernel()
    clf = KernelLogisticRegression(C=0.5, kernel=kern, tol=1e-10).fit(X, y)
    assert clf.kernel_ is not kern and not hasattr(kern, "X_")
    ref = KernelLogisticRegression(C=0.5, kernel="linear", tol=1e-10).fit(X, y)
    np.testing.assert_allclose(clf.predict_proba(X), ref.predict_proba(X), atol=1e-12)


def test_single_blas_thread_section_restores_setting_under_concurrency():
    import threading
    import time

    from threadpoolctl import threadpool_info

    from skcontact.linear_model._blas import _ONE_BLAS_THREAD

    def blas_threads():
        return [i["num_threads"] for i in threadpool_info() if i["user_api"] == "blas"]

    before = blas_threads()
    inside = []

    def work():
        for _ in range(50):
            with _ONE_BLAS_THREAD:
                inside.append(blas_threads())
                time.sleep(1e-4)

    threads = [threading.Thread(target=work) for _ in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert all(all(n == 1 for n in counts) for counts in inside)
    assert blas_threads() == before


def test_negative_class_weight_is_named_as_negative():
    X, y = _binary_data(14, 10, 3)
    K = rbf_kernel(X)
    with pytest.raises(ValueError, match="negative weights are not allowed"):
        KernelLogisticRegression(class_weight={0: -1}).fit(K, y)
    with pytest.raises(ValueError, match=r"class_weight\[1\]"):
        KernelLogisticRegression(class_weight={1: np.inf}).fit(K, y)
    # a zero class weight still gets the "all zero" message
    with pytest.raises(ValueError, match="all zero"):
        KernelLogisticRegression(class_weight={0: 0.0}).fit(K, y)


def test_overflowing_decision_values_raise():
    X, y = _binary_data(14, 10, 3)
    clf = KernelLogisticRegression(C=10.0).fit(rbf_kernel(X), y)
    assert np.abs(clf.dual_coef_).max() > 0
    K_test = np.full((3, 10), 1e308)
    with pytest.raises(ValueError, match="sample 0 is not finite"):
        clf.predict_proba(K_test)


def test_non_finite_pairwise_kernel_values_raise():
    X, y = _binary_data(14, 10, 3)
    X = X * 1e200
    with pytest.raises(ValueError, match="non-finite value for sample"):
        KernelLogisticRegression(kernel="poly", kernel_params={"degree": 3}).fit(X, y)


class _NaNKernel(_MeanRBF):
    def transform(self, X):
        K = super().transform(X)
        K[1, 0] = np.nan
        return K


def test_kernel_object_non_finite_rows_raise():
    X, y = _set_data(12)
    with pytest.raises(ValueError, match="non-finite value for training sample 1"):
        KernelLogisticRegression(kernel=_NaNKernel()).fit(X, y)
    clf = KernelLogisticRegression(kernel=_MeanRBF()).fit(X, y)
    clf.kernel_ = _NaNKernel().fit(X)
    with pytest.raises(ValueError, match="non-finite value for sample 1"):
        clf.predict(X)


# ---------------------------------------------------------------------------------------------
# warm starts
# ---------------------------------------------------------------------------------------------
def _clustered_gram(n, seed):
    """The benchmark's problem: an RBF Gram on clustered data, non-linear labels."""
    return _bench_klr().make_problem(n, seed)


def test_warm_start_along_c_path_equals_cold_with_fewer_iterations():
    K, y = _clustered_gram(80, 2)
    warm = KernelLogisticRegression(warm_start=True)
    iters_warm = iters_cold = 0
    for C in [0.1, 1.0, 10.0, 100.0, 1000.0]:
        warm.set_params(C=C).fit(K, y)
        cold = KernelLogisticRegression(C=C).fit(K, y)
        f_warm, f_cold = warm.decision_function(K), cold.decision_function(K)
        np.testing.assert_allclose(f_warm, f_cold, rtol=0, atol=1e-6 * np.abs(f_cold).max())
        iters_warm += int(warm.n_iter_[0])
        iters_cold += int(cold.n_iter_[0])
    assert iters_warm < iters_cold


def test_warm_start_starts_from_the_previous_solution():
    X, y = _binary_data(40, 50, 3)
    K = rbf_kernel(X, gamma=0.5)
    clf = KernelLogisticRegression(C=10.0, warm_start=True).fit(K, y)
    first = clf.decision_function(K)
    assert clf.n_iter_[0] > 1
    clf.fit(K, y)  # starts at the optimum: one step, within tol
    np.testing.assert_array_equal(clf.n_iter_, [1])
    np.testing.assert_allclose(clf.decision_function(K), first, atol=1e-6)
    # multiclass: one start per one-vs-rest problem
    y3 = np.arange(50) % 3
    clf3 = KernelLogisticRegression(C=10.0, warm_start=True).fit(K, y3)
    clf3.fit(K, y3)
    np.testing.assert_array_equal(clf3.n_iter_, [1, 1, 1])
    # warm_start=False always starts cold: a refit repeats the first fit exactly
    cold = KernelLogisticRegression(C=10.0).fit(K, y)
    n_iter, coef = cold.n_iter_.copy(), cold.dual_coef_.copy()
    cold.fit(K, y)
    np.testing.assert_array_equal(cold.n_iter_, n_iter)
    np.testing.assert_array_equal(cold.dual_coef_, coef)


def test_warm_start_falls_back_to_cold_for_other_n_or_classes():
    X, y = _binary_data(41, 60, 3)
    K = rbf_kernel(X, gamma=0.5)

    def assert_cold(est, K_fit, y_fit):
        ref = KernelLogisticRegression(C=est.C).fit(K_fit, y_fit)
        np.testing.assert_array_equal(est.dual_coef_, ref.dual_coef_)
        np.testing.assert_array_equal(est.intercept_, ref.intercept_)
        np.testing.assert_array_equal(est.n_iter_, ref.n_iter_)

    est = KernelLogisticRegression(C=3.0, warm_start=True).fit(K, y)
    est.fit(K[:50, :50], y[:50])  # other number of training samples
    assert_cold(est, K[:50, :50], y[:50])
    est.fit(K[:50, :50], y[:50] + 1)  # same shape of dual_coef_, other classes
    assert_cold(est, K[:50, :50], y[:50] + 1)
    y3 = np.arange(50) % 3
    est.fit(K[:50, :50], y3)  # other number of classes
    assert_cold(est, K[:50, :50], y3)


def test_warm_start_survives_the_indefinite_gram_retry():
    X, y = _binary_data(8, 25, 3)
    K = rbf_kernel(X, gamma=0.5) - 0.6 * np.eye(25)
    clf = KernelLogisticRegression(C=10.0, warm_start=True)
    with pytest.warns(UserWarning, match="not positive semi-definite"):
        clf.fit(K, y)
    clf.set_params(C=100.0)
    with pytest.warns(UserWarning, match="not positive semi-definite"):
        clf.fit(K, y)
    with pytest.warns(UserWarning, match="not positive semi-definite"):
        cold = KernelLogisticRegression(C=100.0).fit(K, y)
    np.testing.assert_allclose(
        clf.decision_function(K), cold.decision_function(K), atol=1e-6 * np.abs(K).max()
    )


def test_warm_start_is_validated_and_theta0_shape_checked():
    X, y = _binary_data(42, 20, 3)
    K = rbf_kernel(X)
    with pytest.raises(ValueError, match="'warm_start' parameter"):
        KernelLogisticRegression(warm_start="yes").fit(K, y)
    work = np.empty((20, 20))
    with pytest.raises(ValueError, match=r"one coefficient per training sample, shape \(20,\)"):
        newton.newton_binary(
            K, np.where(y == 1, 1.0, -1.0), np.ones(20), 1.0, True, 1e-6, 10, work, np.zeros(19)
        )


def test_single_blas_thread_section_limits_in_a_thread_after_the_main_thread():
    # threadpoolctl lets only one "controlling" thread change OpenBLAS's process-wide pool:
    # after the main thread used the section, a worker thread's section must still limit it.
    import threading

    from threadpoolctl import threadpool_info

    from skcontact.linear_model._blas import _ONE_BLAS_THREAD

    def blas_threads():
        return [i["num_threads"] for i in threadpool_info() if i["user_api"] == "blas"]

    before = blas_threads()
    with _ONE_BLAS_THREAD:
        assert all(n == 1 for n in blas_threads())
    inside = []

    def work():
        with _ONE_BLAS_THREAD:
            inside.append(blas_threads())

    thread = threading.Thread(target=work)
    thread.start()
    thread.join()
    assert inside and all(n == 1 for n in inside[0])
    assert blas_threads() == before


def test_single_blas_thread_section_restores_when_another_thread_leaves_last():
    # thread A enters first and stays alive (a pool worker); thread B leaves the section last
    # and must restore the setting although A was the thread that limited it
    import threading

    from threadpoolctl import threadpool_info

    from skcontact.linear_model._blas import _ONE_BLAS_THREAD

    def blas_threads():
        return [i["num_threads"] for i in threadpool_info() if i["user_api"] == "blas"]

    before = blas_threads()
    a_in, b_in, a_out, done = (threading.Event() for _ in range(4))
    seen = []

    def first():
        with _ONE_BLAS_THREAD:
            a_in.set()
            b_in.wait()
        a_out.set()
        done.wait()

    def last():
        a_in.wait()
        with _ONE_BLAS_THREAD:
            b_in.set()
            a_out.wait()
            seen.append(blas_threads())

    threads = [threading.Thread(target=first), threading.Thread(target=last)]
    for t in threads:
        t.start()
    threads[1].join()
    after_last = blas_threads()  # A is still alive here
    done.set()
    threads[0].join()
    assert seen and all(n == 1 for n in seen[0])
    assert after_last == before
    assert blas_threads() == before
