"""The lean inner-fold fits give bitwise the scores of the regular fits, and their errors.

Every comparison is against the regular path of the same search (``_LEAN_FITS`` off), which
clones and fits the later steps with scikit-learn, and the scaler statistics against
``StandardScaler`` itself.
"""

import warnings

import numpy as np
import pytest
from _contact_problems import BAG_WORDS, two_class_contact_sets
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from sklearn.exceptions import ConvergenceWarning, FitFailedWarning
from sklearn.model_selection import ParameterGrid, StratifiedKFold
from sklearn.pipeline import make_pipeline
from sklearn.preprocessing import StandardScaler

from skcontact import (
    BagOfContacts,
    BhattacharyyaKernel,
    ExpChi2Kernel,
    KernelLogisticRegression,
)
from skcontact.model_selection import _lean_fits, _search

WORDS = BAG_WORDS
SIGMAS = {"sigma_p": [0.005, 0.02], "sigma_n": [0.1, 0.5]}


def _grid(step, extra=None):
    return {**{f"{step}__{k}": v for k, v in SIGMAS.items()}, **(extra or {})}


PIPELINES = {
    "bhattacharyya": lambda: (
        make_pipeline(BhattacharyyaKernel(), KernelLogisticRegression()),
        _grid("bhattacharyyakernel", {"kernellogisticregression__C": [0.1, 10.0]}),
    ),
    "expchi2": lambda: (
        make_pipeline(
            BagOfContacts(dictionary=WORDS), ExpChi2Kernel(gamma=2.0), KernelLogisticRegression()
        ),
        _grid("bagofcontacts"),
    ),
    "bof_scaled": lambda: (
        make_pipeline(
            BagOfContacts(dictionary=WORDS, bias=True),
            StandardScaler(),
            KernelLogisticRegression(kernel="linear"),
        ),
        _grid("bagofcontacts", {"kernellogisticregression__C": [0.3, 3.0]}),
    ),
    "bof_linear": lambda: (
        make_pipeline(BagOfContacts(dictionary=WORDS), KernelLogisticRegression(kernel="linear")),
        _grid("bagofcontacts"),
    ),
}


def _scores(estimator, X, y, grid, monkeypatch, lean, **kwargs):
    """The search's scores with or without the lean fits, and whether they were used."""
    monkeypatch.setattr(_lean_fits, "_LEAN_FITS", lean)
    used = []

    def spy(*args):
        fits = _lean_fits.lean_fold_fits(*args)
        used.append(fits is not None)
        return fits

    monkeypatch.setattr(_search, "lean_fold_fits", spy)
    folds = list(StratifiedKFold(3).split(np.zeros((len(y), 1)), y))
    out = _search._shared_first_step_scores(
        estimator, X, y, list(ParameterGrid(grid)), folds, **kwargs
    )
    return out, used == [True]


def _three_classes(n=45, seed=1):
    X, _ = two_class_contact_sets(n, seed)
    return X, np.arange(n) % 3


@pytest.mark.parametrize("name", sorted(PIPELINES))
@pytest.mark.parametrize("problem", ["binary", "multiclass"])
def test_lean_scores_equal_regular_fits(name, problem, monkeypatch):
    X, y = two_class_contact_sets(42, 3) if problem == "binary" else _three_classes()
    estimator, grid = PIPELINES[name]()
    lean, used = _scores(estimator, X, y, grid, monkeypatch, True)
    regular, used_without = _scores(estimator, X, y, grid, monkeypatch, False)
    assert used and not used_without
    np.testing.assert_array_equal(lean.scores, regular.scores)
    assert np.isfinite(lean.scores).all()
    assert lean.fit_errors == regular.fit_errors


