"""Tests for skcontact.gaussian_process (the Bhattacharyya kernel as a GP kernel)."""

import pickle

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from sklearn.base import clone
from sklearn.gaussian_process import GaussianProcessClassifier
from sklearn.gaussian_process.kernels import ConstantKernel

from skcontact import ContactSets
from skcontact.gaussian_process import (
    BhattacharyyaGPKernel,
    GPKernelTransformer,
    LearnedKernelLogisticRegression,
    as_gp_input,
    tune_kernel_hyperparameters,
)
from skcontact.kernels import BhattacharyyaKernel


def _sets(seed, n=8, d=6, sizes=(0, 1, 1, 2, 3, 5), scale=0.05):
    rng = np.random.default_rng(seed)
    return [
        rng.normal(scale=scale, size=(int(rng.choice(sizes)), d)) + rng.normal(scale=scale, size=d)
        for _ in range(n)
    ]


def _reference_kernel(X, Y, s, reg=1e-6):
    """Slow reference: D_B with numpy's slogdet and solve, per pair."""
    out = np.empty((len(X), len(Y)))
    for a, x in enumerate(X):
        for b, z in enumerate(Y):
            if len(x) == 0 or len(z) == 0:
                out[a, b] = float(len(x) == 0 and len(z) == 0)
                continue
            mats = []
            for w in (x, z):
                c = np.cov(w.T, bias=True) if len(w) > 1 else np.zeros((w.shape[1],) * 2)
                mats.append(np.atleast_2d(c) + np.diag(s) + reg * np.eye(w.shape[1]))
            S = 0.5 * (mats[0] + mats[1])
            dmu = x.mean(axis=0) - z.mean(axis=0)
            D = (
                dmu @ np.linalg.solve(S, dmu) / 8
                + 0.5 * np.linalg.slogdet(S)[1]
                - 0.25 * np.linalg.slogdet(mats[0])[1]
                - 0.25 * np.linalg.slogdet(mats[1])[1]
            )
            out[a, b] = np.exp(-D)
    return out


def _fd_gradient(kernel, X, h=1e-5):
    theta = kernel.theta
    out = np.empty((*kernel(X).shape, theta.size))
    for t in range(theta.size):
        e = np.zeros_like(theta)
        e[t] = h
        out[..., t] = (
            kernel.clone_with_theta(theta + e)(X) - kernel.clone_with_theta(theta - e)(X)
        ) / (2 * h)
    return out


KERNELS = {
    "iso": lambda rng: BhattacharyyaGPKernel(sigma_p=0.03, sigma_n=0.4),
    "ard": lambda rng: BhattacharyyaGPKernel(sigma0=rng.uniform(0.01, 0.6, size=6)),
    "ard-shared": lambda rng: BhattacharyyaGPKernel(sigma0=0.08),
    "iso-fixed-n": lambda rng: BhattacharyyaGPKernel(sigma_p=0.02, sigma_n_bounds="fixed"),
}


# ---------------------------------------------------------------------------------------------
# values and gradients
# ---------------------------------------------------------------------------------------------
@pytest.mark.parametrize("name", sorted(KERNELS))
def test_values_match_reference_and_transformer(name):
    rng = np.random.default_rng(1)
    kernel = KERNELS[name](rng)
    X, Y = _sets(2), _sets(3, n=5)
    s = kernel.to_transformer()._sigma0_diag(6)
    K, _ = kernel(X, eval_gradient=True)
    np.testing.assert_allclose(K, _reference_kernel(X, X, s), rtol=1e-9, atol=1e-300)
    np.testing.assert_allclose(kernel(X), K, rtol=1e-11, atol=1e-300)
    np.testing.assert_allclose(kernel(Y, X), _reference_kernel(Y, X, s), rtol=1e-9, atol=1e-300)
    np.testing.assert_allclose(
        kernel(X, Y), kernel.to_transformer().fit(Y).transform(X), rtol=1e-14, atol=0
    )
    np.testing.assert_array_equal(kernel.diag(X), np.ones(len(X)))


