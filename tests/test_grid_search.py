"""ContactGridSearchCV gives GridSearchCV's results (scikit-learn's search is the reference)."""

import pickle
import warnings

import numpy as np
import pytest
from _contact_problems import BAG_WORDS
from _contact_problems import two_class_contact_sets as _problem
from sklearn.base import clone
from sklearn.exceptions import FitFailedWarning
from sklearn.linear_model import LogisticRegression
from sklearn.model_selection import GridSearchCV, GroupKFold, StratifiedKFold
from sklearn.model_selection._search import BaseSearchCV
from sklearn.pipeline import make_pipeline
from sklearn.preprocessing import StandardScaler

from skcontact.kernels import (
    BagOfContacts,
    BhattacharyyaKernel,
    ExpChi2Kernel,
    clear_cache,
)
from skcontact.linear_model import KernelLogisticRegression
from skcontact.model_selection import ContactGridSearchCV, _search

TIME_KEYS = {"mean_fit_time", "std_fit_time", "mean_score_time", "std_score_time"}
WORDS = BAG_WORDS


@pytest.fixture(autouse=True)
def _threads_at_any_size(monkeypatch):
    # The tiny test problems would otherwise be fitted serially (see the next test).
    monkeypatch.setattr(_search, "_THREADED_FIT_MIN_SAMPLES", 0)


def test_small_folds_are_fitted_serially_even_with_n_jobs(monkeypatch):
    monkeypatch.setattr(_search, "_THREADED_FIT_MIN_SAMPLES", 1000)

    def no_threads(*args, **kwargs):
        raise AssertionError("small folds must not be dispatched to threads")

    monkeypatch.setattr(_search.joblib, "Parallel", no_threads)
    X, y = _problem()
    pipe = make_pipeline(BhattacharyyaKernel(), KernelLogisticRegression())
    grid = _iso("bhattacharyyakernel")
    ours = ContactGridSearchCV(pipe, grid, cv=3, n_jobs=2).fit(X, y)
    reference = GridSearchCV(pipe, grid, cv=3).fit(X, y)
    np.testing.assert_array_equal(
        ours.cv_results_["mean_test_score"], reference.cv_results_["mean_test_score"]
    )


def _iso(prefix):
    return {f"{prefix}__sigma_p": [0.005, 0.02, 0.05], f"{prefix}__sigma_n": [0.1, 0.5]}


CASES = {
    "bhattacharyya_klr_C": (
        lambda: make_pipeline(BhattacharyyaKernel(), KernelLogisticRegression()),
        {**_iso("bhattacharyyakernel"), "kernellogisticregression__C": [1.0, 10.0]},
    ),
    "bof_expchi2_klr": (
        lambda: make_pipeline(
            BagOfContacts(dictionary=WORDS), ExpChi2Kernel(gamma=2.0), KernelLogisticRegression()
        ),
        _iso("bagofcontacts"),
    ),
    "bof_scaler_logreg": (
        lambda: make_pipeline(
            BagOfContacts(dictionary=WORDS, bias=True),
            StandardScaler(),
            LogisticRegression(max_iter=500),
        ),
        {**_iso("bagofcontacts"), "logisticregression__C": [0.1, 1.0]},
    ),
}


def _assert_same_results(ours, ref):
    """cv_results_ equal (times excepted: they are measured), and the same selection."""
    assert set(ours.cv_results_) == set(ref.cv_results_)
    for key, expected in ref.cv_results_.items():
        got = ours.cv_results_[key]
        if key in TIME_KEYS:
            assert np.shape(got) == np.shape(expected)
            assert np.all(np.isfinite(got)) and np.all(np.asarray(got) >= 0)
        elif key == "params":
            assert got == expected
        elif isinstance(expected, np.ma.MaskedArray):
            assert isinstance(got, np.ma.MaskedArray)
            np.testing.assert_array_equal(got.mask, expected.mask)
            assert list(got.data) == list(expected.data), key
        else:
            assert np.asarray(got).dtype == np.asarray(expected).dtype, key
            np.testing.assert_array_equal(got, expected, err_msg=key)
    for attr in ("best_index_", "best_params_", "n_splits_", "multimetric_"):
        assert getattr(ours, attr) == getattr(ref, attr), attr
    if hasattr(ref, "best_score_"):
        assert ours.best_score_ == ref.best_score_


def _lean_fit(search, X, y, monkeypatch, **params):
    """Fit ``search`` and fail if it fell back to GridSearchCV's own fit."""
    with monkeypatch.context() as m:

        def no_fallback(*args, **kwargs):
            raise AssertionError("ContactGridSearchCV fell back to GridSearchCV.fit")

        m.setattr(BaseSearchCV, "fit", no_fallback)
        return search.fit(X, y, **params)


