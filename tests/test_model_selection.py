"""Tests for skcontact.model_selection.contact_learning_curve (the paper's protocol)."""

import json
import sys
import threading
from typing import ClassVar

import numpy as np
import pytest
from _contact_problems import BAG_WORDS
from _contact_problems import two_class_contact_sets as _contact_problem
from hypothesis import given, settings
from hypothesis import strategies as st
from sklearn.base import BaseEstimator, ClassifierMixin, TransformerMixin, clone
from sklearn.dummy import DummyClassifier
from sklearn.linear_model import LogisticRegression
from sklearn.model_selection import (
    GridSearchCV,
    GroupKFold,
    ParameterGrid,
    StratifiedGroupKFold,
    StratifiedKFold,
)
from sklearn.pipeline import make_pipeline

from skcontact._contact_sets import ContactSets, check_contact_sets
from skcontact._estimator import ContactTags
from skcontact.model_selection import (
    LearningCurveResult,
    _learning_curve,
    _search,
    contact_learning_curve,
)

MAX_SEED = 2**31 - 1


def _toy(n=40, seed=0, shift=0.8):
    rng = np.random.RandomState(seed)
    y = np.repeat([0, 1], n // 2)
    X = rng.normal(size=(n, 2)) + shift * np.where(y[:, None] == 1, 1.0, -1.0)
    return X, y


# ------------------------------------------------------------------ independent slow reference
def _reference_curve(X, y, sizes, n_resamples, n_folds, grid, inner_cv, seed, fix_above=None):
    """Hand-written loop of the documented protocol (plain loops, no GridSearchCV)."""
    rng = np.random.RandomState(seed)
    cv_seed = rng.randint(MAX_SEED)
    splits = list(StratifiedKFold(n_folds, shuffle=True, random_state=cv_seed).split(X, y))
    seeds = rng.randint(MAX_SEED, size=(len(splits), len(sizes), n_resamples))
    candidates = list(ParameterGrid(grid))
    hits = np.zeros((len(sizes), len(y)))
    chosen = {}  # (size, fold, resample) -> candidate index
    for j, s in enumerate(sizes):
        searched = fix_above is None or s <= fix_above
        for k, (pool, test) in enumerate(splits):
            for r in range(n_resamples):
                gen = np.random.default_rng(seeds[k, j, r])
                need = 2 if searched else 1
                while True:
                    idx = pool[gen.integers(0, len(pool), size=s)]
                    if min(np.sum(y[idx] == 0), np.sum(y[idx] == 1)) >= need:
                        break
                Xt, yt = X[idx], y[idx]
                if searched:
                    n_inner = min(inner_cv, np.sum(yt == 0), np.sum(yt == 1))
                    folds = list(StratifiedKFold(n_inner).split(Xt, yt))
                    means = []
                    for cand in candidates:
                        scores = []
                        for a, b in folds:
                            m = LogisticRegression(**cand).fit(Xt[a], yt[a])
                            scores.append(np.mean(m.predict(Xt[b]) == yt[b]))
                        means.append(np.mean(scores))
                    best = int(np.argmax(means))
                else:
                    s_ref = max(t for t in sizes if t <= fix_above)
                    votes = [chosen[s_ref, k, q] for q in range(n_resamples)]
                    best = max(range(len(candidates)), key=lambda c: (votes.count(c), -c))
                chosen[s, k, r] = best
                model = LogisticRegression(**candidates[best]).fit(Xt, yt)
                hits[j, test] += model.predict(X[test]) == y[test]
    per_sample = hits / n_resamples
    mean = per_sample.mean(axis=1)
    stderr = per_sample.std(axis=1, ddof=1) / np.sqrt(len(y))
    return per_sample, mean, stderr, chosen, candidates


@pytest.mark.slow
@pytest.mark.parametrize("fix_above", [None, 12])
def test_matches_hand_written_loop(fix_above):
    X, y = _toy()
    sizes, n_res, grid = [6, 12, 20], 3, {"C": [0.01, 1.0, 100.0]}
    res = contact_learning_curve(
        LogisticRegression(),
        X,
        y,
        train_sizes=sizes,
        n_resamples=n_res,
        cv=4,
        param_grid=grid,
        inner_cv=3,
        fix_params_above=fix_above,
        random_state=7,
        progress=False,
    )
    per_sample, mean, stderr, chosen, candidates = _reference_curve(
        X, y, sizes, n_res, 4, grid, 3, 7, fix_above
    )
    np.testing.assert_array_equal(res.per_sample_accuracy, per_sample)
    np.testing.assert_allclose(res.mean_accuracy, mean, rtol=1e-12)
    np.testing.assert_allclose(res.stderr_accuracy, stderr, rtol=1e-12)
    np.testing.assert_array_equal(res.test_counts, n_res)
    assert res.train_sizes.tolist() == sizes
    assert len(res.selected_params) == len(sizes) * 4 * n_res
    for rec in res.selected_params:
        assert rec["params"] == candidates[chosen[rec["size"], rec["fold"], rec["resample"]]]
        assert rec["searched"] == (fix_above is None or rec["size"] <= fix_above)
        assert (rec["inner_score"] is None) == (not rec["searched"])
    # The search is not trivial: more than one setting gets selected.
    assert len({rec["params"]["C"] for rec in res.selected_params}) > 1


@pytest.mark.slow
def test_fixed_params_use_per_fold_mode_at_reference_size():
    X, y = _toy(n=48, seed=3, shift=0.5)
    res = contact_learning_curve(
        LogisticRegression(),
        X,
        y,
        train_sizes=[8, 10, 30, 40],
        n_resamples=5,
        cv=3,
        param_grid={"C": [0.001, 0.1, 10.0]},
        inner_cv=2,
        fix_params_above=15,  # reference size is 10, the largest size <= 15
        random_state=1,
        progress=False,
    )
    recs = res.selected_params
    for fold in range(3):
        at_ref = [r["params"]["C"] for r in recs if r["size"] == 10 and r["fold"] == fold]
        counts = {c: at_ref.count(c) for c in [0.001, 0.1, 10.0]}
        top = max(counts.values())
        expected = next(c for c in [0.001, 0.1, 10.0] if counts[c] == top)  # grid order ties
        above = [r for r in recs if r["size"] > 15 and r["fold"] == fold]
        assert len(above) == 2 * 5
        assert all(r["params"] == {"C": expected} and not r["searched"] for r in above)
    assert all(r["searched"] for r in recs if r["size"] <= 15)


@pytest.mark.slow
def test_n_jobs_does_not_change_results():
    X, y = _toy(n=36, seed=2)
    kwargs = dict(
        train_sizes=[6, 15],
        n_resamples=4,
        cv=3,
        param_grid={"C": [0.01, 1.0]},
        inner_cv=3,
        fix_params_above=6,
        random_state=11,
        progress=False,
    )
    one = contact_learning_curve(LogisticRegression(), X, y, n_jobs=1, **kwargs)
    two = contact_learning_curve(LogisticRegression(), X, y, n_jobs=2, **kwargs)
    assert one.to_dict() == two.to_dict()
    other = contact_learning_curve(LogisticRegression(), X, y, **{**kwargs, "random_state": 12})
    assert other.to_dict() != one.to_dict()


# ------------------------------------------------------------------ drawing rules
class _Recorder(ClassifierMixin, BaseEstimator):
    """Predicts the majority class; records the training rows (column 0 holds the row index)."""

    log: ClassVar[list] = []
    lock = threading.Lock()

    def fit(self, X, y):
        X = np.asarray(X)
        with self.lock:
            self.log.append((X[:, 0].astype(int).copy(), np.asarray(y).copy()))
        self.classes_, counts = np.unique(y, return_counts=True)
        self.majority_ = self.classes_[np.argmax(counts)]
        return self

    def predict(self, X):
        return np.full(len(X), self.majority_)


def _indexed_data(n, n_minority, seed=0):
    rng = np.random.RandomState(seed)
    y = np.zeros(n, dtype=int)
    y[rng.choice(n, n_minority, replace=False)] = 1
    X = np.c_[np.arange(n), rng.normal(size=n)]
    return X, y


def test_every_drawn_set_has_all_classes_and_comes_from_the_pool():
    X, y = _indexed_data(60, 6)
    _Recorder.log = []
    cv = StratifiedKFold(3, shuffle=True, random_state=0)
    res = contact_learning_curve(
        _Recorder(), X, y, train_sizes=[4, 9], n_resamples=20, cv=cv, random_state=0
    )
    assert res.train_sizes.tolist() == [4, 9]
    splits = list(cv.split(X, y))
    final_fits = _Recorder.log
    assert len(final_fits) == 2 * 3 * 20
    for rows, labels in final_fits:
        assert set(np.unique(labels)) == {0, 1}
        np.testing.assert_array_equal(labels, y[rows])
        # every drawn set lies in exactly one fold's training pool (never touches its test set)
        assert any(np.isin(rows, tr).all() for tr, _ in splits)
        assert len(rows) in (4, 9)
    # drawn with replacement: some set repeats a sample
    assert any(len(np.unique(rows)) < len(rows) for rows, _ in final_fits)


class _RecordingLR(LogisticRegression):
    """LogisticRegression that logs (row indices, labels) of every fit; column 0 is the row."""

    log: ClassVar[list] = []

    def fit(self, X, y, sample_weight=None):
        X = np.asarray(X)
        _RecordingLR.log.append((X[:, 0].astype(int).copy(), np.asarray(y).copy()))
        return super().fit(X[:, 1:], y, sample_weight)

    def predict(self, X):
        return super().predict(np.asarray(X)[:, 1:])

    def score(self, X, y, sample_weight=None):
        return np.mean(self.predict(X) == y)


def test_searched_sets_have_each_class_twice_and_inner_folds_have_both_classes():
    X, y = _indexed_data(60, 8, seed=4)
    _RecordingLR.log = []
    res = contact_learning_curve(
        _RecordingLR(),
        X,
        y,
        train_sizes=[5],
        n_resamples=15,
        cv=3,
        param_grid={"C": [0.1, 1.0]},
        inner_cv=5,
        random_state=3,
        progress=False,
    )
    assert len(res.selected_params) == 3 * 15
    # every fit (inner folds and refits) saw both classes
    assert all(set(np.unique(labels)) == {0, 1} for _, labels in _RecordingLR.log)
    # refits are the 5-sample fits; each has both classes at least twice
    refits = [labels for rows, labels in _RecordingLR.log if len(rows) == 5]
    assert len(refits) == 3 * 15
    assert all(np.bincount(labels, minlength=2).min() >= 2 for labels in refits)


def test_inner_splitter_receives_original_rows_as_groups():
    seen = []

    class Spy(StratifiedGroupKFold):
        def split(self, X, y=None, groups=None):
            seen.append((np.asarray(X)[:, 0].astype(int), np.asarray(groups)))
            yield from super().split(X, y, groups)

    X, y = _indexed_data(40, 20, seed=1)
    contact_learning_curve(
        _RecordingLR(),
        X,
        y,
        train_sizes=[12],
        n_resamples=2,
        cv=2,
        param_grid={"C": [0.1, 1.0]},
        inner_cv=Spy(n_splits=2),
        random_state=0,
        progress=False,
    )
    assert seen
    for rows, groups in seen:
        np.testing.assert_array_equal(rows, groups)


def test_draw_cap_raises_clear_error(monkeypatch):
    monkeypatch.setattr(_learning_curve, "_MAX_DRAWS", 1)
    X, y = _indexed_data(400, 2, seed=0)
    with pytest.raises(ValueError, match=r"Could not draw a training set of size 2 .* 1 attempts"):
        contact_learning_curve(
            _Recorder(), X, y, train_sizes=[2], n_resamples=5, cv=2, random_state=0
        )


def test_size_too_small_and_single_class_pool_errors():
    X, y = _indexed_data(40, 10)
    with pytest.raises(ValueError, match="Training size 1 is too small"):
        contact_learning_curve(_Recorder(), X, y, train_sizes=[1], cv=2, progress=False)
    with pytest.raises(ValueError, match="Training size 3 is too small.*grid search"):
        contact_learning_curve(
            LogisticRegression(), X, y, train_sizes=[3], cv=2, param_grid={"C": [1, 2]}
        )
    order = np.argsort(y, kind="stable")  # first fold's pool is all class 0
    splits = [(order[:20], order[20:]), (order[20:], order[:20])]
    with pytest.raises(ValueError, match="fold 0's training pool contains a single class"):
        contact_learning_curve(_Recorder(), X, y, train_sizes=[4], cv=splits)


def test_parameter_validation():
    X, y = _toy(n=20)
    est = LogisticRegression()
    with pytest.raises(ValueError, match="requires a param_grid"):
        contact_learning_curve(est, X, y, train_sizes=[5], fix_params_above=10)
    with pytest.raises(ValueError, match="below every training size"):
        contact_learning_curve(
            est, X, y, train_sizes=[8], param_grid={"C": [1, 2]}, fix_params_above=5, cv=2
        )
    with pytest.raises(ValueError, match="n_resamples"):
        contact_learning_curve(est, X, y, train_sizes=[5], n_resamples=0)
    with pytest.raises(ValueError, match="train_sizes"):
        contact_learning_curve(est, X, y, train_sizes=[-3])
    with pytest.raises(ValueError, match="two classes"):
        contact_learning_curve(est, X, np.zeros(20), train_sizes=[5])
    with pytest.raises(TypeError, match="progress"):
        contact_learning_curve(est, X, y, train_sizes=[5], cv=2, n_resamples=1, progress="yes")


def test_fractional_and_duplicate_train_sizes():
    X, y = _toy(n=40)
    res = contact_learning_curve(
        LogisticRegression(), X, y, train_sizes=[0.25, 1.0], cv=4, n_resamples=1, random_state=0
    )
    assert res.train_sizes.tolist() == [7, 30]  # pools hold 30 samples
    with pytest.warns(RuntimeWarning, match="duplicate"):
        res = contact_learning_curve(
            LogisticRegression(), X, y, train_sizes=[10, 5, 10], cv=2, n_resamples=1
        )
    assert res.train_sizes.tolist() == [5, 10]


def test_no_grid_and_single_setting_grid():
    X, y = _toy(n=30)
    kw = dict(train_sizes=[6, 12], n_resamples=2, cv=3, random_state=5, progress=False)
    plain = contact_learning_curve(LogisticRegression(C=0.3), X, y, **kw)
    assert plain.selected_params == []
    single = contact_learning_curve(LogisticRegression(), X, y, param_grid={"C": [0.3]}, **kw)
    np.testing.assert_array_equal(single.per_sample_accuracy, plain.per_sample_accuracy)
    assert all(r["params"] == {"C": 0.3} and not r["searched"] for r in single.selected_params)


def test_errors_in_a_fit_propagate_with_context():
    class Boom(_Recorder):
        def fit(self, X, y):
            raise ArithmeticError("boom")

    X, y = _indexed_data(20, 10)
    with pytest.raises(ArithmeticError, match="boom") as info:
        contact_learning_curve(Boom(), X, y, train_sizes=[4], cv=2, n_resamples=1)
    if sys.version_info >= (3, 11):  # exception notes exist from Python 3.11
        assert any("training size 4" in note for note in info.value.__notes__)


def test_repeated_and_partial_outer_splits():
    # A sample in several test folds averages over all its predictions; a sample in none is NaN.
    X, y = _toy(n=20)
    splits = [(np.arange(4, 20), np.arange(0, 4)), (np.arange(2, 20), np.arange(0, 2))]
    res = contact_learning_curve(
        DummyClassifier(strategy="constant", constant=0),
        X,
        y,
        train_sizes=[5],
        n_resamples=3,
        cv=splits,
        random_state=0,
    )
    assert res.test_counts[0].tolist() == [6, 6, 3, 3] + [0] * 16
    assert np.isnan(res.per_sample_accuracy[0, 4:]).all()
    np.testing.assert_array_equal(res.per_sample_accuracy[0, :4], (y[:4] == 0).astype(float))
    assert res.n_tested.tolist() == [4]
    assert res.mean_accuracy[0] == 1.0 and res.stderr_accuracy[0] == 0.0


@settings(max_examples=15, deadline=None)
@given(
    n=st.integers(12, 30),
    n_res=st.integers(1, 4),
    folds=st.integers(2, 4),
    seed=st.integers(0, 1000),
)
def test_statistics_are_consistent(n, n_res, folds, seed):
    X, y = _toy(n=2 * (n // 2), seed=seed)
    res = contact_learning_curve(
        DummyClassifier(strategy="stratified", random_state=0),
        X,
        y,
        train_sizes=[4, 8],
        n_resamples=n_res,
        cv=folds,
        random_state=seed,
    )
    acc = res.per_sample_accuracy
    assert acc.shape == (2, len(y))
    np.testing.assert_array_equal(res.test_counts, n_res)  # K-fold: each sample tested once
    assert np.all((acc >= 0) & (acc <= 1))
    np.testing.assert_array_equal(np.round(acc * n_res), acc * n_res)
    np.testing.assert_allclose(res.mean_accuracy, acc.mean(axis=1))
    np.testing.assert_allclose(
        res.stderr_accuracy, acc.std(axis=1, ddof=1) / np.sqrt(len(y)), atol=1e-15
    )


# ------------------------------------------------------------------ input types
def test_list_input_matches_array_input():
    X, y = _toy(n=30)
    kw = dict(
        train_sizes=[6, 12],
        n_resamples=2,
        cv=3,
        param_grid={"C": [0.01, 1.0]},
        inner_cv=2,
        random_state=4,
    )
    a = contact_learning_curve(LogisticRegression(), X, y, **kw)
    b = contact_learning_curve(LogisticRegression(), X.tolist(), y.tolist(), **kw)
    assert a.to_dict() == b.to_dict()


class SetMeanKernel(TransformerMixin, BaseEstimator):
    """Test-local kernel on sets: exp(-gamma * ||mean(A) - mean(B)||^2) (0 if a set is empty).

    With ``gram`` (a full-dataset Gram for one source), rows are sliced from it by the views'
    global indices instead of being recomputed; ``log`` records what ``fit`` saw.
    """

    log: ClassVar[list] = []

    def __init__(self, gamma=1.0, gram=None):
        self.gamma = gamma
        self.gram = gram

    @staticmethod
    def _means(X):
        return np.array([s.mean(axis=0) if len(s) else np.full(X.n_features, np.inf) for s in X])

    def _kernel(self, A, B):
        d2 = ((self._means(A)[:, None, :] - self._means(B)[None, :, :]) ** 2).sum(-1)
        return np.exp(-self.gamma * np.nan_to_num(d2, nan=np.inf))

    def fit(self, X, y=None):
        X = check_contact_sets(X)
        SetMeanKernel.log.append((X.source, X.indices.copy(), X.is_view))
        self.X_fit_ = X
        return self

    def transform(self, X):
        X = check_contact_sets(X)
        if self.gram is not None and X.source == self.gram[0] == self.X_fit_.source:
            return self.gram[1][self.gamma][np.ix_(X.indices, self.X_fit_.indices)]
        return self._kernel(X, self.X_fit_)


def _contact_data(n=36, seed=0):
    rng = np.random.RandomState(seed)
    y = np.repeat([0, 1], n // 2)
    sets = [
        rng.normal(loc=0.6 * (2 * label - 1), size=(rng.randint(1, 5), 3)) for label in y.tolist()
    ]
    return sets, y


@pytest.mark.slow
def test_contact_sets_views_flow_into_pipeline():
    sets, y = _contact_data()
    cs = ContactSets.from_list(sets)
    grid = {"setmeankernel__gamma": [0.1, 1.0]}
    kw = dict(train_sizes=[8, 16], n_resamples=2, cv=3, param_grid=grid, inner_cv=2, random_state=0)
    pipe = make_pipeline(SetMeanKernel(), LogisticRegression())
    SetMeanKernel.log = []
    from_cs = contact_learning_curve(pipe, cs, y, **kw)
    fits = list(SetMeanKernel.log)
    assert fits and all(source == cs.source and is_view for source, _, is_view in fits)
    # refits on drawn sets keep global indices (with duplicates) of the one dataset
    assert any(len(np.unique(idx)) < len(idx) for _, idx, _ in fits)
    SetMeanKernel.log = []
    from_list = contact_learning_curve(pipe, sets, y, **kw)
    assert from_list.to_dict() == from_cs.to_dict()

    # A kernel that slices one precomputed Gram by global indices gives the same curve.
    full = {g: SetMeanKernel(gamma=g)._kernel(cs, cs) for g in (0.1, 1.0)}
    cached = make_pipeline(SetMeanKernel(gram=(cs.source, full)), LogisticRegression())
    from_cache = contact_learning_curve(cached, cs, y, n_jobs=2, **kw)
    assert from_cache.to_dict() == from_cs.to_dict()


# ------------------------------------------------------------------ result object and progress
def test_result_serialisation_round_trip():
    X, y = _toy(n=24)
    res = contact_learning_curve(
        LogisticRegression(),
        X,
        y,
        train_sizes=[6],
        n_resamples=2,
        cv=3,
        param_grid={"C": [np.float64(0.5), 2]},
        inner_cv=2,
        random_state=0,
    )
    text = json.dumps(res.to_dict(), allow_nan=False)
    back = LearningCurveResult.from_dict(json.loads(text))
    np.testing.assert_array_equal(back.per_sample_accuracy, res.per_sample_accuracy)
    np.testing.assert_array_equal(back.mean_accuracy, res.mean_accuracy)
    assert back.selected_params == json.loads(text)["selected_params"]
    frame = res.to_frame()
    assert list(frame.columns) == ["train_size", "mean_accuracy", "stderr_accuracy", "n_tested"]
    assert frame["train_size"].tolist() == [6]
    assert "train_sizes=[6]" in repr(res)


def test_progress_callable_and_text_fallback(monkeypatch, capsys):
    X, y = _toy(n=20)
    calls = []
    contact_learning_curve(
        LogisticRegression(),
        X,
        y,
        train_sizes=[5, 8],
        n_resamples=3,
        cv=2,
        progress=lambda done, total: calls.append((done, total)),
    )
    assert calls == [(i, 12) for i in range(1, 13)]
    monkeypatch.setattr("skcontact._progress._have_tqdm", lambda: False)
    contact_learning_curve(
        LogisticRegression(), X, y, train_sizes=[5], n_resamples=2, cv=2, progress=True
    )
    err = capsys.readouterr().err
    assert "learning curve: 4/4 (100%) [size 5, fold " in err


def test_groups_reach_the_outer_splitter():
    X, y = _toy(n=24)
    groups = np.repeat(np.arange(6), 4)
    res = contact_learning_curve(
        LogisticRegression(),
        X,
        y,
        train_sizes=[6],
        n_resamples=1,
        cv=GroupKFold(3),
        groups=groups,
        random_state=0,
    )
    assert res.n_folds == 3
    with pytest.raises(ValueError, match="groups"):
        contact_learning_curve(
            LogisticRegression(), X, y, train_sizes=[6], n_resamples=1, cv=GroupKFold(3)
        )


# ------------------------------------------------------- shared first step in the inner search


def _shared_step_estimators():
    from sklearn.linear_model import LogisticRegression
    from sklearn.pipeline import make_pipeline
    from sklearn.preprocessing import StandardScaler

    from skcontact import (
        BagOfContacts,
        BhattacharyyaKernel,
        ExpChi2Kernel,
        KernelLogisticRegression,
        NormalizedExpectedLikelihoodKernel,
    )

    words = BAG_WORDS
    sig = {"sigma_p": [0.005, 0.02], "sigma_n": [0.1, 0.5]}
    return {
        "bhattacharyya": (
            make_pipeline(BhattacharyyaKernel(), KernelLogisticRegression()),
            {
                **{f"bhattacharyyakernel__{k}": v for k, v in sig.items()},
                "kernellogisticregression__C": [1.0, 10.0],
            },
        ),
        "nel": (
            make_pipeline(NormalizedExpectedLikelihoodKernel(), KernelLogisticRegression()),
            {f"normalizedexpectedlikelihoodkernel__{k}": v for k, v in sig.items()},
        ),
        "expchi2": (
            make_pipeline(
                BagOfContacts(dictionary=words),
                ExpChi2Kernel(gamma=2.0),
                KernelLogisticRegression(),
            ),
            {f"bagofcontacts__{k}": v for k, v in sig.items()},
        ),
        "bof": (
            make_pipeline(
                BagOfContacts(dictionary=words, bias=True),
                StandardScaler(),
                LogisticRegression(max_iter=500),
            ),
            {f"bagofcontacts__{k}": v for k, v in sig.items()},
        ),
    }


@pytest.mark.slow
@pytest.mark.parametrize("name", ["bhattacharyya", "nel", "expchi2", "bof"])
def test_shared_first_step_search_equals_gridsearchcv(name, monkeypatch):
    X, y = _contact_problem()
    estimator, grid = _shared_step_estimators()[name]
    kwargs = dict(
        train_sizes=[12, 30], n_resamples=3, cv=3, param_grid=grid, inner_cv=3, random_state=4
    )
    candidates = list(ParameterGrid(grid))
    # The shortcut applies to these pipelines ...
    shortcut = _search._shared_first_step_search(
        estimator, X[:30], y[:30], candidates, StratifiedKFold(3), None
    )
    assert shortcut is not None
    gs = GridSearchCV(clone(estimator), grid, cv=StratifiedKFold(3)).fit(X[:30], y[:30])
    assert shortcut[0] == gs.best_index_
    assert shortcut[2] == gs.best_score_
    # ... and the protocol gives identical curves and selections with and without it.
    fast = contact_learning_curve(estimator, X, y, **kwargs)
    monkeypatch.setattr(_learning_curve, "_FAST_SEARCH", False)
    slow = contact_learning_curve(estimator, X, y, **kwargs)
    np.testing.assert_array_equal(fast.per_sample_accuracy, slow.per_sample_accuracy)
    assert [r["params"] for r in fast.selected_params] == [
        r["params"] for r in slow.selected_params
    ]
    assert [r["inner_score"] for r in fast.selected_params] == [
        r["inner_score"] for r in slow.selected_params
    ]


def test_shared_first_step_search_declines_other_estimators():
    from sklearn.linear_model import LogisticRegression
    from sklearn.pipeline import make_pipeline

    from skcontact import BagOfContacts

    X, y = _contact_problem()
    learned = make_pipeline(BagOfContacts(n_words=4, random_state=0), LogisticRegression())
    grid = list(ParameterGrid({"bagofcontacts__sigma_p": [0.01, 0.02]}))
    assert _search._shared_first_step_search(learned, X, y, grid, StratifiedKFold(3), None) is None
    plain = LogisticRegression()
    assert (
        _search._shared_first_step_search(plain, X, y, [{"C": 1.0}], StratifiedKFold(3), None)
        is None
    )


def test_shared_first_step_search_defers_failing_settings_to_gridsearchcv():
    from skcontact import BhattacharyyaKernel, KernelLogisticRegression

    X, y = _contact_problem()
    estimator = make_pipeline(BhattacharyyaKernel(), KernelLogisticRegression())
    grid = list(ParameterGrid({"bhattacharyyakernel__sigma_p": [0.01, -1.0]}))
    assert (
        _search._shared_first_step_search(estimator, X, y, grid, StratifiedKFold(3), None) is None
    )


# ------------------------------------------- the shortcut follows declared tags, not classes
def _set_means(X):
    return np.array([c[:, :6].mean(axis=0) for c in check_contact_sets(X)])


class _MeanRBFSetKernel(TransformerMixin, BaseEstimator):
    """Test set kernel: RBF between the sets' mean contacts, computed per pair."""

    def __init__(self, gamma=1.0):
        self.gamma = gamma

    def fit(self, X, y=None):
        self.means_ = _set_means(X)
        return self

    def transform(self, X):
        diff = _set_means(X)[:, None, :] - self.means_[None, :, :]
        return np.exp(-self.gamma * (diff**2).sum(axis=-1))


class _TaggedSetKernel(_MeanRBFSetKernel):
    def __skcontact_tags__(self):
        return ContactTags(set_kernel=True, exact_pairs=True)


class _MeanFeatures(TransformerMixin, BaseEstimator):
    """Test row-wise transformer: each set's mean contact, scaled."""

    def __init__(self, scale=1.0):
        self.scale = scale

    def fit(self, X, y=None):
        return self

    def transform(self, X):
        return self.scale * _set_means(X)

    def __skcontact_tags__(self):
        return ContactTags(rowwise=True)


class _RowRBF(TransformerMixin, BaseEstimator):
    """Test feature kernel: RBF between feature rows, computed per pair."""

    def __init__(self, gamma=1.0):
        self.gamma = gamma

    def fit(self, X, y=None):
        self.X_ = np.asarray(X)
        return self

    def transform(self, X):
        diff = np.asarray(X)[:, None, :] - self.X_[None, :, :]
        return np.exp(-self.gamma * (diff**2).sum(axis=-1))

    def __skcontact_tags__(self):
        return ContactTags(feature_kernel=True)


def _tagged_estimators():
    from skcontact import KernelLogisticRegression

    return {
        "set kernel": (
            make_pipeline(_TaggedSetKernel(), KernelLogisticRegression()),
            {"_taggedsetkernel__gamma": [10.0, 1000.0], "kernellogisticregression__C": [1.0, 10.0]},
        ),
        "rowwise": (
            make_pipeline(_MeanFeatures(), LogisticRegression()),
            {"_meanfeatures__scale": [1.0, 50.0]},
        ),
        "feature kernel": (
            make_pipeline(_MeanFeatures(), _RowRBF(gamma=100.0), KernelLogisticRegression()),
            {"_meanfeatures__scale": [1.0, 5.0]},
        ),
    }


@pytest.mark.slow
@pytest.mark.parametrize("name", ["set kernel", "rowwise", "feature kernel"])
def test_shortcut_follows_declared_tags_and_equals_gridsearchcv(name, monkeypatch):
    X, y = _contact_problem()
    estimator, grid = _tagged_estimators()[name]
    candidates = list(ParameterGrid(grid))
    shortcut = _search._shared_first_step_search(
        estimator, X[:30], y[:30], candidates, StratifiedKFold(3), None
    )
    assert shortcut is not None
    gs = GridSearchCV(clone(estimator), grid, cv=StratifiedKFold(3)).fit(X[:30], y[:30])
    assert shortcut[0] == gs.best_index_ and shortcut[1] == gs.best_params_
    assert shortcut[2] == gs.best_score_
    kwargs = dict(
        train_sizes=[12, 30], n_resamples=2, cv=3, param_grid=grid, inner_cv=3, random_state=1
    )
    fast = contact_learning_curve(estimator, X, y, **kwargs)
    monkeypatch.setattr(_learning_curve, "_FAST_SEARCH", False)
    slow = contact_learning_curve(estimator, X, y, **kwargs)
    np.testing.assert_array_equal(fast.per_sample_accuracy, slow.per_sample_accuracy)
    assert [r["params"] for r in fast.selected_params] == [
        r["params"] for r in slow.selected_params
    ]
    assert [r["inner_score"] for r in fast.selected_params] == [
        r["inner_score"] for r in slow.selected_params
    ]


def test_shortcut_declines_a_kernel_without_declared_tags():
    from skcontact import KernelLogisticRegression

    X, y = _contact_problem()
    untagged = make_pipeline(_MeanRBFSetKernel(), KernelLogisticRegression())
    grid = list(ParameterGrid({"_meanrbfsetkernel__gamma": [10.0, 1000.0]}))
    assert _search._shared_first_step_search(untagged, X, y, grid, StratifiedKFold(3), None) is None
    inexact = make_pipeline(_TaggedSetKernel(), KernelLogisticRegression())
    inexact.steps[0][1].__skcontact_tags__ = lambda: ContactTags(set_kernel=True)
    assert _search._first_step_kind(inexact.steps[0][1]) is None
    assert _search._first_step_kind(_TaggedSetKernel()) == "pairwise"
    assert _search._first_step_kind(_MeanFeatures()) == "rowwise"