@settings(max_examples=12, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), name=st.sampled_from(sorted(KERNELS)))
def test_gradient_matches_central_finite_differences(seed, name):
    rng = np.random.default_rng(seed)
    kernel = KERNELS[name](rng)
    X = _sets(seed, n=7)
    X[0] = X[0][:1] if len(X[0]) else rng.normal(scale=0.05, size=(1, 6))  # a one-contact set
    K, G = kernel(X, eval_gradient=True)
    assert G.shape == (*K.shape, kernel.n_dims)
    num = _fd_gradient(kernel, X)
    scale = max(np.abs(G).max(), 1e-12)
    np.testing.assert_allclose(G, num, rtol=0, atol=1e-6 * scale)
    # entry-wise relative agreement where the gradient is not tiny
    big = np.abs(num) > 1e-3 * scale
    np.testing.assert_allclose(G[big], num[big], rtol=1e-6)
    # empty sets and the diagonal have zero gradient
    assert np.all(G[np.arange(len(X)), np.arange(len(X))] == 0)
    empty = [i for i, x in enumerate(X) if len(x) == 0]
    assert np.all(G[empty] == 0) and np.all(G[:, empty] == 0)


def test_gradient_three_dimensional_positions_only():
    """d = 3 under ISO: sigma_n touches no dimension, so its gradient is zero."""
    X = [x[:, :3] for x in _sets(4)]
    kernel = BhattacharyyaGPKernel(sigma_p=0.04, sigma_n=0.5)
    _, G = kernel(X, eval_gradient=True)
    names = [h.name for h in kernel.hyperparameters if not h.fixed]
    assert names == ["sigma_n", "sigma_p"]
    assert np.all(G[..., 0] == 0)
    np.testing.assert_allclose(G, _fd_gradient(kernel, X), rtol=0, atol=1e-6 * np.abs(G).max())


# ---------------------------------------------------------------------------------------------
# the sklearn Kernel interface
# ---------------------------------------------------------------------------------------------
def test_hyperparameters_theta_bounds_and_clone_with_theta():
    iso = BhattacharyyaGPKernel(sigma_p=0.02, sigma_n=0.3, sigma_p_bounds=(1e-3, 0.5))
    assert iso.n_dims == 2
    np.testing.assert_allclose(iso.theta, np.log([0.3, 0.02]))  # alphabetical: sigma_n, sigma_p
    np.testing.assert_allclose(iso.bounds, np.log([[1e-3, 10.0], [1e-3, 0.5]]))
    moved = iso.clone_with_theta(np.log([0.7, 0.05]))
    assert moved.sigma_n == pytest.approx(0.7) and moved.sigma_p == pytest.approx(0.05)
    assert iso.sigma_p == 0.02  # the original is untouched
    ard = BhattacharyyaGPKernel(sigma0=[0.1, 0.2, 0.3, 0.4, 0.5, 0.6])
    assert ard.n_dims == 6 and ard.bounds.shape == (6, 2)
    back = ard.clone_with_theta(ard.theta)
    np.testing.assert_allclose(back.sigma0, ard.sigma0)
    assert clone(ard) == ard and back != BhattacharyyaGPKernel(sigma0=np.ones(6))
    fixed = BhattacharyyaGPKernel(sigma_p_bounds="fixed", sigma_n_bounds="fixed")
    assert fixed.n_dims == 0
    assert not iso.is_stationary() and not iso.requires_vector_input
    with pytest.raises(ValueError, match="Y is None"):
        iso(_sets(0), _sets(1), eval_gradient=True)
    with pytest.raises(ValueError, match="sigma_p_bounds"):
        _ = BhattacharyyaGPKernel(sigma_p_bounds=(0.0, 1.0)).bounds
    restored = pickle.loads(pickle.dumps(ard))
    assert restored == ard


def test_singular_covariance_is_reported():
    X = [np.zeros((1, 3)), np.ones((1, 3))]
    kernel = BhattacharyyaGPKernel(sigma0=[1.0, 0.0, 1.0], reg_covar=0)
    with pytest.raises(ValueError, match="sample 0"):
        kernel(X, eval_gradient=True)


def test_as_gp_input_and_products_with_sklearn_kernels():
    X = ContactSets.from_list(_sets(5))
    Xg = as_gp_input(X)
    assert Xg.shape == (len(X),) and Xg.dtype == object
    kernel = ConstantKernel(2.0) * BhattacharyyaGPKernel(sigma_p=0.05)
    K, G = kernel(Xg, eval_gradient=True)
    assert G.shape == (len(X), len(X), 3)
    np.testing.assert_allclose(K, 2.0 * BhattacharyyaGPKernel(sigma_p=0.05)(X), rtol=1e-14)
    np.testing.assert_allclose(kernel.diag(Xg), 2.0)
    np.testing.assert_allclose(
        GPKernelTransformer(kernel).fit(X).transform(X[:3]), K[:3], rtol=1e-12, atol=1e-300
    )
    restored = pickle.loads(pickle.dumps(Xg))
    np.testing.assert_array_equal(restored[2].points, X[2])


