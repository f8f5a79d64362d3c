"""The shared-first-step shortcut of the inner grid search.

When every setting of a pipeline's first step declares (through its
:class:`~skcontact._estimator.ContactTags`) that its output can be computed once on the drawn
training set and sliced per inner fold, :func:`_shared_first_step_search` returns the same
selection as ``GridSearchCV`` without recomputing that step per fold and candidate.
"""

import contextlib
import time
import warnings
from traceback import format_exc

import joblib
import numpy as np
from sklearn.base import ClassifierMixin, clone
from sklearn.exceptions import FitFailedWarning
from sklearn.pipeline import Pipeline
from sklearn.utils import _safe_indexing
from threadpoolctl import threadpool_limits

from .._estimator import get_contact_tags
from ..linear_model._blas import _SINGLE_THREAD_BLAS_BELOW, small_problem_blas_limit
from ._lean_fits import lean_fold_fits

#: Fits on training folds smaller than this run serially even with ``n_jobs``: such a fit is
#: mostly Python work (parameter checks, label encoding, slicing) that holds the GIL, and
#: measured on 2 cores two threads were up to 1.3x slower than one. Larger fits spend most of
#: their time in the compiled Newton solver, which releases the GIL.
_THREADED_FIT_MIN_SAMPLES = 200


def _first_step_kind(step):
    """``"pairwise"``, ``"rowwise"`` or ``None``: how a pipeline's first step can be shared.

    Read from the step's declared :class:`~skcontact._estimator.ContactTags`:
    ``"pairwise"`` for a set kernel with ``exact_pairs`` (its values are bitwise deterministic
    per pair, so ``fit(X[a]).transform(X[b])`` equals the slice ``[b][:, a]`` of its Gram
    matrix on ``X``); ``"rowwise"`` for a transformer whose output rows do not depend on the
    rows it was fitted on (e.g. a bag of contacts with a given dictionary).
    """
    tags = get_contact_tags(step)
    if tags.set_kernel and tags.exact_pairs:
        return "pairwise"
    if tags.rowwise:
        return "rowwise"
    return None


def _scores_by_accuracy(model):
    """Whether ``model.score`` is scikit-learn's plain classifier accuracy."""
    final = model.steps[-1][1] if isinstance(model, Pipeline) else model
    return isinstance(final, ClassifierMixin) and type(final).score is ClassifierMixin.score


def _shared_first_step_search(estimator, X, y, candidates, inner, groups):
    """GridSearchCV's selection for a pipeline whose first step can be computed once.

    For every setting of the first step, its output on the whole drawn training set is
    computed once (a Gram matrix, sliced per inner fold, or feature rows); the rest of the
    pipeline is fitted and scored per inner fold exactly as ``GridSearchCV`` does. The inputs
    the later steps see are bitwise the ones ``GridSearchCV`` would give them, so the scores,
    the selected candidate (first best in ``ParameterGrid`` order) and the best score are the
    same; only the repeated first-step work and the search overhead are saved.

    Returns ``(best_index, best_params, best_score)``, or ``None`` when the shortcut does not
    apply (then the caller runs ``GridSearchCV``).
    """
    settings = _first_step_settings(estimator, candidates)
    if settings is None:
        return None  # before splitting: GridSearchCV then gives the splitter the real X
    folds = list(inner.split(np.zeros((len(y), 1)), y, groups))
    result = _shared_first_step_scores(estimator, X, y, candidates, folds, settings=settings)
    if result is None:
        return None
    means = np.average(result.scores, axis=1)
    if np.all(np.isnan(means)):
        best = 0
    else:
        best = int(np.argmax(np.where(np.isnan(means), -np.inf, means)))
    return best, candidates[best], float(means[best])


class _FoldScores:
    """Per-candidate, per-fold test scores and timings of :func:`_shared_first_step_scores`.

    Attributes
    ----------
    scores, fit_times, score_times : ndarray of shape (n_candidates, n_folds)
        The test score (the error score where the fit failed), and the seconds spent fitting
        and scoring the later steps; the first-step output of a setting is computed once and
        its time is shared equally among that setting's fits.
    fit_errors : list of list of (str or None)
        Per candidate and fold, the formatted traceback of a failed fit, else None.
    """

    def __init__(self, scores, fit_times, score_times, fit_errors=None):
        self.scores = scores
        self.fit_times = fit_times
        self.score_times = score_times
        if fit_errors is None:
            fit_errors = [[None] * scores.shape[1] for _ in range(scores.shape[0])]
        self.fit_errors = fit_errors


