"""The recommended classifier for contact sets: representation, frame and grid by inner CV."""

from __future__ import annotations

import numbers
import time
import warnings
from typing import ClassVar

import numpy as np
from scipy.stats import rankdata
from sklearn.base import BaseEstimator, ClassifierMixin, _fit_context, clone
from sklearn.ensemble import VotingClassifier
from sklearn.model_selection import (
    GridSearchCV,
    ParameterGrid,
    StratifiedGroupKFold,
    StratifiedKFold,
    check_cv,
)
from sklearn.pipeline import Pipeline
from sklearn.preprocessing import StandardScaler
from sklearn.utils._param_validation import Interval, StrOptions
from sklearn.utils.multiclass import check_classification_targets
from sklearn.utils.validation import check_is_fitted, column_or_1d

from ._contact_sets import check_contact_sets
from ._estimator import CachedParamNamesMixin
from .features import ContactSummaryFeatures
from .frames import ContactFrameAligner
from .kernels import (
    BhattacharyyaKernel,
    ContactCountKernel,
    ContactMomentsKernel,
    ProductKernel,
)
from .linear_model import KernelLogisticRegression
from .model_selection._search import (
    _fit_and_score,
    _run_fit_tasks,
    _shared_first_step_scores,
)
from .pipeline import vote_decision_function

__all__ = ["ContactClassifierCV", "contact_spread", "default_param_grid"]

#: The candidate representations, in the order they are searched (ties go to the first).
_REPRESENTATIONS = (
    "bhattacharyya",
    "bhattacharyya_moments",
    "bhattacharyya_count",
    "summary",
)
#: Frames ``frames="auto"`` may offer, with the metadata each needs.
_FRAME_KEYS = {
    "given": (),
    "full": ("origin", "rotation"),
    "axis": ("origin", "axis"),
    "object": ("object_origin", "axis"),
}
#: Multiples of the data's contact spread searched for sigma_p.
_SIGMA_P_FACTORS = {"bhattacharyya": (1.0, 2.5, 6.0), "product": (1.5, 4.0)}
#: Grids of the dimensionless parameters (normals are unit vectors, the moments standardised).
_SIGMA_N = {"bhattacharyya": (0.1, 0.3, 1.0), "product": (0.1, 0.5)}
_GAMMA = {
    "bhattacharyya_moments": (0.3, 1.0, 3.0),
    "bhattacharyya_count": (0.5, 2.0, 8.0),
    "summary": (0.3, 1.0, 3.0),
}
_C = {"kernel": (10.0, 1000.0), "summary": (1.0, 10.0, 100.0)}
#: Tolerance of the selection rule in binomial standard errors of the best mean score.
_SE_FACTOR = 1.0
#: Tolerance of the soft vote: a representation votes when its selected candidate's mean
#: inner score is within this many binomial standard errors of the best voter's.
_VOTE_SE_FACTOR = 2.0
#: ``n_repeats="auto"``: ceil(_REPEAT_SETS / n) repeats of the inner folds, at most
#: _MAX_REPEATS (5 at 30 sets, 2 at 100, 1 from 150 on).
_REPEAT_SETS = 150
_MAX_REPEATS = 5
#: Contact spread used when no set has two contacts to measure it from (metres).
_DEFAULT_SPREAD = 0.02


def _frame_aligner(frame):
    """The transformer of a frame candidate, or None for contacts as given."""
    if not isinstance(frame, str):
        return clone(frame)
    if frame == "given":
        return None
    if frame == "full":
        return ContactFrameAligner(frame="full", origin="metadata", rotation="metadata")
    if frame == "axis":
        return ContactFrameAligner(frame="axis", origin="metadata", axis="metadata")
    if frame == "object":
        return ContactFrameAligner(
            frame="axis", origin="metadata", axis="metadata", origin_key="object_origin"
        )
    raise ValueError(
        f"Unknown frame {frame!r}: use one of {sorted(_FRAME_KEYS)} or a ContactFrameAligner."
    )


class _Candidate(ClassifierMixin, CachedParamNamesMixin, BaseEstimator):
    """One candidate of the search: frame + representation + kernel logistic regression.

    Its parameters are plain scalars, so the search's ``cv_results_`` is readable and every
    setting is a fresh pipeline whose set kernels share their Gram matrices across the inner
    folds through the kernel cache (the folds are views of one dataset).
    """

    def __init__(
        self,
        frame="given",
        representation="bhattacharyya",
        sigma_p=0.01,
        sigma_n=0.1,
        gamma=1.0,
        C=10.0,
    ):
        self.frame = frame
        self.representation = representation
        self.sigma_p = sigma_p
        self.sigma_n = sigma_n
        self.gamma = gamma
        self.C = C

    def __sklearn_tags__(self):
        tags = super().__sklearn_tags__()
        tags.input_tags.two_d_array = False
        tags.input_tags.three_d_array = True
        return tags

    def build(self):
        """The unfitted pipeline this candidate stands for."""
        rep = self.representation
        steps = []
        aligner = _frame_aligner(self.frame)
        if aligner is not None:
            steps.append(("frame", aligner))
        if rep == "summary":
            steps += [
                ("features", ContactSummaryFeatures()),
                ("scale", StandardScaler()),
            ]
            # gamma per standardised feature, as in ContactMomentsKernel: divided by the
            # number of features when the model is fitted (see fit)
            clf = KernelLogisticRegression(C=self.C, kernel="rbf")
        else:
            bhat = BhattacharyyaKernel(sigma_p=self.sigma_p, sigma_n=self.sigma_n)
            if rep == "bhattacharyya":
                kernel = bhat
            elif rep == "bhattacharyya_moments":
                kernel = ProductKernel(bhat, ContactMomentsKernel(gamma=self.gamma))
            elif rep == "bhattacharyya_count":
                kernel = ProductKernel(bhat, ContactCountKernel(gamma=self.gamma))
            else:
                raise ValueError(
                    f"Unknown representation {rep!r}: use one of {list(_REPRESENTATIONS)}."
                )
            steps.append(("kernel", kernel))
            clf = KernelLogisticRegression(C=self.C, kernel="precomputed")
        steps.append(("clf", clf))
        return Pipeline(steps)

    def pipeline(self, n_features):
        """The unfitted pipeline for contacts with ``n_features`` dimensions.

        ``gamma`` of the summary representation is per standardised feature, so it is
        divided by the number of summary features of ``d = n_features``.
        """
        model = self.build()
        if self.representation == "summary":
            n_out = _n_summary_features(n_features)
            model.set_params(clf__kernel_params={"gamma": float(self.gamma) / n_out})
        return model

    def fit(self, X, y):
        X = check_contact_sets(X)
        self.model_ = self.pipeline(X.n_features).fit(X, y)
        self.classes_ = self.model_.classes_
        return self

    def decision_function(self, X):
        return self.model_.decision_function(X)

    def predict(self, X):
        return self.model_.predict(X)

    def predict_proba(self, X):
        return self.model_.predict_proba(X)