@pytest.mark.parametrize("n_jobs", [None, 2])
@pytest.mark.parametrize("name", sorted(CASES))
def test_results_equal_gridsearchcv(name, n_jobs, monkeypatch):
    make, grid = CASES[name]
    X, y = _problem()
    cv = StratifiedKFold(4)
    ref = GridSearchCV(make(), grid, cv=cv).fit(X, y)
    clear_cache()
    ours = _lean_fit(ContactGridSearchCV(make(), grid, cv=cv, n_jobs=n_jobs), X, y, monkeypatch)
    _assert_same_results(ours, ref)
    X_new, _ = _problem(n=10, seed=3)
    np.testing.assert_array_equal(
        ours.best_estimator_.predict_proba(X_new), ref.best_estimator_.predict_proba(X_new)
    )
    np.testing.assert_array_equal(ours.predict(X_new), ref.predict(X_new))
    np.testing.assert_array_equal(ours.classes_, ref.classes_)
    assert ours.refit_time_ >= 0
    assert ours.scorer_.__class__ is ref.scorer_.__class__


def test_accuracy_scoring_groups_and_list_labels(monkeypatch):
    make, grid = CASES["bhattacharyya_klr_C"]
    X, y = _problem(n=40)
    labels = ["no" if v == 0 else "yes" for v in y]
    groups = np.arange(40) // 2
    cv = GroupKFold(3)
    ref = GridSearchCV(make(), grid, cv=cv, scoring="accuracy").fit(X, labels, groups=groups)
    ours = ContactGridSearchCV(make(), grid, cv=cv, scoring="accuracy", n_jobs=2)
    _lean_fit(ours, X, labels, monkeypatch, groups=groups)
    _assert_same_results(ours, ref)
    assert list(ours.classes_) == ["no", "yes"]


@pytest.mark.parametrize("refit", [False, "score"])
def test_refit_false_and_str(refit, monkeypatch):
    make, grid = CASES["bhattacharyya_klr_C"]
    X, y = _problem(n=40)
    ref = GridSearchCV(make(), grid, cv=3, refit=refit).fit(X, y)
    ours = _lean_fit(ContactGridSearchCV(make(), grid, cv=3, refit=refit), X, y, monkeypatch)
    _assert_same_results(ours, ref)
    assert hasattr(ours, "best_estimator_") == hasattr(ref, "best_estimator_")
    if refit is False:
        with pytest.raises(AttributeError):
            ours.predict(X)


def test_callable_refit(monkeypatch):
    make, grid = CASES["bhattacharyya_klr_C"]
    X, y = _problem(n=40)

    def last(results):
        return len(results["params"]) - 1

    ref = GridSearchCV(make(), grid, cv=3, refit=last).fit(X, y)
    ours = _lean_fit(ContactGridSearchCV(make(), grid, cv=3, refit=last), X, y, monkeypatch)
    _assert_same_results(ours, ref)
    assert not hasattr(ours, "best_score_")


def _failing_grid():
    # C <= 0 is rejected by KernelLogisticRegression.fit: those candidates fail on every fold.
    return {
        "bhattacharyyakernel__sigma_p": [0.01, 0.03],
        "kernellogisticregression__C": [1.0, -1.0],
    }


def test_failing_setting_with_nan_error_score(monkeypatch):
    X, y = _problem(n=40)
    make = CASES["bhattacharyya_klr_C"][0]
    with pytest.warns(FitFailedWarning, match="6 fits failed out of a total of 12"):
        ref = GridSearchCV(make(), _failing_grid(), cv=3).fit(X, y)
    for n_jobs in (None, 2):
        search = ContactGridSearchCV(make(), _failing_grid(), cv=3, n_jobs=n_jobs)
        with pytest.warns(FitFailedWarning, match="6 fits failed out of a total of 12"):
            _lean_fit(search, X, y, monkeypatch)
        assert np.isnan(search.cv_results_["mean_test_score"][[1, 3]]).all()
        _assert_same_results(search, ref)


def test_numeric_error_score(monkeypatch):
    X, y = _problem(n=40)
    make = CASES["bhattacharyya_klr_C"][0]
    with pytest.warns(FitFailedWarning):
        ref = GridSearchCV(make(), _failing_grid(), cv=3, error_score=-1.0).fit(X, y)
    search = ContactGridSearchCV(make(), _failing_grid(), cv=3, error_score=-1.0)
    with pytest.warns(FitFailedWarning):
        _lean_fit(search, X, y, monkeypatch)
    assert (search.cv_results_["mean_test_score"][[1, 3]] == -1.0).all()
    _assert_same_results(search, ref)