@pytest.mark.parametrize(
    "rest",
    [
        KernelLogisticRegression(class_weight="balanced"),
        KernelLogisticRegression(warm_start=True),
        make_pipeline(StandardScaler(with_mean=False), KernelLogisticRegression(kernel="linear")),
    ],
    ids=["class_weight", "warm_start", "scaler_without_mean"],
)
def test_steps_it_cannot_reproduce_take_the_regular_path(rest):
    kind = "rowwise" if hasattr(rest, "steps") else "pairwise"
    y = np.array([0, 1, 0, 1])
    folds = [(np.arange(2), np.arange(2, 4))]
    assert _lean_fits.lean_fold_fits(rest, kind, [{}], {0: np.eye(4)}, y, folds) is None


def test_string_labels_and_invalid_parameters_take_the_regular_path():
    klr = KernelLogisticRegression()
    Z, folds = {0: np.eye(4)}, [(np.arange(2), np.arange(2, 4))]
    labels = np.array(list("abab"))
    assert _lean_fits.lean_fold_fits(klr, "pairwise", [{}], Z, labels, folds) is None
    y = np.arange(4) % 2
    assert _lean_fits.lean_fold_fits(klr, "pairwise", [{"C": -1.0}], Z, y, folds) is None


def test_a_fold_with_one_class_fails_like_the_regular_fit(monkeypatch):
    X, y = two_class_contact_sets(12, 0)
    y = np.r_[np.zeros(8, int), np.ones(4, int)]
    # The first fold trains on class 0 only.
    folds = [(np.arange(6), np.arange(6, 12)), (np.arange(3, 12), np.arange(3))]
    estimator, grid = PIPELINES["bhattacharyya"]()
    out = {}
    for lean in (True, False):
        monkeypatch.setattr(_lean_fits, "_LEAN_FITS", lean)
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            out[lean] = _search._shared_first_step_scores(
                estimator, X, y, list(ParameterGrid(grid)), folds
            )
        failed = sum(issubclass(w.category, FitFailedWarning) for w in caught)
        assert failed == len(out[lean].scores)  # one per candidate: its first fold
    np.testing.assert_array_equal(out[True].scores, out[False].scores)
    assert np.isnan(out[True].scores[:, 0]).all() and np.isfinite(out[True].scores[:, 1]).all()
    # GridSearchCV's rule: the error score, and the fit's traceback for the caller.
    numeric = {}
    for lean in (True, False):
        monkeypatch.setattr(_lean_fits, "_LEAN_FITS", lean)
        numeric[lean] = _search._shared_first_step_scores(
            estimator, X, y, list(ParameterGrid(grid)), folds, error_score=-1.0
        )
        assert all("2 classes" in row[0] and row[1] is None for row in numeric[lean].fit_errors)
    np.testing.assert_array_equal(numeric[True].scores, numeric[False].scores)
    with pytest.raises(ValueError, match="at least 2 classes"):
        _search._shared_first_step_scores(
            estimator, X, y, list(ParameterGrid(grid)), folds, error_score="raise"
        )


def test_overflowing_linear_kernel_raises_the_regular_error():
    klr = KernelLogisticRegression(kernel="linear")
    F = np.ones((6, 2))
    F[:, 0] = [1.0, 2.0, 3.0, 4.0, 0.0, 1e308]  # the last test row's kernel values overflow
    train, test = np.arange(4), np.arange(4, 6)
    folds = [(train, test), (np.arange(6), test)]
    fits = _lean_fits.lean_fold_fits(klr, "rowwise", [{}], {0: F}, np.arange(6) % 2, folds)
    fitted = fits.fit(0, 0)
    with pytest.raises(ValueError, match="non-finite value for sample 1"):
        fits.score(fitted, 0, 0)
    regular = KernelLogisticRegression(kernel="linear").fit(F[train], np.arange(4) % 2)
    with pytest.raises(ValueError, match="non-finite value for sample 1"):
        regular.predict(F[test])
    # ... and a training row that overflows fails the fit, as the regular fit does.
    with pytest.raises(ValueError, match="non-finite value"):
        fits.fit(0, 1)