def _n_summary_features(n_features):
    """Number of :class:`~skcontact.ContactSummaryFeatures` outputs for ``d = n_features``."""
    one = check_contact_sets([np.zeros((1, n_features))])
    return len(ContactSummaryFeatures().fit(one).get_feature_names_out())


def _lean_pipeline(representation, n_summary_features):
    """The candidate pipeline without its frame step and the map from a candidate to its keys.

    Returns ``(pipeline, to_keys)``: ``to_keys(params)`` turns a candidate's scalar parameters
    into the pipeline's parameters, exactly the model :meth:`_Candidate.fit` builds.
    """
    model = _Candidate(representation=representation).build()
    if representation == "summary":

        def to_keys(p):
            return {
                "clf__C": p["C"],
                "clf__kernel_params": {"gamma": float(p["gamma"]) / n_summary_features},
            }

    elif representation == "bhattacharyya":

        def to_keys(p):
            return {
                "kernel__sigma_p": p["sigma_p"],
                "kernel__sigma_n": p["sigma_n"],
                "clf__C": p["C"],
            }

    else:

        def to_keys(p):
            return {
                "kernel__k1__sigma_p": p["sigma_p"],
                "kernel__k1__sigma_n": p["sigma_n"],
                "kernel__k2__gamma": p["gamma"],
                "clf__C": p["C"],
            }

    return model, to_keys


def _product_scores(X, y, candidates, folds, n_jobs=None):
    """Inner-CV accuracies of Bhattacharyya x moments candidates, sharing the Bhattacharyya Gram.

    The moments kernel standardises with the training sets' statistics, so its values are
    recomputed per fold (cheap: one moment vector per set); the Bhattacharyya factor is exact
    per pair, so its Gram matrix on ``X`` is computed once per ``(sigma_p, sigma_n)`` and
    sliced. The products are bitwise what ``ProductKernel.fit(X[train]).transform(...)``
    returns, so the scores equal the pipeline's.

    Returns ``(scores, fit_times, score_times)``, each of shape (n_candidates, n_folds).
    """
    shape = (len(candidates), len(folds))
    scores, fit_times, score_times = np.empty(shape), np.empty(shape), np.empty(shape)
    by_bhat = {}
    for c, p in enumerate(candidates):
        by_bhat.setdefault((p["sigma_p"], p["sigma_n"]), {}).setdefault(p["gamma"], []).append(c)

    def run(task):
        B, gamma, idx, f, share = task
        tr, te = folds[f]
        start = time.perf_counter()
        moments = ContactMomentsKernel(gamma=gamma)
        M_tr = np.asarray(moments.fit_transform(X[tr]), dtype=np.float64)
        M_te = np.asarray(moments.transform(X[te]), dtype=np.float64)
        K_tr = B[np.ix_(tr, tr)] * M_tr
        K_te = B[np.ix_(te, tr)] * M_te
        shared = (time.perf_counter() - start) / len(idx) + share

        def fit(c, _f):
            clf = KernelLogisticRegression(C=candidates[c]["C"], kernel="precomputed")
            return clf.fit(K_tr, y[tr])

        def score(clf, _c, _f):
            return float(np.average(clf.predict(K_te) == y[te]))

        # a failed fit (e.g. a grouped inner fold left with one class) scores NaN with a
        # FitFailedWarning, as in the other representations' search
        return [_fit_and_score(fit, score, c, f, candidates[c], shared, None)[:5] for c in idx]

    tasks = []
    for (sigma_p, sigma_n), by_gamma in by_bhat.items():
        start = time.perf_counter()
        bhat = BhattacharyyaKernel(sigma_p=sigma_p, sigma_n=sigma_n)
        B = np.asarray(bhat.fit_transform(X), dtype=np.float64)
        n_fits = sum(len(idx) for idx in by_gamma.values()) * len(folds)
        share = (time.perf_counter() - start) / n_fits
        for gamma, idx in by_gamma.items():
            tasks += [(B, gamma, idx, f, share) for f in range(len(folds))]
    for out in _run_fit_tasks(run, tasks, n_jobs, folds):
        for c, f, score, fit_time, score_time in out:
            scores[c, f], fit_times[c, f], score_times[c, f] = score, fit_time, score_time
    return scores, fit_times, score_times


