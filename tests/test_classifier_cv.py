"""ContactClassifierCV: honest selection, planted problems, scikit-learn integration."""

import pickle

import numpy as np
import pytest
from _contact_problems import two_class_contact_sets
from sklearn.base import clone
from sklearn.ensemble import VotingClassifier
from sklearn.model_selection import GridSearchCV, StratifiedKFold
from sklearn.pipeline import make_pipeline
from sklearn.preprocessing import StandardScaler

from skcontact import (
    BhattacharyyaKernel,
    ContactClassifierCV,
    ContactSets,
    ContactSummaryFeatures,
    KernelLogisticRegression,
)
from skcontact.classifier import contact_spread, default_param_grid
from skcontact.kernels import ContactCountKernel, ContactMomentsKernel, ProductKernel
from skcontact.model_selection import contact_learning_curve

SMALL = {
    "bhattacharyya": {"sigma_p": [0.005, 0.02], "sigma_n": [0.1, 1.0], "C": [10.0]},
    "bhattacharyya_count": {"sigma_p": [0.02], "sigma_n": [0.3], "gamma": [2.0], "C": [10.0]},
    "summary": {"gamma": [1.0], "C": [10.0]},
}
REPS = list(SMALL)


def _contact(rng, n, normal_spread=0.2):
    pos = rng.normal(scale=0.02, size=(n, 3))
    t = rng.normal(scale=normal_spread, size=(n, 2))
    normals = np.column_stack([t, np.ones(n)])
    return np.hstack([pos, normals / np.linalg.norm(normals, axis=1, keepdims=True)])


def _count_problem(n_samples, seed):
    """Every set's contacts come from one distribution; only the count tells the class."""
    rng = np.random.default_rng(seed)
    y = np.arange(n_samples) % 2
    sets = [_contact(rng, int(rng.integers(3, 6) if c == 0 else rng.integers(9, 13))) for c in y]
    return sets, y


def _normal_cov_problem(n_samples, seed):
    """Same counts and mean normal; the class is the spread (covariance) of the normals."""
    rng = np.random.default_rng(seed)
    y = np.arange(n_samples) % 2
    sets = [_contact(rng, 8, normal_spread=0.03 if c == 0 else 0.4) for c in y]
    return sets, y


def test_count_only_problem_picks_a_count_aware_representation():
    X, y = _count_problem(120, 0)
    clf = ContactClassifierCV(
        representations=["bhattacharyya", "bhattacharyya_count"], random_state=0
    ).fit(X[:60], y[:60])
    assert clf.best_params_["representation"] == "bhattacharyya_count"
    # the plain kernel cannot see the count: it is far behind and does not vote
    assert clf.vote_params_ == [clf.best_params_]
    res = clf.cv_results_
    plain = np.array(res["param_representation"]) == "bhattacharyya"
    assert res["mean_test_score"][plain].max() < clf.best_score_
    assert np.mean(clf.predict(X[60:]) == y[60:]) >= 0.9


def test_normal_covariance_problem_picks_a_representation_that_sees_it():
    X, y = _normal_cov_problem(120, 1)
    # the count kernel cannot see the normals and sigma_n = 1 blurs their spread away
    clf = ContactClassifierCV(
        representations=["bhattacharyya", "bhattacharyya_count"],
        param_grid={
            "bhattacharyya": {"sigma_p": [0.02], "sigma_n": [0.02, 3.0], "C": [10.0]},
            "bhattacharyya_count": {
                "sigma_p": [0.02],
                "sigma_n": [3.0],
                "gamma": [2.0],
                "C": [10.0],
            },
        },
        random_state=0,
    ).fit(X[:60], y[:60])
    assert clf.best_params_ == {
        "frame": "given",
        "representation": "bhattacharyya",
        "sigma_p": 0.02,
        "sigma_n": 0.02,
        "C": 10.0,
    }
    assert np.mean(clf.predict(X[60:]) == y[60:]) >= 0.9