finite_columns = st.floats(-1e6, 1e6, allow_nan=False, allow_infinity=False)


@settings(max_examples=60, deadline=None)
@given(
    X=arrays(np.float64, st.tuples(st.integers(1, 30), st.integers(1, 5)), elements=finite_columns),
    constant=st.booleans(),
    offset=st.sampled_from([0.0, 1.0, 1e8]),
)
def test_scaler_statistics_are_standard_scalers_bit_for_bit(X, constant, offset):
    X = X + offset
    if constant:
        X[:, 0] = X[0, 0]  # a constant column gets scale 1
    scaler = StandardScaler().fit(X)
    mean, scale = _lean_fits._standard_scaler_stats(X)
    np.testing.assert_array_equal(mean, scaler.mean_)
    np.testing.assert_array_equal(scale, scaler.scale_)
    np.testing.assert_array_equal((X - mean) / scale, scaler.transform(X))


def _regular_fold_fit(klr, G, y, train, test):
    model = KernelLogisticRegression(**klr.get_params())
    model.fit(G[np.ix_(train, train)], y[train])
    return float(np.average(model.predict(G[np.ix_(test, train)]) == y[test]))


def _random_gram(n, seed, *, indefinite=False):
    rng = np.random.default_rng(seed)
    A = rng.normal(size=(n, 3))
    G = np.exp(-0.5 * ((A[:, None] - A[None]) ** 2).sum(-1))
    if indefinite:
        G -= 0.8 * np.eye(n)  # negative eigenvalues
    return G


@pytest.mark.parametrize(
    "klr, indefinite, warning",
    [
        (KernelLogisticRegression(C=10.0), False, None),
        (KernelLogisticRegression(C=10.0), True, UserWarning),  # shifted Gram
        (KernelLogisticRegression(C=1e4, max_iter=1), False, ConvergenceWarning),
        (KernelLogisticRegression(C=3.0, fit_intercept=False, tol=1e-3), False, None),
    ],
    ids=["plain", "indefinite", "max_iter", "no_intercept"],
)
def test_compiled_fold_fits_equal_klr_fits(klr, indefinite, warning):
    n = 40
    G = _random_gram(n, 2, indefinite=indefinite)
    y = (np.arange(n) * 7 % 5 < 2).astype(int)
    folds = list(StratifiedKFold(4).split(np.zeros((n, 1)), y))
    fits = _lean_fits.lean_fold_fits(klr, "pairwise", [{}], {0: G}, y, folds)
    for f, (train, test) in enumerate(folds):
        with warnings.catch_warnings(record=True) as lean_warnings:
            warnings.simplefilter("always")
            fitted = fits.fit(0, f)
        with warnings.catch_warnings(record=True) as regular_warnings:
            warnings.simplefilter("always")
            expected = _regular_fold_fit(klr, G, y, train, test)
        assert fits.score(fitted, 0, f) == expected
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            model = KernelLogisticRegression(**klr.get_params())
            model.fit(G[np.ix_(train, train)], y[train])
        np.testing.assert_array_equal(fitted[1], model.dual_coef_)
        np.testing.assert_array_equal(fitted[2], model.intercept_)
        categories = [w.category for w in lean_warnings]
        assert categories == [w.category for w in regular_warnings]
        if warning is not None:
            assert warning in categories


def test_an_asymmetric_gram_is_refused_like_fit():
    G = _random_gram(12, 0)
    G[0, 1] += 0.5
    y = np.arange(12) % 2
    folds = [(np.arange(8), np.arange(8, 12))]
    fits = _lean_fits.lean_fold_fits(KernelLogisticRegression(), "pairwise", [{}], {0: G}, y, folds)
    with pytest.raises(ValueError, match="must be symmetric"):
        fits.fit(0, 0)
    with pytest.raises(ValueError, match="must be symmetric"):
        KernelLogisticRegression(kernel="precomputed").fit(G[:8, :8], y[:8])