def _select(params, means, n_samples):
    """Index of the selected candidate: the most preferred one within one standard error.

    The best mean score ``p`` over all candidates has a binomial standard error
    ``sqrt(p (1 - p) / n_samples)`` (each set is scored once per repeat of the inner
    folds). Among the candidates whose mean is within one standard error of ``p``, the one
    selected is the first by

    1. frame: any frame from the metadata (or a ``ContactFrameAligner``) before the
       contacts as given (``"given"``), when the search has both;
    2. representation, in :data:`_REPRESENTATIONS` order (simplest first);
    3. the higher mean score;
    4. the first in grid order.

    On small training sets the inner scores are too noisy to prefer a richer
    representation, or the raw frame over an interaction frame, for a smaller gain: with
    30 sets the world frame of a stacking scene can win the inner search by chance and
    lose 20 points on new scenes.
    """
    finite = np.where(np.isnan(means), -np.inf, means)
    best = int(np.argmax(finite))
    if not np.isfinite(finite[best]):
        return best
    p = float(np.clip(finite[best], 0.0, 1.0))
    tolerance = _SE_FACTOR * np.sqrt(p * (1.0 - p) / n_samples)
    rank = {rep: r for r, rep in enumerate(_REPRESENTATIONS)}
    frames_differ = len({_frame_key(q["frame"]) for q in params}) > 1
    within = np.flatnonzero(finite >= finite[best] - tolerance)

    def preference(i):
        given = frames_differ and _frame_key(params[i]["frame"]) == "given"
        return (given, rank[params[i]["representation"]], -finite[i], i)

    return int(min(within, key=preference))


def _vote_members(params, means, n_samples):
    """Indices of the soft vote's members: each representation's selected candidate.

    Within each representation, :func:`_select` picks the candidate (its frame preference and
    one-standard-error rule included); the representations whose pick has a mean within
    ``_VOTE_SE_FACTOR`` binomial standard errors of the best pick's vote, in the order of
    ``params``. A representation far behind the others would only dilute the vote. Empty
    when every candidate's score is NaN (the fit then keeps the rule's single choice).
    """
    picks = []
    for rep in dict.fromkeys(p["representation"] for p in params):
        idx = np.array([i for i, p in enumerate(params) if p["representation"] == rep])
        if np.all(np.isnan(means[idx])):
            continue
        picks.append(int(idx[_select([params[i] for i in idx], means[idx], n_samples)]))
    if not picks:
        return []
    scores = np.asarray(means)[picks]
    p = float(np.clip(scores.max(), 0.0, 1.0))
    tolerance = _VOTE_SE_FACTOR * np.sqrt(p * (1.0 - p) / n_samples)
    return [i for i, s in zip(picks, scores) if s >= scores.max() - tolerance]


def _frame_key(frame):
    """A hashable name of a frame candidate (an aligner by identity)."""
    return frame if isinstance(frame, str) else ("aligner", id(frame))


def _duplicate_groups(X):
    """Group ids of identical contact sets (same contacts and metadata), or None if all differ.

    Training sets drawn with replacement (the paper's protocol) repeat sets; an inner split
    that puts copies of one set on both sides scores memorisation, which favours the
    narrowest kernels. Grouping the copies keeps each set on one side.
    """
    keys = sorted(X.metadata)
    meta = {k: np.ascontiguousarray(X.metadata[k]) for k in keys}
    ids, groups = {}, np.empty(len(X), dtype=np.int64)
    for i, x in enumerate(X):
        x = np.ascontiguousarray(x)
        key = (x.shape, x.tobytes(), *(meta[k][i].tobytes() for k in keys))
        groups[i] = ids.setdefault(key, len(ids))
    return None if len(ids) == len(X) else groups


def _grid_search_scores(X, y, candidates, folds):
    """The candidates' scores by a plain ``GridSearchCV`` over :class:`_Candidate`."""
    search = GridSearchCV(
        _Candidate(),
        [{k: [v] for k, v in p.items()} for p in candidates],
        cv=folds,
        refit=False,
        error_score="raise",
    ).fit(X, y)
    res = search.cv_results_

    def columns(name):
        return np.column_stack([res[f"split{k}_{name}"] for k in range(len(folds))])

    def tiled(name):
        return np.tile(res[name][:, None], len(folds))

    return _FoldScoresLike(columns("test_score"), tiled("mean_fit_time"), tiled("mean_score_time"))


class _FoldScoresLike:
    """Scores and times of :func:`_grid_search_scores`, shaped like the lean search's."""

    def __init__(self, scores, fit_times, score_times):
        self.scores, self.fit_times, self.score_times = scores, fit_times, score_times


def _results_table(params, scores, fit_times, score_times):
    """A ``GridSearchCV``-style ``cv_results_`` dict from per-candidate, per-fold arrays."""
    n_candidates, n_folds = scores.shape
    results = {"params": list(params)}
    for key in dict.fromkeys(k for p in params for k in p):
        column = np.ma.MaskedArray(np.empty(n_candidates, dtype=object), mask=True)
        for i, p in enumerate(params):
            if key in p:
                column[i] = p[key]
        results[f"param_{key}"] = column
    for k in range(n_folds):
        results[f"split{k}_test_score"] = scores[:, k].copy()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # all-NaN rows
        means = scores.mean(axis=1)
        results["mean_test_score"] = means
        results["std_test_score"] = scores.std(axis=1)
    # GridSearchCV's ranking: "min" ranks of the means, NaN below every score
    filled = np.where(
        np.isnan(means), np.nanmin(means) - 1 if np.any(~np.isnan(means)) else 0, means
    )
    results["rank_test_score"] = rankdata(-filled, method="min").astype(np.int32)
    for name, arr in (("fit", fit_times), ("score", score_times)):
        results[f"mean_{name}_time"] = arr.mean(axis=1)
        results[f"std_{name}_time"] = arr.std(axis=1)
    return results