def test_label_leak_trap_metadata_column_is_never_used():
    # a metadata column equal to the label (flipped on the test sets) must not be read
    X, y = _count_problem(80, 2)
    train, test = np.arange(40), np.arange(40, 80)
    leak = np.where(np.isin(np.arange(80), train), y, 1 - y).astype(float)
    trapped = ContactSets.from_list(X, metadata={"label": leak[:, None]})
    clean = ContactSets.from_list(X)
    kw = dict(representations=REPS, param_grid=SMALL, random_state=0)
    a = ContactClassifierCV(**kw).fit(trapped[train], y[train])
    b = ContactClassifierCV(**kw).fit(clean[train], y[train])
    assert a.frames_ == ["given"]
    np.testing.assert_array_equal(
        a.cv_results_["mean_test_score"], b.cv_results_["mean_test_score"]
    )
    np.testing.assert_array_equal(a.predict_proba(trapped[test]), b.predict_proba(clean[test]))


def test_selection_sees_only_the_training_rows():
    # fitting on a view of a larger dataset (whose other rows would share the Gram cache)
    # gives exactly the model fitted on a fresh copy of the training rows
    X, y = _count_problem(90, 3)
    full = ContactSets.from_list(X)
    rng = np.random.default_rng(0)
    train = rng.permutation(90)[:45]
    kw = dict(
        representations=["bhattacharyya", "bhattacharyya_moments"],
        param_grid={
            "bhattacharyya": SMALL["bhattacharyya"],
            "bhattacharyya_moments": {
                "sigma_p": [0.02],
                "sigma_n": [0.3],
                "gamma": [0.3, 3.0],
                "C": [10.0],
            },
        },
        random_state=0,
    )
    full_gram = ContactClassifierCV(**kw).fit(full, y)  # fills the cache with all rows
    view = ContactClassifierCV(**kw).fit(full[train], y[train])
    copy = ContactClassifierCV(**kw).fit([X[i] for i in train], y[train])
    assert full_gram.best_score_ is not None
    for key in ("mean_test_score", "split0_test_score", "split1_test_score"):
        np.testing.assert_array_equal(view.cv_results_[key], copy.cv_results_[key])
    assert view.best_params_ == copy.best_params_
    test = np.setdiff1d(np.arange(90), train)
    np.testing.assert_allclose(
        view.decision_function(full[test]),
        copy.decision_function([X[i] for i in test]),
        rtol=1e-12,
        atol=1e-12,
    )


def test_frames_from_metadata():
    rng = np.random.default_rng(4)
    y = np.arange(40) % 2
    sets = [_contact(rng, 4 + 4 * c) for c in y]
    meta = {"origin": rng.normal(size=(40, 3)), "axis": np.tile([0.0, 0.0, -1.0], (40, 1))}
    X = ContactSets.from_list(sets, metadata=meta)
    clf = ContactClassifierCV(representations=["summary"], param_grid=SMALL).fit(X, y)
    assert clf.frames_ == ["given", "axis"]
    assert set(clf.cv_results_["param_frame"]) == {"given", "axis"}
    meta["object_origin"] = meta["origin"] + 1.0
    meta["rotation"] = np.tile(np.eye(3), (40, 1, 1))
    X2 = ContactSets.from_list(sets, metadata=meta)
    clf2 = ContactClassifierCV(representations=["summary"], param_grid=SMALL).fit(X2, y)
    assert clf2.frames_ == ["given", "full", "object"]
    if clf2.best_params_["frame"] != "given":
        assert clf2.best_estimator_.steps[0][0] == "frame"
    with pytest.raises(ValueError, match="needs metadata"):
        ContactClassifierCV(frames=["full"]).fit(X, y)
    # d = 4 has no frame layout: contacts as given only
    X4 = ContactSets.from_list([s[:, :4] for s in sets], metadata=meta)
    clf4 = ContactClassifierCV(representations=["summary"], param_grid=SMALL).fit(X4, y)
    assert clf4.frames_ == ["given"]


def test_predict_api_matches_best_estimator():
    X, y = _count_problem(40, 5)
    labels = np.array(["few", "many"])[y]
    clf = ContactClassifierCV(representations=REPS, param_grid=SMALL, random_state=0).fit(X, labels)
    assert clf.classes_.tolist() == ["few", "many"]
    np.testing.assert_array_equal(clf.predict(X), clf.best_estimator_.predict(X))
    proba = clf.predict_proba(X)
    np.testing.assert_allclose(proba.sum(axis=1), 1.0)
    df = clf.decision_function(X)
    np.testing.assert_array_equal(clf.predict(X), clf.classes_[(df > 0).astype(int)])
    assert clf.best_params_["representation"] in REPS
    assert len(clf.cv_results_["params"]) == 4 + 1 + 1