def _shared_first_step_scores(
    estimator, X, y, candidates, folds, *, n_jobs=None, error_score=None, settings=None
):
    """Inner cross-validation scores of every candidate with a shared first step.

    ``folds`` is a list of ``(train, test)`` index arrays into ``X``. Returns a
    :class:`_FoldScores`, or ``None`` when the shortcut does not apply (see
    :func:`_shared_first_step_search`) or a first-step setting fails (then ``GridSearchCV``
    handles it). ``n_jobs`` runs the (candidate, fold) fits on that many threads.

    ``error_score`` says what a failing fit or score of the later steps gives: ``None`` (the
    learning curve's rule) a NaN score and a ``FitFailedWarning`` per failure; ``"raise"``
    re-raises; a number is ``GridSearchCV``'s rule: that score, the fit's traceback in
    ``fit_errors`` for the caller to report, and a ``UserWarning`` for a failed score.
    ``settings`` is :func:`_first_step_settings`'s result where the caller has it.
    """
    if settings is None:
        settings = _first_step_settings(estimator, candidates)
    if settings is None:
        return None
    steps, step_keys = settings
    estimator, feature_kernel = _take_feature_kernel(estimator, steps, candidates)
    return _score_candidates(
        estimator, X, y, candidates, steps, step_keys, folds, feature_kernel, n_jobs, error_score
    )


def _first_step_settings(estimator, candidates):
    """The first step once per distinct setting, ``({key: (step, kind)}, key per candidate)``.

    None when the shortcut does not apply: not a pipeline (or one with ``memory``), a grid
    key that names no step, or a first-step setting without a declared shareable kind.
    """
    if not (isinstance(estimator, Pipeline) and len(estimator.steps) >= 2):
        return None
    if estimator.memory is not None:
        return None
    name, first = estimator.steps[0]
    prefix = name + "__"
    rest_names = {n for n, _ in estimator.steps[1:]}
    for cand in candidates:
        for key in cand:
            owner = key.split("__", 1)[0] if "__" in key else None
            if owner != name and owner not in rest_names:
                return None
    steps = {}
    step_keys = []  # per candidate, the key of its first-step setting in ``steps``
    for cand in candidates:
        fparams = {k[len(prefix) :]: v for k, v in cand.items() if k.startswith(prefix)}
        key = _setting_key(fparams)
        step_keys.append(key)
        if key not in steps:
            step = clone(first).set_params(**fparams)
            kind = _first_step_kind(step)
            if kind is None:
                return None
            steps[key] = (step, kind)
    return steps, step_keys


def _setting_key(params):
    """A dictionary key for one first-step setting (equal for equal settings)."""
    # (the type keeps e.g. True and 1, or 1 and 1.0, apart, as joblib.hash does)
    key = tuple((k, type(v).__qualname__, v) for k, v in sorted(params.items()))
    try:
        hash(key)
    except TypeError:  # e.g. an array value: hash its content
        return joblib.hash(key)
    return key


def _take_feature_kernel(estimator, steps, candidates):
    """Split off a feature kernel after a row-wise first step: ``(pipeline, kernel or None)``."""
    # A kernel on the features of a row-wise first step (e.g. exp-chi2 on bag-of-contacts
    # features) whose values are deterministic per pair is shared too, as a Gram matrix.
    feature_kernel = None
    if len(estimator.steps) >= 3 and all(kind == "rowwise" for _, kind in steps.values()):
        second_name, second = estimator.steps[1]
        untouched = not any(k.startswith(second_name + "__") for c in candidates for k in c)
        if get_contact_tags(second).feature_kernel and untouched:
            feature_kernel = second
            estimator = Pipeline([estimator.steps[0], *estimator.steps[2:]])
    return estimator, feature_kernel


def _score_candidates(
    estimator, X, y, candidates, steps, step_keys, folds, feature_kernel, n_jobs, error_score=None
):
    """Inner cross-validation scores of every candidate (a :class:`_FoldScores`) or None.

    None when computing a first-step output fails (then ``GridSearchCV`` handles it).
    """
    name = estimator.steps[0][0]
    prefix = name + "__"
    if len(estimator.steps) == 2:
        # A single remaining step is fitted bare: the same model without Pipeline overhead.
        last_name, rest = estimator.steps[1]
        strip = len(last_name) + 2
    else:
        rest, strip = Pipeline(estimator.steps[1:]), 0
    plain_accuracy = _scores_by_accuracy(rest)
    outputs = _first_step_outputs(X, steps, step_keys, feature_kernel)
    if outputs is None:
        return None
    shape = (len(candidates), len(folds))
    scores, fit_times, score_times = np.empty(shape), np.empty(shape), np.empty(shape)
    rest_params = [
        {k[strip:]: v for k, v in cand.items() if not k.startswith(prefix)} for cand in candidates
    ]
    kinds = ["pairwise" if feature_kernel is not None else steps[key][1] for key in step_keys]
    tasks = []
    for c, (cand, key) in enumerate(zip(candidates, step_keys)):
        share = outputs[key][1] / (step_keys.count(key) * len(folds))
        tasks += [(c, f, cand, share) for f in range(len(folds))]
    lean = None
    if plain_accuracy:
        lean = lean_fold_fits(
            rest,
            kinds[0] if len(set(kinds)) == 1 else None,
            rest_params,
            {c: outputs[key][0] for c, key in enumerate(step_keys)},
            y,
            folds,
        )

    def regular_fit(c, f):
        model = clone(rest).set_params(**clone(rest_params[c], safe=False))
        Z, (tr, te) = outputs[step_keys[c]][0], folds[f]
        if kinds[c] == "pairwise":
            Z_tr, Z_te = Z[np.ix_(tr, tr)], Z[np.ix_(te, tr)]
        else:
            Z_tr, Z_te = _safe_indexing(Z, tr), _safe_indexing(Z, te)
        model.fit(Z_tr, y[tr])
        return model, Z_te

    def regular_score(fitted, c, f):
        model, Z_te = fitted
        te = folds[f][1]
        if plain_accuracy:
            # What ClassifierMixin.score (accuracy_score) returns, without its checks.
            return float(np.average(model.predict(Z_te) == y[te]))
        return model.score(Z_te, y[te])

    fit, score = (lean.fit, lean.score) if lean is not None else (regular_fit, regular_score)

    def run(task):
        return _fit_and_score(fit, score, *task, error_score)

    with _one_blas_thread_below(folds, _SINGLE_THREAD_BLAS_BELOW):
        results = _run_fit_tasks(run, tasks, n_jobs, folds)
    fit_errors = [[None] * len(folds) for _ in candidates]
    for c, f, value, fit_time, score_time, error in results:
        scores[c, f], fit_times[c, f], score_times[c, f] = value, fit_time, score_time
        fit_errors[c][f] = error
    return _FoldScores(scores, fit_times, score_times, fit_errors)