# ---------------------------------------------------------------------------------------------
# learning the hyperparameters
# ---------------------------------------------------------------------------------------------
def _spread_problem(seed, n=40):
    """Class 1 sets are spread out in the first dimensions, class 0 sets are tight."""
    rng = np.random.default_rng(seed)
    y = np.arange(n) % 2
    X = []
    for label in y:
        scale = np.array([0.01, 0.01, 0.01, 0.2, 0.2, 0.2]) * (1 + 2 * label)
        X.append(rng.normal(size=(int(rng.integers(2, 6)), 6)) * scale)
    return X, y


@pytest.mark.filterwarnings("ignore::sklearn.exceptions.ConvergenceWarning")
def test_gp_classifier_fits_on_contact_sets_and_improves_lml():
    X, y = _spread_problem(0)
    init = BhattacharyyaGPKernel(sigma_p=0.3, sigma_n=3.0)
    gpc = GaussianProcessClassifier(kernel=init, random_state=0).fit(as_gp_input(X), y)
    assert isinstance(gpc.kernel_, BhattacharyyaGPKernel)
    assert gpc.log_marginal_likelihood_value_ > gpc.log_marginal_likelihood(init.theta) + 1.0
    assert gpc.kernel_.sigma_p != init.sigma_p
    Xt, yt = _spread_problem(1)
    assert gpc.score(as_gp_input(Xt), yt) > 0.8
    assert gpc.predict_proba(as_gp_input(Xt)).shape == (len(Xt), 2)


def test_tune_kernel_hyperparameters_binary_and_multiclass():
    X, y = _spread_problem(2, n=30)
    res = tune_kernel_hyperparameters(BhattacharyyaGPKernel(sigma0=np.full(6, 1.0)), X, y)
    assert res.log_marginal_likelihood > res.initial_log_marginal_likelihood
    assert isinstance(res.kernel, BhattacharyyaGPKernel) and res.kernel.sigma0.shape == (6,)
    assert 1e-2 <= res.C <= 1e3 and res.n_evaluations > 1
    y3 = y.copy()
    y3[::3] = 2
    res3 = tune_kernel_hyperparameters(
        BhattacharyyaGPKernel(sigma_p=0.5, sigma_n=2.0), X, y3, learn_C=False, C=5.0
    )
    assert res3.C == 5.0
    assert res3.log_marginal_likelihood >= res3.initial_log_marginal_likelihood
    with pytest.raises(ValueError, match="two classes"):
        tune_kernel_hyperparameters(BhattacharyyaGPKernel(), X, np.zeros(len(X)))
    with pytest.raises(ValueError, match="no free hyperparameters"):
        tune_kernel_hyperparameters(
            BhattacharyyaGPKernel(sigma_p_bounds="fixed", sigma_n_bounds="fixed"),
            X,
            y,
            learn_C=False,
        )


def test_learned_klr_fits_predicts_and_clones():
    X, y = _spread_problem(3)
    clf = LearnedKernelLogisticRegression(
        BhattacharyyaGPKernel(sigma_p=0.3, sigma_n=3.0), n_restarts=1, random_state=0
    )
    clf.fit(ContactSets.from_list(X), y)
    assert clf.log_marginal_likelihood_value_ > clf.initial_log_marginal_likelihood_
    assert isinstance(clf.estimator_.kernel_, BhattacharyyaKernel)
    assert clf.estimator_.C == clf.C_
    Xt, yt = _spread_problem(4)
    assert clf.score(Xt, yt) > 0.8
    proba = clf.predict_proba(Xt)
    np.testing.assert_allclose(proba.sum(axis=1), 1.0)
    np.testing.assert_array_equal(clf.predict(Xt), clf.classes_[np.argmax(proba, axis=1)])
    assert clf.decision_function(Xt).shape == (len(Xt),)
    c = clone(clf)
    assert not hasattr(c, "estimator_") and c.get_params()["kernel__sigma_p"] == 0.3
    restored = pickle.loads(pickle.dumps(clf))
    np.testing.assert_array_equal(restored.predict_proba(Xt), proba)