def test_default_grid_is_scaled_to_the_contact_spread():
    X, _ = _count_problem(20, 6)
    s = contact_spread(X)
    assert 0.015 < s < 0.025  # positions drawn with std 2 cm
    X10 = [x * np.r_[10.0, 10.0, 10.0, 1, 1, 1] for x in X]
    assert contact_spread(X10) == pytest.approx(10 * s)
    g = default_param_grid("bhattacharyya", s, 6)
    assert g["sigma_p"] == [1.0 * s, 2.5 * s, 6.0 * s]
    assert default_param_grid("bhattacharyya", s, 3)["sigma_n"] == [0.1]
    assert set(default_param_grid("summary", s, 6)) == {"gamma", "C"}


def test_halving_search():
    X, y = _count_problem(90, 7)
    clf = ContactClassifierCV(
        representations=REPS, param_grid=SMALL, search="halving", random_state=0
    ).fit(X, y)
    assert clf.search_.n_iterations_ >= 2
    # too few sets for two rounds: the exhaustive (lean) search over every candidate
    small = ContactClassifierCV(
        representations=REPS, param_grid=SMALL, search="halving", random_state=0
    ).fit(X[:30], y[:30])
    assert small.search_ is None
    assert len(small.cv_results_["params"]) == 4 + 1 + 1
    assert clf.best_params_["representation"] in ("bhattacharyya_count", "summary")
    # halving takes scikit-learn's best candidate: no vote
    assert clf.vote_params_ == [clf.best_params_]
    assert clf.best_estimator_ is clf.search_.best_estimator_.model_


def test_clone_pickle_grid_search_and_learning_curve():
    X, y = _count_problem(60, 8)
    clf = ContactClassifierCV(representations=REPS, param_grid=SMALL, random_state=0)
    c = clone(clf)
    assert c.get_params() == clf.get_params()
    fitted = clf.fit(X, y)
    again = pickle.loads(pickle.dumps(fitted))
    np.testing.assert_array_equal(again.predict_proba(X), fitted.predict_proba(X))
    gs = GridSearchCV(
        ContactClassifierCV(param_grid=SMALL, random_state=0),
        {"representations": [["bhattacharyya"], ["bhattacharyya_count"]]},
        cv=StratifiedKFold(2, shuffle=True, random_state=0),
    ).fit(X, y)
    assert gs.best_params_ == {"representations": ["bhattacharyya_count"]}
    res = contact_learning_curve(
        ContactClassifierCV(representations=REPS, param_grid=SMALL, random_state=0),
        X,
        y,
        train_sizes=[20],
        n_resamples=1,
        cv=2,
        random_state=0,
        progress=False,
    )
    assert res.mean_accuracy[0] > 0.7


@pytest.mark.parametrize(
    "params, match",
    [
        ({"search": "fast"}, "search"),
        ({"representations": ["nel"]}, "Unknown representations"),
        ({"representations": []}, "representations is empty"),
        ({"frames": ["world"]}, "Unknown frame"),
        ({"param_grid": {"summary": {"C": [1.0], "beta": [2]}}}, "unknown keys"),
        ({"param_grid": {"nel": {}}}, "are not representations"),
        ({"cv": "five"}, "cv"),
        ({"n_repeats": 0}, "n_repeats"),
        ({"n_repeats": "many"}, "n_repeats"),
    ],
)
def test_rejects_bad_parameters(params, match):
    X, y = _count_problem(20, 9)
    with pytest.raises(ValueError, match=match):
        ContactClassifierCV(**params).fit(X, y)


def test_rejects_bad_targets():
    X, y = _count_problem(20, 9)
    with pytest.raises(ValueError, match="single class"):
        ContactClassifierCV().fit(X, np.zeros(20))
    with pytest.raises(ValueError, match="20 contact sets but y has 19"):
        ContactClassifierCV().fit(X, y[:19])