def contact_spread(X, n_position_dims=3):
    """Typical spread of the contact positions within one set (metres).

    The median over the sets with at least two contacts of ``sqrt(mean_k var_k)``, the
    root-mean variance of the position coordinates of the set's contacts; it does not
    depend on the frame (a rigid motion of a set leaves it unchanged).

    Parameters
    ----------
    X : ContactSets, list of (n_i, d) arrays, or NaN-padded (n_samples, max_n, d) array
        Contact sets.
    n_position_dims : int, default=3
        Number of leading position columns (all columns when ``d`` is smaller).

    Returns
    -------
    spread : float
        The median spread; 0.02 (2 cm) when no set has two contacts or all spreads are 0.

    Examples
    --------
    >>> import numpy as np
    >>> from skcontact.classifier import contact_spread
    >>> contact_spread([np.array([[0.0, 0, 0], [0.06, 0, 0]])])
    0.01732...
    """
    X = check_contact_sets(X)
    k = min(n_position_dims, X.n_features)
    spreads = [np.sqrt(x[:, :k].var(axis=0).mean()) for x in X if len(x) >= 2]
    spreads = [s for s in spreads if s > 0]
    if not spreads:
        return _DEFAULT_SPREAD
    return float(np.median(spreads))


def default_param_grid(representation, spread, n_features):
    """The documented default grid of one representation, scaled to the data.

    Parameters
    ----------
    representation : str
        One of ``"bhattacharyya"``, ``"bhattacharyya_moments"``, ``"bhattacharyya_count"``,
        ``"summary"``.
    spread : float
        Typical within-set spread of the contact positions (:func:`contact_spread`).
    n_features : int
        Number of features per contact ``d``; with ``d <= 3`` there are no normal
        dimensions and ``sigma_n`` is not searched.

    Returns
    -------
    grid : dict of str to list
        Values of ``sigma_p``, ``sigma_n``, ``gamma`` and ``C`` as applicable.

    Examples
    --------
    >>> from skcontact.classifier import default_param_grid
    >>> default_param_grid("bhattacharyya_count", 0.02, 6)["sigma_p"]
    [0.03, 0.08]
    """
    if representation not in _REPRESENTATIONS:
        raise ValueError(
            f"Unknown representation {representation!r}: use one of {list(_REPRESENTATIONS)}."
        )
    if representation == "summary":
        return {"gamma": list(_GAMMA["summary"]), "C": list(_C["summary"])}
    key = "bhattacharyya" if representation == "bhattacharyya" else "product"
    grid = {
        "sigma_p": [float(spread * f) for f in _SIGMA_P_FACTORS[key]],
        "sigma_n": list(_SIGMA_N[key]) if n_features > 3 else [0.1],
    }
    if representation != "bhattacharyya":
        grid["gamma"] = list(_GAMMA[representation])
    grid["C"] = list(_C["kernel"])
    return grid