def test_count_gp_kernel_gradient_and_transformer_conversion():
    X = _sets(6, n=9)
    from skcontact.gaussian_process import ContactCountGPKernel, as_kernel_transformer

    count = ContactCountGPKernel(gamma=0.7)
    K, G = count(X, eval_gradient=True)
    n = np.array([len(x) for x in X])
    diff = np.log(1 + n)[:, None] - np.log(1 + n)[None, :]
    np.testing.assert_allclose(K, np.exp(-0.7 * diff**2), rtol=1e-14)
    np.testing.assert_allclose(G, _fd_gradient(count, X), rtol=0, atol=1e-7)
    product = ConstantKernel(1.5) * BhattacharyyaGPKernel(sigma_p=0.04) * count
    K, G = product(X, eval_gradient=True)
    np.testing.assert_allclose(G, _fd_gradient(product, X), rtol=0, atol=1e-6 * np.abs(G).max())
    transformer = as_kernel_transformer(product)
    np.testing.assert_allclose(transformer.fit_transform(X), K, rtol=1e-12, atol=1e-300)
    Y = _sets(7, n=3)
    np.testing.assert_allclose(transformer.transform(Y), product(Y, X), rtol=1e-12, atol=1e-300)
    # a learned composite: LML improves and the final classifier uses the converted kernel
    Xs, y = _spread_problem(5, n=30)
    clf = LearnedKernelLogisticRegression(BhattacharyyaGPKernel() * ContactCountGPKernel())
    clf.fit(Xs, y)
    assert clf.log_marginal_likelihood_value_ > clf.initial_log_marginal_likelihood_
    assert type(clf.estimator_.kernel_).__name__ == "ProductKernel"


def test_kernel_values_use_the_public_pairwise_method():
    from skcontact.gaussian_process._input import to_contact_sets
    from skcontact.gaussian_process._kernels import _kernel_values

    X = to_contact_sets(_sets(3))
    Y = to_contact_sets(_sets(4, n=5))
    sentinel = np.full((len(X), len(Y)), 0.25)

    class _WithPairwise(BhattacharyyaKernel):
        def pairwise(self, A, B=None):
            assert A is X and B is Y
            return sentinel

    assert _kernel_values(_WithPairwise(), X, Y) is sentinel
    # the kernels' pairwise gives the transformer's values, bit for bit
    kernel = BhattacharyyaKernel(sigma_p=0.05, sigma_n=0.3, cache=False)
    expected = kernel.fit(Y).transform(X)
    np.testing.assert_array_equal(
        _kernel_values(BhattacharyyaKernel(sigma_p=0.05, sigma_n=0.3, cache=False), X, Y), expected
    )


@pytest.mark.parametrize(
    "params, name",
    [
        ({"C": 0.0}, "'C' parameter"),
        ({"C": np.inf}, "'C' parameter"),
        ({"max_iter": 0}, "'max_iter' parameter"),
        ({"n_restarts": -1}, "'n_restarts' parameter"),
        ({"kernel": "rbf"}, "'kernel' parameter"),
        ({"class_weight": "even"}, "'class_weight' parameter"),
        ({"C_bounds": (1.0, 0.1)}, "C_bounds must be a pair"),
    ],
)
def test_learned_klr_parameters_checked_at_fit(params, name):
    X = _sets(5, n=6)
    y = np.array([0, 1] * 3)
    with pytest.raises(ValueError, match=name):
        LearnedKernelLogisticRegression(**params).fit(X, y)


def test_tune_and_transformer_parameters_checked():
    X = _sets(6, n=6)
    y = np.array([0, 1] * 3)
    with pytest.raises(TypeError, match="'kernel' parameter"):
        tune_kernel_hyperparameters("rbf", X, y)
    with pytest.raises(ValueError, match="'C' parameter"):
        tune_kernel_hyperparameters(BhattacharyyaGPKernel(), X, y, C=-1.0)
    with pytest.raises(ValueError, match="C_bounds must be a pair"):
        tune_kernel_hyperparameters(BhattacharyyaGPKernel(), X, y, C_bounds=(0.0, 1.0))
    with pytest.raises(TypeError, match="'kernel' parameter"):
        GPKernelTransformer(BhattacharyyaKernel()).fit(X)