def test_single_sample_class_fits_the_middle_of_the_first_grid():
    X, _ = _count_problem(20, 9)
    y = np.r_[1, np.zeros(19, dtype=int)]
    with pytest.warns(UserWarning, match="smallest class has 1"):
        clf = ContactClassifierCV(representations=REPS, param_grid=SMALL).fit(X, y)
    assert clf.best_params_ == {
        "frame": "given",
        "representation": "bhattacharyya",
        "sigma_p": 0.02,
        "sigma_n": 1.0,
        "C": 10.0,
    }
    assert np.isnan(clf.best_score_) and clf.search_ is None
    assert clf.predict(X).shape == (20,)


def test_contact_input_formats_and_width_mismatch():
    X, y = _count_problem(40, 10)
    cs = ContactSets.from_list(X)
    clf = ContactClassifierCV(representations=REPS, param_grid=SMALL, random_state=0).fit(X, y)
    expected = clf.decision_function(X)
    np.testing.assert_allclose(clf.decision_function(cs.to_padded()), expected, atol=1e-12)
    np.testing.assert_allclose(clf.decision_function(cs[np.arange(40)]), expected, atol=1e-12)
    with pytest.raises(ValueError):
        clf.predict([x[:, :3] for x in X])


@pytest.mark.parametrize("n_repeats", [1, "auto"])
def test_lean_search_scores_equal_a_plain_grid_search(n_repeats):
    # the exhaustive path aligns each frame once and computes each Gram once; its scores must
    # be bitwise those of GridSearchCV over the candidate pipelines on the same folds
    from skcontact.classifier import _Candidate

    rng = np.random.default_rng(11)
    sets, y = _count_problem(30, 11)
    meta = {"origin": rng.normal(size=(30, 3)), "axis": np.tile([0.0, 0.0, -1.0], (30, 1))}
    X = ContactSets.from_list(sets, metadata=meta)
    grid = {
        "bhattacharyya": {"sigma_p": [0.01, 0.03], "sigma_n": [0.1, 1.0], "C": [10.0]},
        "bhattacharyya_moments": {
            "sigma_p": [0.02],
            "sigma_n": [0.3],
            "gamma": [0.3, 3.0],
            "C": [1.0, 100.0],
        },
        "bhattacharyya_count": {"sigma_p": [0.02], "sigma_n": [0.3], "gamma": [8.0], "C": [10.0]},
        "summary": {"gamma": [0.3, 3.0], "C": [1.0]},
    }
    clf = ContactClassifierCV(param_grid=grid, n_repeats=n_repeats, random_state=0).fit(X, y)
    assert clf.search_ is None and clf.frames_ == ["given", "axis"]
    # "auto" on 30 sets: 5 repeats, repeat r shuffled with random_state + r
    repeats = 1 if n_repeats == 1 else 5
    folds = [
        split
        for r in range(repeats)
        for split in StratifiedKFold(3, shuffle=True, random_state=r).split(X, y)
    ]
    gs = GridSearchCV(_Candidate(), clf._grids(X, clf.frames_), cv=folds).fit(X, y)
    assert clf.cv_results_["params"] == gs.cv_results_["params"]
    assert f"split{3 * repeats - 1}_test_score" in clf.cv_results_
    assert f"split{3 * repeats}_test_score" not in clf.cv_results_
    for k in range(3 * repeats):
        key = f"split{k}_test_score"
        np.testing.assert_array_equal(clf.cv_results_[key], gs.cv_results_[key])
    for key in ("mean_test_score", "std_test_score", "rank_test_score"):
        np.testing.assert_array_equal(clf.cv_results_[key], gs.cv_results_[key])
    assert list(clf.cv_results_["param_representation"]) == list(
        gs.cv_results_["param_representation"]
    )
    assert set(gs.cv_results_) <= set(clf.cv_results_)


def test_selection_prefers_the_simplest_representation_within_one_standard_error():
    from skcontact.classifier import _select

    params = [
        {"frame": "given", "representation": "bhattacharyya", "C": 10.0},
        {"frame": "given", "representation": "bhattacharyya", "C": 1000.0},
        {"frame": "given", "representation": "summary", "C": 10.0},
    ]
    # best 0.9 on 100 sets: standard error 0.03; bhattacharyya's best (0.88) is within it
    assert _select(params, np.array([0.85, 0.88, 0.9]), 100) == 1
    # 0.86 is not: the best candidate wins
    assert _select(params, np.array([0.85, 0.86, 0.9]), 100) == 2
    # NaN scores (failed fits) never win
    assert _select(params, np.array([np.nan, 0.5, 0.4]), 100) == 1