class ContactClassifierCV(ClassifierMixin, CachedParamNamesMixin, BaseEstimator):
    """Classifier of contact sets that chooses its representation, frame and grid by CV.

    ``fit(X, y)`` runs one cross-validated search *on the training data only* over

    - the **representation**: the Bhattacharyya kernel (``"bhattacharyya"``), its products
      with :class:`~skcontact.kernels.ContactMomentsKernel` (``"bhattacharyya_moments"``) and
      :class:`~skcontact.kernels.ContactCountKernel` (``"bhattacharyya_count"``), each with
      :class:`~skcontact.linear_model.KernelLogisticRegression`, and the simple baseline
      (``"summary"``: :class:`~skcontact.ContactSummaryFeatures`, standardised, with an RBF
      kernel logistic regression);
    - the **frame**, where the metadata of ``X`` allows it (see ``frames``);
    - the **hyperparameters**, on default grids scaled to the data (see Notes),

    then refits the selected candidate on all of ``X``. The exhaustive search aligns each
    frame once and computes each kernel setting's Gram matrix once on ``X``, sliced for the
    inner folds, so it costs about one Gram matrix per setting; its scores are those of
    :class:`~sklearn.model_selection.GridSearchCV` over the same candidates and folds. The
    selection prefers the simplest representation within one standard error, and by default
    the representations that score alike vote (see Notes).

    Parameters
    ----------
    representations : sequence of str, default=("bhattacharyya", "bhattacharyya_moments", \
"bhattacharyya_count", "summary")
        The candidate representations.
    frames : "auto" or sequence of (str or ContactFrameAligner), default="auto"
        The candidate frames. ``"given"``: the contacts as passed; ``"full"``: the full pose
        from metadata ``origin`` and ``rotation`` (e.g. the hand frame); ``"axis"``: the
        interaction frame from metadata ``origin`` and ``axis`` (paper Section 2.2);
        ``"object"``: the interaction frame from metadata ``object_origin`` and ``axis``; or
        any :class:`~skcontact.ContactFrameAligner`. ``"auto"``: ``"given"`` plus every
        named frame whose metadata ``X`` carries (only for ``d`` in 3, 6, 9, the layouts the
        aligner knows), where ``"object"`` replaces ``"axis"`` when both are possible (an
        ``object_origin`` entry says which origin the interaction frame is meant for, as in
        :func:`~skcontact.datasets.make_lifting`, whose ``origin`` is the hand's). No other
        metadata is ever read.
    param_grid : dict of str to dict, default=None
        Per representation, a grid replacing its default, e.g.
        ``{"bhattacharyya": {"sigma_p": [0.01, 0.05], "sigma_n": [0.3], "C": [100.0]}}``
        (keys ``sigma_p``, ``sigma_n``, ``gamma``, ``C``; ``gamma`` of ``"summary"`` is per
        standardised feature). Entries for representations not searched are ignored.
    search : {"grid", "halving"}, default="grid"
        Exhaustive search (every candidate on every inner fold, the first-step outputs
        shared; with a ``scoring`` other than None it runs as
        :class:`~sklearn.model_selection.GridSearchCV`), or successive
        halving over training-set size
        (:class:`~sklearn.model_selection.HalvingGridSearchCV`, ``factor=3``), several times
        cheaper for large ``n`` (a few hundred sets and more); the exhaustive grid is used
        when ``X`` is too small for two halving rounds (``n < 6 x n_splits x n_classes``).
    cv : int or cross-validation generator, default=3
        Inner cross-validation. An int ``k`` gives ``StratifiedKFold(min(k, c),
        shuffle=True)`` with ``c`` the smallest class count, or, when ``X`` repeats sets
        (identical contacts and metadata, as in training sets drawn with replacement),
        ``StratifiedGroupKFold`` keeping the copies of a set on one side of every split
        (a copy on both sides would reward memorisation); with ``c = 1`` there is no
        search: the first representation and frame are fitted at the middle value of each
        grid, with a warning (``best_score_`` is NaN, ``cv_results_`` empty, ``search_``
        None).
    n_repeats : "auto" or int, default="auto"
        Repeats of the inner folds in the exhaustive search with an int ``cv`` (repeat ``r``
        shuffles with ``random_state + r``; the scores are averaged over all folds of all
        repeats). ``"auto"``: ``ceil(150 / n)`` repeats, at most 5 (5 at 30 training sets,
        2 at 100, 1 from 150 on): on a small set the accuracy of one split is coarse and
        depends on the split, and repeats are cheap there. ``search="halving"``, a custom
        ``scoring`` and a splitter ``cv`` use one pass of the folds.
    ensemble : bool, default=True
        Return a soft vote of the representations instead of one candidate (exhaustive
        search with accuracy scoring only): each representation's selected candidate whose
        mean inner score is within two standard errors of the best of them votes, and the
        vote averages their probabilities (see Notes). False: the one candidate of the
        selection rule (``best_params_``).
    scoring : str or callable, default=None
        Selection score (None: accuracy, with the one-standard-error rule of the Notes; any
        other score selects the best mean, as ``GridSearchCV``).
    n_jobs : int, default=None
        Parallel (candidate, fold) fits of the exhaustive search, on threads (the kernel
        cache and the shared Gram matrices stay in one process); the processes of joblib for
        ``search="halving"`` or a custom ``scoring``.
    random_state : int, RandomState instance or None, default=None
        Shuffling of the inner folds and the subsamples of ``search="halving"``.

    Attributes
    ----------
    best_params_ : dict
        The ``frame``, ``representation`` and hyperparameters of the candidate the selection
        rule picks (the model itself with ``ensemble=False``).
    best_score_ : float
        Mean inner cross-validation score of that candidate (not always the highest in
        ``cv_results_``: see the selection rule in the Notes; the vote's own score is not
        estimated, which would need another round of inner fits).
    vote_params_ : list of dict
        The parameters of the members of the soft vote, in the style of ``best_params_``, one
        per voting representation; ``[best_params_]`` when fewer than two representations
        vote (``best_estimator_`` is then the rule's single choice, as with
        ``ensemble=False``).
    best_estimator_ : sklearn.pipeline.Pipeline or sklearn.ensemble.VotingClassifier
        The model, refitted on all of ``X``: a pipeline (frame aligner if any, kernel or
        features, classifier), or, when more than one representation votes, a soft
        :class:`~sklearn.ensemble.VotingClassifier` of such pipelines named by their
        representation.
    cv_results_ : dict of ndarray
        In the style of ``GridSearchCV.cv_results_``, one entry per candidate: ``params``
        (list of dict), masked columns ``param_frame``, ``param_representation``,
        ``param_sigma_p``, ``param_sigma_n``, ``param_gamma``, ``param_C``,
        ``split{k}_test_score``, ``mean_test_score``, ``std_test_score``,
        ``rank_test_score`` (rank of the mean), ``mean_fit_time``, ``std_fit_time``,
        ``mean_score_time`` and ``std_score_time`` (seconds; the shared first-step time is
        divided among the fits that use it).
    search_ : HalvingGridSearchCV, GridSearchCV or None
        The fitted scikit-learn search for ``search="halving"`` or a custom ``scoring``;
        None for the exhaustive search (and without a search).
    contact_spread_ : float
        The within-set spread of the training contacts the default grids were scaled by.
    frames_ : list
        The candidate frames searched.
    classes_ : ndarray
        Class labels.
    n_features_in_ : int
        Number of features per contact ``d``.

    See Also
    --------
    skcontact.model_selection.contact_learning_curve : Score it with the paper's protocol.

    Notes
    -----
    **Default grids** (:func:`skcontact.classifier.default_param_grid`), with ``s`` the
    median within-set spread of the contact positions of the training data
    (:func:`skcontact.classifier.contact_spread`, metres):

    - ``"bhattacharyya"``: ``sigma_p`` in ``s x {1, 2.5, 6}``, ``sigma_n`` in
      ``{0.1, 0.3, 1}``, ``C`` in ``{10, 1000}`` (18 settings);
    - the two products: ``sigma_p`` in ``s x {1.5, 4}``, ``sigma_n`` in ``{0.1, 0.5}``,
      ``gamma`` in ``{0.3, 1, 3}`` (moments) or ``{0.5, 2, 8}`` (count), ``C`` in ``{10, 1000}``
      (24 settings each);
    - ``"summary"``: ``gamma`` in ``{0.3, 1, 3}`` per standardised feature, ``C`` in
      ``{1, 10, 100}`` (9 settings).

    The ``sigma_p`` factors span ``s`` to ``6 s``: on the bundled datasets (``s`` from about
    6 mm for stacking to 26 mm for grasping) that covers the paper's ISO range of 5 mm to
    15 cm, and no setting is below the typical spread (smaller ones overfit small sets).

    ``sigma_n`` is searched only when the contacts have normal dimensions (``d > 3``). The
    grid is repeated for every candidate frame. Small grids on purpose: on 30-300 training
    sets, every extra setting is another chance for the inner search to overfit its folds.

    **Selection rule** of the exhaustive search with accuracy scoring (``search="halving"``
    and a custom ``scoring`` take the best mean, as scikit-learn's searches do). With ``p``
    the best mean inner score and ``n`` the number of training sets, the candidates whose
    mean is at least ``p - sqrt(p (1 - p) / n)`` (one binomial standard error) are
    acceptable, and the one selected is the first by: a frame from the metadata (or an
    aligner) before the contacts as given, when both are searched; the representation in
    the order above; the higher mean; the first in ``cv_results_`` order. A richer
    representation, or the contacts as given over an interaction frame, must beat the
    alternative by more than the inner-CV noise: the interaction frame is what the
    paper's kernel is built for (Section 2.2), and with 30 training sets the world frame
    of a stacking scene wins the inner search by chance often enough to cost points.

    **Soft vote** (``ensemble=True``, the exhaustive search with accuracy scoring). The rule
    above is applied within each representation; the representations whose pick scores at
    least ``q - 2 sqrt(q (1 - q) / n)``, with ``q`` the best pick's mean, vote, and the model
    averages their predicted probabilities (``VotingClassifier(voting="soft")``). The set
    kernel and the summary features err on different sets, and on 30-300 training sets the
    inner search cannot tell which will do better on new data. On the bundled datasets
    (``benchmarks/bench_recommended.py``) the vote was at or above the summary-feature SVM
    at every training-set size, where the single choice fell up to 2 points below it. The
    decision function of a vote is the log-odds of its probability (binary) or the log of
    its probabilities (multiclass).

    **Honest selection.** Only ``X``, ``y`` and the frame metadata named above enter the
    search; the cache shares Gram entries between views of one dataset but never changes a
    value, so fitting on a view of a larger dataset gives the same model as fitting on a copy.

    Examples
    --------
    >>> import numpy as np
    >>> from skcontact import ContactClassifierCV
    >>> rng = np.random.default_rng(0)
    >>> X = [rng.normal(scale=0.01, size=(n, 3)) for n in [2, 3] * 6 + [6, 7] * 6]
    >>> y = np.array([0] * 12 + [1] * 12)
    >>> clf = ContactClassifierCV(representations=["bhattacharyya_count"], random_state=0)
    >>> clf.fit(X, y).best_params_["representation"]
    'bhattacharyya_count'
    >>> clf.predict(X[:2]).tolist(), clf.predict_proba(X[:2]).shape
    ([0, 0], (2, 2))
    """

    _parameter_constraints: ClassVar[dict] = {
        "representations": [list, tuple],
        "frames": [StrOptions({"auto"}), list, tuple],
        "param_grid": [dict, None],
        "search": [StrOptions({"grid", "halving"})],
        "cv": ["cv_object"],
        "scoring": [str, callable, None],
        "n_repeats": [StrOptions({"auto"}), Interval(numbers.Integral, 1, None, closed="left")],
        "ensemble": ["boolean"],
        "n_jobs": [Interval(numbers.Integral, None, None, closed="neither"), None],
        "random_state": ["random_state"],
    }

    def __init__(
        self,
        representations=_REPRESENTATIONS,
        frames="auto",
        *,
        param_grid=None,
        search="grid",
        cv=3,
        n_repeats="auto",
        ensemble=True,
        scoring=None,
        n_jobs=None,
        random_state=None,
    ):
        self.representations = representations
        self.frames = frames
        self.param_grid = param_grid
        self.search = search
        self.cv = cv
        self.n_repeats = n_repeats
        self.ensemble = ensemble
        self.scoring = scoring
        self.n_jobs = n_jobs
        self.random_state = random_state

    def __sklearn_tags__(self):
        tags = super().__sklearn_tags__()
        tags.input_tags.two_d_array = False
        tags.input_tags.three_d_array = True
        return tags

    # ------------------------------------------------------------------ candidates
    def _candidate_frames(self, X):
        if isinstance(self.frames, str):
            if X.n_features not in (3, 6, 9):
                return ["given"]
            frames = [
                name for name, keys in _FRAME_KEYS.items() if all(k in X.metadata for k in keys)
            ]
            if "object" in frames and "axis" in frames:
                # an explicit object origin says which origin the interaction frame is for
                frames.remove("axis")
            return frames
        frames = list(self.frames)
        if not frames:
            raise ValueError("frames is empty: pass 'auto' or at least one frame.")
        for f in frames:
            if isinstance(f, str):
                if f not in _FRAME_KEYS:
                    raise ValueError(
                        f"Unknown frame {f!r} in frames: use one of {sorted(_FRAME_KEYS)} or "
                        "a ContactFrameAligner."
                    )
                missing = [k for k in _FRAME_KEYS[f] if k not in X.metadata]
                if missing:
                    raise ValueError(
                        f"frames contains {f!r}, which needs metadata {missing} that X lacks "
                        f"(available: {sorted(X.metadata)}); drop it or use frames='auto'."
                    )
            elif not isinstance(f, ContactFrameAligner):
                raise TypeError(
                    "frames must hold frame names or ContactFrameAligner instances, got "
                    f"{type(f).__name__}."
                )
        return frames

    def _grids(self, X, frames):
        reps = list(self.representations)
        if not reps:
            raise ValueError("representations is empty: pass at least one representation.")
        unknown = [r for r in reps if r not in _REPRESENTATIONS]
        if unknown:
            raise ValueError(
                f"Unknown representations {unknown}: use names from {list(_REPRESENTATIONS)}."
            )
        custom = self.param_grid or {}
        bad = [r for r in custom if r not in _REPRESENTATIONS]
        if bad:
            raise ValueError(
                f"param_grid has entries {bad} that are not representations; use names from "
                f"{list(_REPRESENTATIONS)}."
            )
        grids = []
        for rep in reps:
            grid = custom.get(rep) or default_param_grid(rep, self.contact_spread_, X.n_features)
            extra = set(grid) - {"sigma_p", "sigma_n", "gamma", "C"}
            if extra:
                raise ValueError(
                    f"param_grid[{rep!r}] has unknown keys {sorted(extra)}; use sigma_p, "
                    "sigma_n, gamma, C."
                )
            grids.append(
                {
                    "frame": list(frames),
                    "representation": [rep],
                    **{k: list(v) for k, v in grid.items()},
                }
            )
        return grids

    def _inner_cv(self, y, groups=None, random_state="self"):
        """The inner splitter and the groups to split by (None: plain stratified folds).

        ``random_state`` shuffles the folds; ``"self"`` takes ``self.random_state``.
        """
        if not isinstance(self.cv, numbers.Integral):
            return self.cv, None
        if isinstance(random_state, str):
            random_state = self.random_state
        _, counts = np.unique(y, return_counts=True)
        n_splits = int(min(self.cv, counts.min()))
        if groups is not None:
            # each class needs a group per fold, or a fold would miss the class
            distinct = min(np.unique(groups[y == c]).size for c in np.unique(y))
            if distinct >= n_splits:
                splitter = StratifiedGroupKFold(
                    n_splits=n_splits, shuffle=True, random_state=random_state
                )
                return splitter, groups
        splitter = StratifiedKFold(n_splits=n_splits, shuffle=True, random_state=random_state)
        return splitter, None

    def _n_repeats(self, n_samples):
        """Number of repeats of the inner folds of the exhaustive search."""
        if not isinstance(self.cv, numbers.Integral):
            return 1
        if self.n_repeats == "auto":
            return int(min(_MAX_REPEATS, max(1, np.ceil(_REPEAT_SETS / n_samples))))
        return int(self.n_repeats)

    def _repeated_folds(self, X, y, inner, groups, all_groups):
        """The inner folds of every repeat: repeat ``r`` shuffles with ``random_state + r``."""
        folds = list(inner.split(X, y, groups))
        rs = self.random_state
        for r in range(1, self._n_repeats(len(y))):
            # None shuffles afresh and a RandomState instance advances between repeats
            seed = (rs + r) % 2**32 if isinstance(rs, numbers.Integral) else rs
            splitter, split_groups = self._inner_cv(y, all_groups, random_state=seed)
            folds += list(splitter.split(X, y, split_groups))
        return folds

    # ------------------------------------------------------------------ API
    @_fit_context(prefer_skip_nested_validation=True)
    def fit(self, X, y):
        """Select the representation, frame and hyperparameters by CV, then refit.

        Parameters
        ----------
        X : ContactSets, list of (n_i, d) arrays, or NaN-padded (n_samples, max_n, d) array
            Training contact sets (with frame metadata, if any, on a ``ContactSets``).
        y : array-like of shape (n_samples,)
            Class labels.

        Returns
        -------
        self : ContactClassifierCV
            The fitted classifier.
        """
        X = check_contact_sets(X, ensure_non_empty=True)
        y = column_or_1d(y, warn=True)
        if len(y) != len(X):
            raise ValueError(f"X has {len(X)} contact sets but y has {len(y)} labels.")
        check_classification_targets(y)
        if np.unique(y).size < 2:
            raise ValueError("y has a single class; a classifier needs at least two.")
        self.n_features_in_ = X.n_features
        self.contact_spread_ = contact_spread(X)
        self.frames_ = self._candidate_frames(X)
        grids = self._grids(X, self.frames_)
        _, counts = np.unique(y, return_counts=True)
        if isinstance(self.cv, numbers.Integral) and counts.min() < 2:
            return self._fit_without_search(X, y, grids[0], counts.min())
        all_groups = _duplicate_groups(X) if isinstance(self.cv, numbers.Integral) else None
        inner, groups = self._inner_cv(y, all_groups)
        inner = check_cv(inner, y, classifier=True)
        n_splits = inner.get_n_splits(X, y, groups)
        # HalvingGridSearchCV starts from 2 * n_splits * n_classes sets and needs at least
        # two rounds (factor 3) to save anything; below that the exhaustive grid is used
        too_small = len(X) < 3 * 2 * n_splits * counts.size
        if (self.search == "grid" or too_small) and self.scoring is None:
            self.search_ = None
            folds = self._repeated_folds(X, y, inner, groups, all_groups)
            params, scores, fit_times, score_times = self._lean_search(X, y, grids, folds)
            self.cv_results_ = _results_table(params, scores, fit_times, score_times)
            means = self.cv_results_["mean_test_score"]
            best_index = _select(params, means, len(y))
            best, best_score = params[best_index], float(means[best_index])
            members = _vote_members(params, means, len(y)) if self.ensemble else []
            if len(members) < 2:
                # one voter: the rule's single choice (the same model as ensemble=False)
                members = [best_index]
                best_model = _Candidate(**best).fit(X, y).model_
            else:
                best_model = VotingClassifier(
                    [
                        (
                            params[i]["representation"],
                            _Candidate(**params[i]).pipeline(X.n_features),
                        )
                        for i in members
                    ],
                    voting="soft",
                ).fit(X, y)
            vote = [params[i] for i in members]
        else:
            common = dict(
                scoring=self.scoring, cv=inner, n_jobs=self.n_jobs, refit=True, error_score="raise"
            )
            if self.search == "grid" or too_small:
                search = GridSearchCV(_Candidate(), grids, **common)
            else:
                # imported here: the experimental flag must not run at `import skcontact`
                from sklearn.experimental import enable_halving_search_cv  # noqa: F401
                from sklearn.model_selection import HalvingGridSearchCV

                search = HalvingGridSearchCV(
                    _Candidate(), grids, factor=3, random_state=self.random_state, **common
                )
            search.fit(X, y, groups=groups)
            self.search_ = search
            self.cv_results_ = search.cv_results_
            best, best_score = search.best_params_, search.best_score_
            best_model = search.best_estimator_.model_
            vote = [best]
        self.best_params_ = self._public_params(best, X.n_features)
        self.vote_params_ = [self._public_params(p, X.n_features) for p in vote]
        self.best_score_ = best_score
        self.best_estimator_ = best_model
        self.classes_ = self.best_estimator_.classes_
        return self

    def _public_params(self, candidate, n_features):
        """A candidate's frame, representation and the hyperparameters its grid searches."""
        rep = candidate["representation"]
        keep = default_param_grid(rep, 1.0, n_features)
        if self.param_grid and rep in self.param_grid:
            keep = self.param_grid[rep]
        return {
            "frame": candidate["frame"],
            "representation": rep,
            **{k: candidate[k] for k in ("sigma_p", "sigma_n", "gamma", "C") if k in keep},
        }

    def _lean_search(self, X, y, grids, folds):
        """Every candidate's inner-CV scores, each frame aligned once, each Gram computed once.

        The candidates and their order are ``GridSearchCV``'s over :class:`_Candidate`
        (``ParameterGrid(grids)``), and so are the scores: the frame aligners learn nothing
        from the sets they are fitted on (they read each set's own metadata), so aligning
        all of ``X`` once and slicing gives every fold the sets ``GridSearchCV`` would give
        it; the set kernels are exact per pair (their Gram on ``X``, sliced, is the fold's)
        and the moments kernel, standardised on the training sets, is recomputed per fold.
        """
        params = list(ParameterGrid(grids))
        shape = (len(params), len(folds))
        scores, fit_times, score_times = np.empty(shape), np.empty(shape), np.empty(shape)
        groups = {}
        for i, p in enumerate(params):
            f = next(j for j, fr in enumerate(self.frames_) if fr is p["frame"] or fr == p["frame"])
            groups.setdefault((f, p["representation"]), []).append(i)
        n_summary = _n_summary_features(X.n_features)
        aligned = {}
        for (f, rep), idx in groups.items():
            if f not in aligned:
                aligner = _frame_aligner(self.frames_[f])
                aligned[f] = X if aligner is None else aligner.fit(X).transform(X)
            Xf, cands = aligned[f], [params[i] for i in idx]
            if rep == "bhattacharyya_moments":
                result = _product_scores(Xf, y, cands, folds, n_jobs=self.n_jobs)
            else:
                model, to_keys = _lean_pipeline(rep, n_summary)
                lean = _shared_first_step_scores(
                    model, Xf, y, [to_keys(p) for p in cands], folds, n_jobs=self.n_jobs
                )
                if lean is None:
                    # a first-step setting failed: GridSearchCV reports (raises) it as usual
                    lean = _grid_search_scores(X, y, cands, folds)
                result = lean.scores, lean.fit_times, lean.score_times
            for out, arr in zip((scores, fit_times, score_times), result):
                out[idx] = arr
        return params, scores, fit_times, score_times

    def _fit_without_search(self, X, y, grid, smallest):
        # A class with a single training set cannot be on both sides of an inner split
        # (this happens in the paper's protocol at 5-10 drawn sets): fit the first candidate
        # at the middle of its grid instead of failing.
        warnings.warn(
            f"The smallest class has {smallest} training set(s), too few for the inner "
            "cross-validation; fitting the first representation and frame at the middle of "
            "its grid without a search.",
            UserWarning,
            stacklevel=3,
        )
        params = {k: v[len(v) // 2] for k, v in grid.items()}
        candidate = _Candidate(**params).fit(X, y)
        self.search_ = None
        self.cv_results_ = {}
        keep = ("sigma_p", "sigma_n", "gamma", "C")
        self.best_params_ = {
            "frame": params["frame"],
            "representation": params["representation"],
            **{k: params[k] for k in keep if k in params},
        }
        self.vote_params_ = [self.best_params_]
        self.best_score_ = np.nan
        self.best_estimator_ = candidate.model_
        self.classes_ = self.best_estimator_.classes_
        return self

    def decision_function(self, X):
        """Decision function of the selected classifier.

        Parameters
        ----------
        X : ContactSets, list of (n_i, d) arrays, or NaN-padded (n_samples, max_n, d) array
            Contact sets (with the metadata of the selected frame).

        Returns
        -------
        scores : ndarray of shape (n_samples,) or (n_samples, n_classes)
            As returned by the selected :class:`~skcontact.linear_model.KernelLogisticRegression`;
            for a soft vote the log-odds ``log p_1 - log p_0`` of its probabilities (binary)
            or their logarithms (multiclass), floored at the smallest positive double.
        """
        check_is_fitted(self, "best_estimator_")
        if not isinstance(self.best_estimator_, VotingClassifier):
            return self.best_estimator_.decision_function(X)
        return vote_decision_function(self.best_estimator_.predict_proba(X))

    def predict(self, X):
        """Predict class labels.

        Parameters
        ----------
        X : ContactSets, list of (n_i, d) arrays, or NaN-padded (n_samples, max_n, d) array
            Contact sets (with the metadata of the selected frame).

        Returns
        -------
        labels : ndarray of shape (n_samples,)
            Predicted labels.
        """
        check_is_fitted(self, "best_estimator_")
        return self.best_estimator_.predict(X)

    def predict_proba(self, X):
        """Class probabilities.

        Parameters
        ----------
        X : ContactSets, list of (n_i, d) arrays, or NaN-padded (n_samples, max_n, d) array
            Contact sets (with the metadata of the selected frame).

        Returns
        -------
        proba : ndarray of shape (n_samples, n_classes)
            Probabilities in the order of ``classes_``.
        """
        check_is_fitted(self, "best_estimator_")
        return self.best_estimator_.predict_proba(X)