def _fit_and_score(fit, score, c, f, cand, share, error_score):
    """One (candidate, fold) of :func:`_score_candidates`: its score, times and any traceback.

    ``fit(c, f)`` returns what ``score(fitted, c, f)`` needs; a failure of either follows
    ``error_score`` (see :func:`_shared_first_step_scores`).
    """
    start = time.perf_counter()
    try:
        fitted = fit(c, f)
    except Exception as exc:
        if error_score == "raise":
            raise
        if error_score is None:
            _warn_failed(cand, exc)
        value = np.nan if error_score is None else error_score
        return c, f, value, time.perf_counter() - start + share, 0.0, format_exc()
    done_fit = time.perf_counter()
    try:
        value = score(fitted, c, f)
    except Exception as exc:
        if error_score == "raise":
            raise
        value = _failed_score(cand, exc, error_score)
    return c, f, value, done_fit - start + share, time.perf_counter() - done_fit, None


def _failed_score(cand, exc, error_score):
    """The score of a (candidate, fold) whose scoring raised, with the matching warning."""
    if error_score is None:
        _warn_failed(cand, exc)
        return np.nan
    # GridSearchCV's (_score's) warning for a failed score
    warnings.warn(
        "Scoring failed. The score on this train-test partition for these "
        f"parameters will be set to {error_score}. Details: \n{format_exc()}",
        UserWarning,
        stacklevel=3,
    )
    return error_score


def _one_blas_thread_below(folds, limit):
    """One BLAS-thread section around many fits that each enter it (one switch, not many)."""
    largest = max((len(tr) for tr, _ in folds), default=0)
    if largest >= limit:
        return contextlib.nullcontext()
    return small_problem_blas_limit(0)


def _run_fit_tasks(run, tasks, n_jobs, folds):
    """``[run(task) for task in tasks]``, on ``n_jobs`` threads where that pays.

    Serial without ``n_jobs``, and when the smallest training fold is under
    :data:`_THREADED_FIT_MIN_SAMPLES`. On threads, BLAS is limited to one thread per fit (as
    loky gives its workers): a multithreaded BLAS under each thread oversubscribes the
    cores. The limit is entered and left once, from this thread, so it restores in order.
    """
    smallest_fold = min((len(tr) for tr, _ in folds), default=0)
    serial = n_jobs is None or n_jobs == 1 or len(tasks) < 2
    if serial or smallest_fold < _THREADED_FIT_MIN_SAMPLES:
        return [run(task) for task in tasks]
    with threadpool_limits(limits=1, user_api="blas"):
        return joblib.Parallel(n_jobs=n_jobs, backend="threading")(
            joblib.delayed(run)(task) for task in tasks
        )


def _warn_failed(cand, exc):
    """The learning curve's warning for a failed inner fit: its score becomes NaN."""
    warnings.warn(
        f"Fitting candidate {cand} failed on an inner fold ({exc!r}); its score is set to NaN.",
        FitFailedWarning,
        stacklevel=3,
    )


def _first_step_outputs(X, steps, step_keys, feature_kernel):
    """``{key: (output on all of X, seconds)}`` per first-step setting, or None if one fails."""
    outputs = {}
    for key in dict.fromkeys(step_keys):
        step, kind = steps[key]
        start = time.perf_counter()
        try:
            if kind == "pairwise":
                Z = step.fit_transform(X)
            elif feature_kernel is not None:
                Z = clone(feature_kernel).fit_transform(step.fit(X).transform(X))
            else:
                Z = step.fit(X).transform(X)
        except Exception:
            # Let GridSearchCV handle (score, warn about or raise) a failing setting.
            return None
        outputs[key] = (Z, time.perf_counter() - start)
    return outputs