def _select_reference(params, means, n):
    """The selection rule spelled out loop by loop, for a brute-force comparison."""
    order = ["bhattacharyya", "bhattacharyya_moments", "bhattacharyya_count", "summary"]
    ok = [i for i, m in enumerate(means) if not np.isnan(m)]
    if not ok:
        return 0
    p = max(means[i] for i in ok)
    tol = np.sqrt(p * (1 - p) / n)
    frame_classes = [[False], [True]]  # metadata frames first, then "given"
    if len({q["frame"] for q in params}) == 1:
        frame_classes = [[False, True]]
    for given in frame_classes:
        for rep in order:
            pool = [
                i
                for i in ok
                if means[i] >= p - tol
                and params[i]["representation"] == rep
                and (params[i]["frame"] == "given") in given
            ]
            if pool:
                top = max(means[i] for i in pool)
                return next(i for i in pool if means[i] == top)
    raise AssertionError("the best candidate is always acceptable")


def _random_search(rng, seed, min_candidates):
    """Random candidates with mean inner scores, ``(params, means, n)``.

    The frames cycle with ``seed``; the scores lie on a 1/n grid (accuracies of n sets), so
    there are many ties, as in a real search, and about 10 % are NaN (failed fits).
    """
    reps = ["bhattacharyya", "bhattacharyya_moments", "bhattacharyya_count", "summary"]
    frames = [["given"], ["given", "axis"], ["object", "full", "given"]][seed % 3]
    params = [
        {"frame": str(rng.choice(frames)), "representation": str(rng.choice(reps)), "C": c}
        for c in range(int(rng.integers(min_candidates, 30)))
    ]
    n = int(rng.choice([10, 30, 100, 300]))
    means = rng.integers(int(0.5 * n), n + 1, size=len(params)) / n
    means[rng.random(len(params)) < 0.1] = np.nan
    return params, means, n


@pytest.mark.parametrize("seed", range(40))
def test_selection_rule_matches_a_brute_force_reference(seed):
    from skcontact.classifier import _select

    params, means, n = _random_search(np.random.default_rng(seed), seed, min_candidates=1)
    assert _select(params, means, n) == _select_reference(params, means, n)


def test_selection_prefers_a_metadata_frame_over_the_contacts_as_given():
    from skcontact.classifier import _select

    params = [
        {"frame": "given", "representation": "bhattacharyya", "C": 10.0},
        {"frame": "axis", "representation": "bhattacharyya", "C": 10.0},
        {"frame": "axis", "representation": "summary", "C": 10.0},
    ]
    # 30 sets, best 0.9: standard error 0.055; the interaction frame (0.86) is within it,
    # even though its richer representation scores higher there
    assert _select(params, np.array([0.9, 0.83, 0.86]), 30) == 2
    assert _select(params, np.array([0.9, 0.86, 0.86]), 30) == 1
    # 0.8 is not within it: the contacts as given win
    assert _select(params, np.array([0.9, 0.8, 0.8]), 30) == 0


def test_copies_of_a_set_stay_on_one_side_of_every_inner_split():
    # training sets drawn with replacement repeat sets; an inner split with a copy on both
    # sides would reward memorisation
    from sklearn.model_selection import StratifiedGroupKFold

    from skcontact.classifier import _Candidate, _duplicate_groups

    sets, y = _count_problem(24, 12)
    base = ContactSets.from_list(sets, metadata={"m": np.arange(24.0)[:, None]})
    assert _duplicate_groups(base) is None
    idx = np.random.default_rng(0).choice(24, size=36, replace=True)
    X = base[idx]
    groups = _duplicate_groups(X)
    np.testing.assert_array_equal(groups[:, None] == groups[None, :], idx[:, None] == idx[None, :])
    # same contacts but different metadata: different sets
    twins = ContactSets.from_list([sets[0], sets[0]], metadata={"m": [[0.0], [1.0]]})
    assert _duplicate_groups(twins) is None
    grid = {"bhattacharyya": {"sigma_p": [0.005, 0.05], "sigma_n": [0.3], "C": [10.0]}}
    clf = ContactClassifierCV(["bhattacharyya"], param_grid=grid, random_state=0).fit(X, y[idx])
    # 36 sets: n_repeats="auto" gives 5 repeats, each grouped, repeat r with random_state r
    folds = [
        split
        for r in range(5)
        for split in StratifiedGroupKFold(3, shuffle=True, random_state=r).split(
            np.zeros(36), y[idx], groups
        )
    ]
    for tr, te in folds:
        assert not set(idx[tr]) & set(idx[te])
    gs = GridSearchCV(_Candidate(), clf._grids(X, clf.frames_), cv=folds).fit(X, y[idx])
    assert "split15_test_score" not in clf.cv_results_
    for k in range(15):
        key = f"split{k}_test_score"
        np.testing.assert_array_equal(clf.cv_results_[key], gs.cv_results_[key])


