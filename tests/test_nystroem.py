"""ContactNystroem: low-rank features reproducing contact-set kernels."""

import itertools
import pickle

import numpy as np
import pytest
from sklearn import config_context
from sklearn.base import BaseEstimator, clone
from sklearn.linear_model import LogisticRegression
from sklearn.model_selection import GridSearchCV
from sklearn.pipeline import make_pipeline

from skcontact import ContactSets
from skcontact.kernel_approximation import ContactNystroem
from skcontact.kernels import BhattacharyyaKernel, NormalizedExpectedLikelihoodKernel


def _sets(n, seed=0, d=6):
    rng = np.random.default_rng(seed)
    labels = rng.integers(0, 2, size=n)
    sets = []
    for c in labels:
        k = int(rng.integers(1, 7))
        centre = np.r_[0.03 * c, 0.0, 0.0, 0.0, 0.0, 1.0 - 0.5 * c][:d]
        sets.append(centre + rng.normal(scale=0.02, size=(k, d)))
    return ContactSets.from_list(sets, n_features=d), labels


KERNELS = [
    BhattacharyyaKernel(sigma_p=0.02, sigma_n=0.3),
    NormalizedExpectedLikelihoodKernel(sigma_p=0.02, sigma_n=0.3),
]


@pytest.mark.parametrize("kernel", KERNELS, ids=["bhattacharyya", "nel"])
def test_all_landmarks_reproduce_the_exact_gram(kernel):
    X, _ = _sets(70, seed=1)
    K = clone(kernel).fit_transform(X)
    F = ContactNystroem(kernel, n_components=70, random_state=0).fit_transform(X)
    assert F.shape == (70, 70)
    np.testing.assert_allclose(F @ F.T, K, atol=1e-8, rtol=0)


@pytest.mark.parametrize("kernel", KERNELS, ids=["bhattacharyya", "nel"])
def test_error_decreases_with_more_landmarks(kernel):
    X, _ = _sets(80, seed=2)
    K = clone(kernel).fit_transform(X)
    traces, maxes = [], []
    for m in (2, 5, 10, 20, 40, 80):
        F = ContactNystroem(kernel, n_components=m, random_state=3).fit_transform(X)
        R = K - F @ F.T
        traces.append(np.trace(R))
        maxes.append(np.abs(R).max())
        # The residual is a Gram matrix of projection residuals: positive semi-definite.
        assert np.linalg.eigvalsh(R).min() > -1e-8
    # Same random_state: nested landmark sets, so the residual shrinks monotonically.
    assert all(a >= b - 1e-9 for a, b in itertools.pairwise(traces))
    assert traces[0] > 1.0 and traces[-1] < 1e-8 and maxes[-1] < 1e-8


def test_features_match_pseudo_inverse_formula_on_new_sets():
    # Independent reference: K_xL pinv(K_LL) K_Ly with NumPy's SVD-based pinv.
    X, _ = _sets(60, seed=4)
    Y, _ = _sets(15, seed=5)
    kernel = BhattacharyyaKernel(sigma_p=0.02, sigma_n=0.3)
    ny = ContactNystroem(kernel, n_components=12, random_state=1).fit(X)
    L = X[ny.component_indices_]
    exact = clone(kernel).fit(L)
    K_xl, K_yl = exact.transform(X), exact.transform(Y)
    K_ll = exact.transform(L)
    approx = K_yl @ np.linalg.pinv(K_ll, rcond=1e-12, hermitian=True) @ K_xl.T
    np.testing.assert_allclose(ny.transform(Y) @ ny.transform(X).T, approx, atol=1e-9)
    assert len(set(ny.component_indices_.tolist())) == 12


def test_duplicate_landmarks_are_handled_by_the_cutoff():
    # Identical sets make K_mm singular; the pseudo-inverse square root keeps F finite and
    # F F^T still equals the exact Gram.
    rng = np.random.default_rng(6)
    base = [rng.normal(scale=0.02, size=(3, 6)) for _ in range(5)]
    X = ContactSets.from_list(base * 4)
    kernel = BhattacharyyaKernel(sigma_p=0.02, sigma_n=0.3)
    F = ContactNystroem(kernel, n_components=20, random_state=0).fit_transform(X)
    assert np.all(np.isfinite(F))
    np.testing.assert_allclose(F @ F.T, kernel.fit_transform(X), atol=1e-8)