@pytest.mark.parametrize("n_jobs", [None, 2])
def test_failing_setting_with_raise(n_jobs, monkeypatch):
    X, y = _problem(n=40)
    make = CASES["bhattacharyya_klr_C"][0]
    with pytest.raises(ValueError, match="C") as ref_err:
        GridSearchCV(make(), _failing_grid(), cv=3, error_score="raise").fit(X, y)
    search = ContactGridSearchCV(make(), _failing_grid(), cv=3, error_score="raise", n_jobs=n_jobs)
    with pytest.raises(ValueError, match="C") as err:
        _lean_fit(search, X, y, monkeypatch)
    assert type(err.value) is type(ref_err.value)
    assert str(err.value) == str(ref_err.value)


def test_all_fits_failing_is_gridsearchcv_error(monkeypatch):
    X, y = _problem(n=40)
    make = CASES["bhattacharyya_klr_C"][0]
    grid = {"kernellogisticregression__C": [-1.0, -2.0]}
    with pytest.raises(ValueError, match="All the 6 fits failed"):
        _lean_fit(ContactGridSearchCV(make(), grid, cv=3), X, y, monkeypatch)


def _count_fallbacks(monkeypatch):
    calls = []
    original = BaseSearchCV.fit

    def spy(self, *args, **kwargs):
        calls.append(type(self).__name__)
        return original(self, *args, **kwargs)

    monkeypatch.setattr(BaseSearchCV, "fit", spy)
    return calls


@pytest.mark.parametrize(
    "variant", ["not_a_pipeline", "other_scoring", "train_scores", "fit_params", "bad_kernel"]
)
def test_non_applicable_falls_back_to_gridsearchcv(variant, monkeypatch):
    X, y = _problem(n=40)
    make, grid = CASES["bhattacharyya_klr_C"]
    kwargs, params = {}, {}
    if variant == "not_a_pipeline":
        make = lambda: KernelLogisticRegression(kernel=BhattacharyyaKernel())  # noqa: E731
        grid = {"C": [1.0, 10.0], "kernel__sigma_p": [0.01, 0.03]}
    elif variant == "other_scoring":
        kwargs = {"scoring": "roc_auc"}
    elif variant == "train_scores":
        kwargs = {"return_train_score": True}
    elif variant == "fit_params":
        make = lambda: make_pipeline(  # noqa: E731
            BagOfContacts(dictionary=WORDS), StandardScaler(), LogisticRegression()
        )
        grid = {"logisticregression__C": [0.1, 1.0]}
        params = {"logisticregression__sample_weight": np.linspace(0.5, 1.5, 40)}
    else:  # a first-step setting that fails (sigma_p must be positive): GridSearchCV handles it
        grid = {"bhattacharyyakernel__sigma_p": [0.02, -1.0]}
    ref = GridSearchCV(make(), grid, cv=3, **kwargs)
    ours = ContactGridSearchCV(make(), grid, cv=3, n_jobs=2, **kwargs)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # bad_kernel: FitFailedWarning and non-finite scores
        ref.fit(X, y, **params)
        calls = _count_fallbacks(monkeypatch)
        ours.fit(X, y, **params)
    assert calls == ["ContactGridSearchCV"]
    _assert_same_results(ours, ref)


def test_clone_get_params_and_pickle(monkeypatch):
    make, grid = CASES["bhattacharyya_klr_C"]
    search = ContactGridSearchCV(make(), grid, cv=3, n_jobs=2)
    ref_params = GridSearchCV(make(), grid).get_params(deep=False)
    assert set(search.get_params(deep=False)) == set(ref_params)
    twin = clone(search)
    assert twin.get_params(deep=False).keys() == search.get_params(deep=False).keys()
    assert twin.param_grid == grid and twin.n_jobs == 2
    X, y = _problem(n=40)
    _lean_fit(search, X, y, monkeypatch)
    restored = pickle.loads(pickle.dumps(search))
    np.testing.assert_array_equal(restored.predict_proba(X), search.predict_proba(X))
    assert restored.best_params_ == search.best_params_


def test_invalid_parameter_is_rejected_at_fit():
    make, grid = CASES["bhattacharyya_klr_C"]
    X, y = _problem(n=20)
    with pytest.raises(ValueError, match="error_score"):
        ContactGridSearchCV(make(), grid, error_score="ignore").fit(X, y)


def test_shortcut_scores_match_a_hand_loop():
    """The per-fold scores are those of fitting the pipeline on each fold by hand."""
    make = CASES["bhattacharyya_klr_C"][0]
    X, y = _problem(n=30)
    folds = list(StratifiedKFold(3).split(np.zeros(30), y))
    candidates = [{"bhattacharyyakernel__sigma_p": 0.02, "kernellogisticregression__C": 3.0}]
    scores = _search._shared_first_step_scores(make(), X, y, candidates, folds, error_score=np.nan)
    for f, (tr, te) in enumerate(folds):
        model = make().set_params(**candidates[0]).fit(X[tr], y[tr])
        assert scores.scores[0, f] == np.mean(model.predict(X[te]) == y[te])
        assert scores.fit_errors[0][f] is None