def test_a_failing_grid_setting_is_reported_naming_the_parameter():
    # the shared first step cannot be computed; the plain search raises the kernel's error
    X, y = _count_problem(30, 13)
    grid = {"bhattacharyya": {"sigma_p": [-0.01], "sigma_n": [0.3], "C": [10.0]}}
    with pytest.raises(ValueError, match="sigma_p"):
        ContactClassifierCV(["bhattacharyya"], param_grid=grid, random_state=0).fit(X, y)


# ---------------------------------------------------------------------------- the soft vote
def _vote_reference(params, means, n):
    """The vote's members spelled out: each representation's pick, then two standard errors."""
    picks = []
    for rep in dict.fromkeys(p["representation"] for p in params):
        idx = [i for i, p in enumerate(params) if p["representation"] == rep]
        if all(np.isnan(means[i]) for i in idx):
            continue
        sub = _select_reference([params[i] for i in idx], means[idx], n)
        picks.append(idx[sub])
    q = max(means[i] for i in picks)
    return [i for i in picks if means[i] >= q - 2 * np.sqrt(q * (1 - q) / n)]


@pytest.mark.parametrize("seed", range(30))
def test_vote_members_match_a_brute_force_reference(seed):
    from skcontact.classifier import _vote_members

    params, means, n = _random_search(np.random.default_rng(100 + seed), seed, min_candidates=2)
    if np.all(np.isnan(means)):
        means[0] = 0.5
    assert _vote_members(params, means, n) == _vote_reference(params, means, n)


def test_vote_leaves_out_a_representation_far_behind():
    from skcontact.classifier import _vote_members

    params = [
        {"frame": "given", "representation": "bhattacharyya", "C": 10.0},
        {"frame": "given", "representation": "bhattacharyya_count", "C": 10.0},
        {"frame": "given", "representation": "summary", "C": 10.0},
    ]
    # 100 sets, best pick 0.9: two standard errors are 0.06
    assert _vote_members(params, np.array([0.9, 0.85, 0.845]), 100) == [0, 1, 2]
    assert _vote_members(params, np.array([0.9, 0.85, 0.835]), 100) == [0, 1]
    # a representation whose every fit failed does not vote
    assert _vote_members(params, np.array([np.nan, 0.85, 0.835]), 100) == [1, 2]


def _member_pipeline(p):
    """A vote member's pipeline built by hand from its parameters (d = 6, no frame)."""
    rep = p["representation"]
    if rep == "summary":
        # count, 6 means, 21 covariance entries: gamma per standardised feature
        klr = KernelLogisticRegression(
            C=p["C"], kernel="rbf", kernel_params={"gamma": p["gamma"] / 28}
        )
        return make_pipeline(ContactSummaryFeatures(), StandardScaler(), klr)
    kernel = BhattacharyyaKernel(sigma_p=p["sigma_p"], sigma_n=p["sigma_n"])
    if rep == "bhattacharyya_count":
        kernel = ProductKernel(kernel, ContactCountKernel(gamma=p["gamma"]))
    elif rep == "bhattacharyya_moments":
        kernel = ProductKernel(kernel, ContactMomentsKernel(gamma=p["gamma"]))
    return make_pipeline(kernel, KernelLogisticRegression(C=p["C"], kernel="precomputed"))