def test_reproducible_and_random_state_matters():
    X, _ = _sets(50, seed=7)
    a = ContactNystroem(n_components=10, random_state=0).fit(X)
    b = ContactNystroem(n_components=10, random_state=0).fit(X)
    c = ContactNystroem(n_components=10, random_state=1).fit(X)
    np.testing.assert_array_equal(a.transform(X), b.transform(X))
    assert not np.array_equal(a.component_indices_, c.component_indices_)


def test_pipeline_grid_search_reaches_kernel_parameters():
    X, y = _sets(90, seed=8)
    pipe = make_pipeline(ContactNystroem(n_components=30, random_state=0), LogisticRegression())
    assert "contactnystroem__kernel__sigma_p" in pipe.get_params()
    search = GridSearchCV(pipe, {"contactnystroem__kernel__sigma_p": [0.005, 0.03]}, cv=3)
    search.fit(X, y)
    assert search.best_params_["contactnystroem__kernel__sigma_p"] in (0.005, 0.03)
    fitted = search.best_estimator_[0]
    assert fitted.kernel_.sigma_p == search.best_params_["contactnystroem__kernel__sigma_p"]
    assert search.score(X, y) > 0.9


def test_transform_in_blocks_equals_one_block():
    from sklearn import config_context

    X, _ = _sets(70, seed=9)
    ny = ContactNystroem(n_components=20, random_state=0).fit(X)
    ref = ny.transform(X)
    with config_context(working_memory=0.001):
        np.testing.assert_array_equal(ny.transform(X), ref)


def test_too_many_components_warns_and_clamps():
    X, _ = _sets(8, seed=10)
    with pytest.warns(UserWarning, match="n_components=20"):
        ny = ContactNystroem(n_components=20).fit(X)
    assert ny.n_components_ == 8 and ny.transform(X).shape == (8, 8)


@pytest.mark.parametrize("m", [0, -3, 2.5, True, "ten"])
def test_invalid_n_components(m):
    with pytest.raises(ValueError, match="n_components"):
        ContactNystroem(n_components=m).fit(_sets(5)[0])


def test_invalid_kernel_and_input():
    X, _ = _sets(6)
    with pytest.raises(TypeError, match="kernel"):
        ContactNystroem(kernel="rbf").fit(X)
    ny = ContactNystroem(n_components=3).fit(X)
    with pytest.raises(ValueError):
        ny.transform(_sets(3, d=3)[0])
    with pytest.raises(ValueError, match="sample 1"):
        ny.transform([np.zeros((2, 6)), np.full((2, 6), np.nan)])
    assert ny.transform(ContactSets.from_list([], n_features=6)).shape == (0, 3)


def test_feature_names_pickle_and_empty_sets():
    X, _ = _sets(12)
    X = ContactSets.concatenate([X, ContactSets.from_list([np.empty((0, 6))])])
    ny = ContactNystroem(n_components=13, random_state=0).fit(X)
    names = ny.get_feature_names_out()
    assert names[0] == "contactnystroem0" and len(names) == 13
    F = ny.transform(X)
    assert np.all(np.isfinite(F))
    restored = pickle.loads(pickle.dumps(ny))
    np.testing.assert_array_equal(restored.transform(X), F)
    assert not ny.components_.is_view


class _NaNAfterFit(BaseEstimator):
    """Kernel whose test rows are NaN for the sample with a huge first coordinate."""

    def fit(self, X, y=None):
        self.n_ = len(X)
        return self

    def transform(self, X):
        K = np.ones((len(X), self.n_))
        K[[x[0, 0] > 1e6 for x in X]] = np.nan
        return K


def test_non_finite_kernel_rows_name_the_sample():
    X, _ = _sets(6)
    ny = ContactNystroem(_NaNAfterFit(), n_components=3, random_state=0).fit(X)
    bad = [x.copy() for x in _sets(5)[0]]
    bad[4][0, 0] = 1e9
    with pytest.raises(ValueError, match="non-finite value for sample 4"):
        ny.transform(bad)
    with config_context(working_memory=0.0001):  # row blocks: the global index is named
        with pytest.raises(ValueError, match="non-finite value for sample 4"):
            ny.transform(bad)