def test_vote_averages_the_members_probabilities():
    X, y = two_class_contact_sets(60, 0)
    X_new, _ = two_class_contact_sets(30, 1)
    clf = ContactClassifierCV(representations=REPS, param_grid=SMALL, random_state=0).fit(X, y)
    assert isinstance(clf.best_estimator_, VotingClassifier)
    assert len(clf.vote_params_) == 2 and clf.best_params_ in clf.vote_params_
    proba = np.mean(
        [_member_pipeline(p).fit(X, y).predict_proba(X_new) for p in clf.vote_params_], 0
    )
    np.testing.assert_allclose(clf.predict_proba(X_new), proba, rtol=1e-10, atol=1e-12)
    np.testing.assert_array_equal(clf.predict(X_new), clf.classes_[np.argmax(proba, axis=1)])
    df = clf.decision_function(X_new)
    np.testing.assert_allclose(df, np.log(proba[:, 1]) - np.log(proba[:, 0]), rtol=1e-8)
    np.testing.assert_array_equal(clf.predict(X_new), clf.classes_[(df > 0).astype(int)])
    # ensemble=False: the one candidate of the selection rule
    single = clone(clf).set_params(ensemble=False).fit(X, y)
    assert single.vote_params_ == [single.best_params_] == [clf.best_params_]
    np.testing.assert_allclose(
        single.predict_proba(X_new),
        _member_pipeline(clf.best_params_).fit(X, y).predict_proba(X_new),
        rtol=1e-10,
        atol=1e-12,
    )


def test_vote_of_three_classes():
    rng = np.random.default_rng(7)
    y = np.arange(90) % 3
    sets = []
    for label in y:
        k = int(rng.integers(2, 6))
        pos = np.r_[0.015 * label, 0.0, 0.0] + 0.01 * rng.normal(size=(k, 3))
        nrm = rng.normal(size=(k, 3))
        sets.append(np.hstack([pos, nrm / np.linalg.norm(nrm, axis=1, keepdims=True)]))
    labels = np.array(["a", "b", "c"])[y]
    clf = ContactClassifierCV(representations=REPS, param_grid=SMALL, random_state=0)
    clf.fit(sets[:60], labels[:60])
    proba = np.mean(
        [
            _member_pipeline(p).fit(sets[:60], labels[:60]).predict_proba(sets[60:])
            for p in clf.vote_params_
        ],
        0,
    )
    np.testing.assert_allclose(clf.predict_proba(sets[60:]), proba, rtol=1e-10, atol=1e-12)
    df = clf.decision_function(sets[60:])
    assert df.shape == (30, 3) and np.all(np.isfinite(df))
    np.testing.assert_array_equal(clf.predict(sets[60:]), clf.classes_[np.argmax(df, axis=1)])
    assert np.mean(clf.predict(sets[60:]) == labels[60:]) > 0.6


def test_an_inner_fold_with_one_class_scores_nan_in_every_representation():
    # grouped inner folds can leave a training fold with one class (scikit-learn 1.6's
    # StratifiedGroupKFold does so in `reproduce lifting --quick`); every representation,
    # the moments product included, scores that fold NaN with a warning instead of raising
    from sklearn.exceptions import FitFailedWarning

    X, y = two_class_contact_sets(40, 3)
    ones, zeros = np.flatnonzero(y == 1), np.flatnonzero(y == 0)
    one_class_train = (ones, zeros)  # trains on class 1 only
    good = next(StratifiedKFold(2, shuffle=True, random_state=0).split(np.zeros(40), y))
    grid = {
        "bhattacharyya": SMALL["bhattacharyya"],
        "bhattacharyya_moments": {"sigma_p": [0.02], "sigma_n": [0.3], "gamma": [1.0], "C": [10.0]},
        "bhattacharyya_count": SMALL["bhattacharyya_count"],
        "summary": SMALL["summary"],
    }
    clf = ContactClassifierCV(param_grid=grid, cv=[good, one_class_train], random_state=0)
    with pytest.warns(FitFailedWarning, match="one class"):
        clf.fit(X, y)
    res = clf.cv_results_
    assert np.isnan(res["split1_test_score"]).all()
    assert np.isfinite(res["split0_test_score"]).all()
    assert set(res["param_representation"]) == set(grid)
    assert np.mean(clf.predict(X) == y) > 0.7
