"""The paper's protocol: :func:`contact_learning_curve` and its named steps.

Label and size checks, the outer splits, drawing every training set up front, fitting one
classifier per (fold, size, resample) job (with the inner grid search) and aggregating the
per-sample accuracies into a :class:`~skcontact.model_selection.LearningCurveResult`.
"""

import numbers
import warnings
from numbers import Integral, Real

import numpy as np
from joblib import Parallel, delayed
from sklearn.base import clone
from sklearn.model_selection import GridSearchCV, ParameterGrid, StratifiedKFold, check_cv
from sklearn.utils import _safe_indexing, check_random_state
from sklearn.utils._param_validation import HasMethods, Interval, validate_params
from sklearn.utils.validation import _num_samples, check_consistent_length, column_or_1d

from .._progress import make_progress
from ._result import LearningCurveResult
from ._search import _shared_first_step_search

#: Upper bound (exclusive) of the integer seeds drawn from ``random_state``.
_MAX_SEED = np.iinfo(np.int32).max
#: Number of attempts to draw a training set that contains every class.
_MAX_DRAWS = 1000


# ---------------------------------------------------------------------------- validation
def _check_train_sizes(train_sizes, min_pool):
    sizes = np.asarray(train_sizes)
    if sizes.ndim == 0:
        sizes = sizes.reshape(1)
    if sizes.ndim != 1 or sizes.size == 0:
        raise ValueError(f"train_sizes must be a non-empty 1-D sequence, got {train_sizes!r}.")
    if sizes.dtype == bool or not np.issubdtype(sizes.dtype, np.number):
        raise TypeError(f"train_sizes must be numbers, got {train_sizes!r}.")
    if not np.all(np.isfinite(sizes)):
        raise ValueError(f"train_sizes must be finite, got {train_sizes!r}.")
    if np.issubdtype(sizes.dtype, np.floating) and np.all((sizes > 0) & (sizes <= 1)):
        # Fractions of the smallest outer training pool.
        sizes = np.maximum(1, np.floor(sizes * min_pool)).astype(np.int64)
    elif np.all(sizes == np.round(sizes)) and np.all(sizes >= 1):
        sizes = sizes.astype(np.int64)
    else:
        raise ValueError(
            "train_sizes must be positive integers (absolute sizes) or floats in (0, 1] "
            f"(fractions of the smallest training pool, {min_pool} samples); got {train_sizes!r}."
        )
    unique = np.unique(sizes)
    if unique.size != sizes.size:
        warnings.warn(
            f"Removed duplicate training sizes; using {unique.tolist()}.",
            RuntimeWarning,
            stacklevel=3,
        )
    return unique


# ---------------------------------------------------------------------------- drawing
def _draw_training_set(rng, pool, codes, size, min_count, fold, pool_classes):
    """Draw ``size`` indices from ``pool`` with replacement until every class is present."""
    n_classes = pool_classes.size
    for _ in range(_MAX_DRAWS):
        idx = pool[rng.integers(0, pool.size, size=size)]
        counts = np.bincount(codes[idx], minlength=codes.max() + 1)[pool_classes]
        if counts.min() >= min_count:
            return idx
    pool_counts = np.bincount(codes[pool], minlength=codes.max() + 1)[pool_classes]
    raise ValueError(
        f"Could not draw a training set of size {size} containing each of the {n_classes} "
        f"classes at least {min_count} time(s) from outer fold {fold}'s pool of {pool.size} "
        f"samples (class counts {pool_counts.tolist()}) in {_MAX_DRAWS} attempts. Use larger "
        "train_sizes or a stratified outer cv."
    )


# ---------------------------------------------------------------------------- one job
def _consumes_groups(splitter):
    """Whether ``splitter.split`` uses ``groups`` (True when it cannot tell)."""
    try:
        return "groups" in splitter.get_metadata_routing().consumes("split", ["groups"])
    except (AttributeError, TypeError):
        return True


#: Use the shortcut of :func:`~skcontact.model_selection._search._shared_first_step_search`
#: when it applies (tests switch it off to check that both paths select the same
#: hyperparameters with the same scores).
_FAST_SEARCH = True


def _fit_one(estimator, X, y, train_idx, test_idx, search, param_grid, params, inner_cv, scoring):
    """Fit one classifier on ``X[train_idx]`` and score it on ``X[test_idx]``."""
    X_train = _safe_indexing(X, train_idx)
    y_train = y[train_idx]
    best_index = None
    inner_score = None
    if search:
        if isinstance(inner_cv, numbers.Integral):
            _, class_counts = np.unique(y_train, return_counts=True)
            inner = StratifiedKFold(n_splits=int(min(inner_cv, class_counts.min())))
            fit_groups = None
        else:
            # The original row indices act as groups, so a group-aware inner splitter
            # (e.g. StratifiedGroupKFold) keeps duplicates of one sample in the same fold.
            inner = inner_cv
            fit_groups = train_idx if _consumes_groups(inner_cv) else None
        shortcut = None
        if _FAST_SEARCH and scoring is None:
            shortcut = _shared_first_step_search(
                estimator, X_train, y_train, list(ParameterGrid(param_grid)), inner, fit_groups
            )
        if shortcut is not None:
            best_index, params, inner_score = shortcut
            model = clone(estimator).set_params(**clone(params, safe=False))
            model.fit(X_train, y_train)
        else:
            gs = GridSearchCV(clone(estimator), param_grid, cv=inner, scoring=scoring, refit=True)
            gs.fit(X_train, y_train, groups=fit_groups)
            model = gs.best_estimator_
            best_index = int(gs.best_index_)
            params = gs.best_params_
            inner_score = float(gs.best_score_)
    else:
        model = clone(estimator)
        if params:
            model.set_params(**params)
        model.fit(X_train, y_train)
    pred = np.asarray(model.predict(_safe_indexing(X, test_idx)))
    correct = pred == y[test_idx]
    return correct, best_index, params, inner_score


def _run_job(key, estimator, X, y, train_idx, test_idx, search, param_grid, params, inner_cv, sc):
    fold, size = key[0], int(train_idx.size)
    try:
        out = _fit_one(
            estimator, X, y, train_idx, test_idx, search, param_grid, params, inner_cv, sc
        )
    except Exception as exc:
        if hasattr(exc, "add_note"):
            exc.add_note(f"(contact_learning_curve: outer fold {fold}, training size {size})")
        raise
    return key, out


# ---------------------------------------------------------------------------- protocol
@validate_params(
    {
        "estimator": [HasMethods(["fit", "predict"])],
        "X": ["array-like"],
        "y": ["array-like"],
        "train_sizes": ["array-like", Real],
        "n_resamples": [Interval(Integral, 1, None, closed="left")],
        "cv": ["cv_object"],
        "groups": ["array-like", None],
        "param_grid": [dict, list, None],
        "inner_cv": [Interval(Integral, 2, None, closed="left"), HasMethods(["split"])],
        "scoring": [str, callable, None],
        "fix_params_above": [Interval(Real, None, None, closed="neither"), None],
        "n_jobs": [Integral, None],
        "random_state": ["random_state"],
        "progress": [None, "boolean", callable],
    },
    prefer_skip_nested_validation=True,
)
def contact_learning_curve(
    estimator,
    X,
    y,
    *,
    train_sizes,
    n_resamples=25,
    cv=5,
    groups=None,
    param_grid=None,
    inner_cv=5,
    scoring=None,
    fix_params_above=None,
    n_jobs=None,
    random_state=None,
    progress=None,
):
    """Resampled learning curve with nested grid searches (the paper's protocol).

    For each outer cross-validation fold and each training-set size, ``n_resamples``
    training sets are drawn with replacement from the fold's training pool. With a
    ``param_grid``, the hyperparameters are chosen for every drawn set by an inner
    ``GridSearchCV`` on that set; the refitted classifier then predicts the fold's test
    samples. Each test sample's accuracy is the fraction of these classifiers that predicted
    it correctly; the curve reports, per size, the mean of the per-sample accuracies over all
    test samples of all folds and its standard error (Kroemer et al., 2018, Sections 3.1.2,
    3.2.1, 3.3.1).

    Parameters
    ----------
    estimator : classifier
        Any scikit-learn classifier or pipeline (e.g. a contact-set kernel followed by
        ``KernelLogisticRegression``). It is cloned for every fit.
    X : ContactSets, list or array-like of length n_samples
        Samples. They are only ever indexed with :func:`sklearn.utils._safe_indexing`, so a
        :class:`~skcontact.ContactSets` reaches the estimator as views that keep their
        provenance (a kernel transformer can then slice one cached Gram matrix).
    y : array-like of shape (n_samples,)
        Class labels.
    train_sizes : array-like of int or float
        Training-set sizes. Integers are absolute sizes (they may exceed the pool size since
        sets are drawn with replacement); floats in (0, 1] are fractions of the smallest outer
        training pool. Sorted; duplicates are removed with a warning.
    n_resamples : int, default=25
        Number of training sets drawn per outer fold and size.
    cv : int or cross-validation splitter, default=5
        Outer cross-validation. An integer means ``StratifiedKFold(cv, shuffle=True)`` seeded
        from ``random_state``; any splitter (or iterable of ``(train, test)`` pairs accepted by
        :func:`sklearn.model_selection.check_cv`) is used as given.
    groups : array-like of shape (n_samples,), default=None
        Group labels passed to the outer splitter (e.g. ``GroupKFold`` over objects).
    param_grid : dict or list of dict, default=None
        Hyperparameter grid for the inner ``GridSearchCV`` (same format, e.g.
        ``{"bhattacharyyakernel__sigma_p": [...], "bhattacharyyakernel__sigma_n": [...]}``).
        ``None`` fits ``estimator`` as it is. A grid with a single setting is used without a
        search.
    inner_cv : int or cross-validation splitter, default=5
        Inner cross-validation of the grid search. An integer ``k`` means
        ``StratifiedKFold(n_splits=min(k, c))`` where ``c`` is the smallest class count in
        the drawn training set (duplicates counted), so that every inner fold contains every
        class; the drawn set is already in random order, so no shuffling is needed. A
        splitter is used as given and receives the drawn samples' original row indices as
        ``groups``; ``StratifiedGroupKFold`` thus keeps the duplicates of one sample in the
        same inner fold.
    scoring : str or callable, default=None
        Scoring of the inner grid search (``None``: the estimator's ``score``, i.e.
        accuracy for classifiers). The outer evaluation is always per-sample accuracy.
    fix_params_above : int, default=None
        Training sizes larger than this value reuse the hyperparameters selected at the
        reference size ``s*``, the largest training size ``<= fix_params_above``, without a
        search (the paper fixed them above 200 samples). For each outer fold the setting
        chosen most often among that fold's ``n_resamples`` searches at ``s*`` is used (ties:
        the earliest setting in ``ParameterGrid(param_grid)`` order). Per-fold reuse keeps
        the test samples of a fold out of its hyperparameter choice. Requires ``param_grid``.
    n_jobs : int, default=None
        Number of parallel jobs over (fold, size, resample) fits. Results do not depend on
        it. Jobs run in threads by default (``prefer="threads"``), so they share one copy of
        ``X`` and any in-process kernel cache; compiled kernels release the GIL. Choose
        another backend with :func:`joblib.parallel_config` (processes pickle ``X`` and the
        estimator for every job and do not share caches). With ``n_jobs > 1`` keep the
        estimator's own ``n_jobs`` (e.g. a kernel's) at 1 to avoid oversubscription.
    random_state : int, RandomState instance or None, default=None
        Controls the outer shuffling and the drawn training sets (see Notes). Randomness
        inside ``estimator`` is controlled by its own ``random_state``.
    progress : None, bool or callable, default=None
        ``None``: a ``tqdm`` bar if ``tqdm`` is installed (``pip install
        skcontact[progress]``) and standard error is a terminal, otherwise silent. ``True``:
        the bar on a terminal, otherwise a plain log line on standard error about every
        10 s. Both name the current training size, fold and resample. ``False``: silent. A
        callable is called as ``progress(n_done, n_total)`` after each fit.

    Returns
    -------
    result : LearningCurveResult
        ``train_sizes``, ``mean_accuracy``, ``stderr_accuracy``, ``per_sample_accuracy``
        (n_sizes, n_samples), ``test_counts``, ``selected_params`` (one record per fit with
        ``size``, ``fold``, ``resample``, ``params``, ``searched``, ``inner_score``), and
        ``to_dict()`` / ``to_frame()`` / ``from_dict()`` for serialisation.

    Raises
    ------
    ValueError
        If a fold's training pool lacks a class, if a size is too small to hold every class
        (twice each when a search runs), if no valid training set is found in 1000 draws, or
        if ``fix_params_above`` is below every training size or given without a grid.

    See Also
    --------
    sklearn.model_selection.learning_curve : Learning curve without resampling.
    sklearn.model_selection.GridSearchCV : The inner hyperparameter search.

    Notes
    -----
    *Drawing rule.* A training set of size ``s`` for outer fold ``k`` is drawn uniformly with
    replacement from the fold's training pool; it is redrawn until it contains every class
    present in the pool, at least twice each when a grid search runs on it (so that the
    inner stratified folds have every class on both sides), at most 1000 times before a
    ``ValueError``.

    *Seeds.* With ``rng = check_random_state(random_state)``: ``rng.randint(2**31 - 1)``
    seeds the outer ``StratifiedKFold`` (drawn even when ``cv`` is a splitter), then
    ``seeds = rng.randint(2**31 - 1, size=(n_folds, n_sizes, n_resamples))``; the training
    set of (fold ``k``, size index ``j``, resample ``r``) is drawn, including redraws, with
    ``np.random.default_rng(seeds[k, j, r]).integers(0, n_pool, size=s)`` indexing the
    fold's training indices. All draws happen before any fit, so results are identical for
    every ``n_jobs`` and backend.

    *Duplicates.* A set drawn with replacement contains duplicates; with the default inner
    ``StratifiedKFold`` a sample and its copy can fall in different inner folds, as in the
    paper. Pass ``inner_cv=StratifiedGroupKFold(...)`` to prevent it.

    *Cost.* Each fold, size and resample trains ``n_candidates * n_inner_folds + 1``
    classifiers, e.g. ``25 * 5 * (5 * 36 + 1) = 22,625`` per size for the paper's grid.

    Examples
    --------
    >>> import numpy as np
    >>> from sklearn.linear_model import LogisticRegression
    >>> from skcontact.model_selection import contact_learning_curve
    >>> rng = np.random.RandomState(0)
    >>> X = np.r_[rng.normal(-1, 1, (30, 2)), rng.normal(1, 1, (30, 2))]
    >>> y = np.repeat([0, 1], 30)
    >>> res = contact_learning_curve(
    ...     LogisticRegression(), X, y, train_sizes=[6, 20], n_resamples=3, cv=3,
    ...     param_grid={"C": [0.1, 1.0]}, inner_cv=2, random_state=0)
    >>> res.train_sizes.tolist(), res.per_sample_accuracy.shape
    ([6, 20], (2, 60))
    >>> bool(res.mean_accuracy[-1] > 0.7)
    True
    >>> len(res.selected_params), sorted(res.selected_params[0])
    (18, ['fold', 'inner_score', 'params', 'resample', 'searched', 'size'])
    """
    y_arr, classes, codes, n_samples = _check_labels(X, y)
    candidates = list(ParameterGrid(param_grid)) if param_grid is not None else None
    do_search = candidates is not None and len(candidates) > 1
    if fix_params_above is not None and candidates is None:
        raise ValueError("fix_params_above requires a param_grid.")

    # Seeds are drawn in this order (see Notes): the outer splitter's, then one per fit.
    rng = check_random_state(random_state)
    splits = _outer_splits(cv, rng.randint(_MAX_SEED), X, y_arr, groups, codes, classes)
    n_folds = len(splits)
    sizes = _check_train_sizes(train_sizes, min(tr.size for tr, _ in splits))
    seeds = rng.randint(_MAX_SEED, size=(n_folds, sizes.size, n_resamples))
    ref_size, searched_size = _search_plan(sizes, fix_params_above, do_search)
    draws = _draw_all_training_sets(splits, sizes, codes, seeds, searched_size)

    reporter = make_progress(progress, total=len(draws), desc="learning curve")
    try:
        outputs = _fit_all(
            draws,
            splits,
            sizes,
            searched_size,
            ref_size,
            candidates,
            reporter,
            estimator=estimator,
            X=X,
            y=y_arr,
            param_grid=param_grid,
            inner_cv=inner_cv,
            scoring=scoring,
            n_jobs=n_jobs,
        )
    finally:
        reporter.close()
    return _aggregate(outputs, splits, sizes, searched_size, candidates, n_samples, n_resamples)


# ---------------------------------------------------------------------------- protocol steps
def _check_labels(X, y):
    """The labels as a 1-D array, their classes and integer codes, and the sample count."""
    y_arr = column_or_1d(np.asarray(y), warn=True)
    check_consistent_length(X, y_arr)
    n_samples = _num_samples(X)
    if n_samples == 0:
        raise ValueError("X has no samples.")
    classes, codes = np.unique(y_arr, return_inverse=True)
    if classes.size < 2:
        raise ValueError(f"y must contain at least two classes, got {classes.tolist()}.")
    return y_arr, classes, codes.astype(np.int64), n_samples


def _outer_splits(cv, cv_seed, X, y, groups, codes, classes):
    """The outer (train, test) index pairs; every training pool holds at least two classes."""
    n_samples = _num_samples(X)
    if isinstance(cv, numbers.Integral) and not isinstance(cv, bool):
        outer = StratifiedKFold(n_splits=int(cv), shuffle=True, random_state=cv_seed)
    else:
        outer = check_cv(cv, y, classifier=True)
    splits = [
        (np.asarray(tr, dtype=np.int64), np.asarray(te, dtype=np.int64))
        for tr, te in outer.split(np.zeros((n_samples, 1)), y, groups)
    ]
    if not splits:
        raise ValueError("The outer cross-validation produced no splits.")
    for k, (tr, te) in enumerate(splits):
        if tr.size == 0 or te.size == 0:
            raise ValueError(f"Outer fold {k} has an empty training pool or test set.")
        if np.unique(codes[tr]).size < 2:
            raise ValueError(
                f"Outer fold {k}'s training pool contains a single class "
                f"({classes[codes[tr[0]]]!r}); use a stratified outer cv."
            )
    return splits


def _search_plan(sizes, fix_params_above, do_search):
    """The reference size of fixed hyperparameters (or None) and which sizes are searched."""
    if fix_params_above is None:
        return None, np.full(sizes.size, do_search, dtype=bool)
    below = sizes[sizes <= fix_params_above]
    if below.size == 0:
        raise ValueError(
            f"fix_params_above={fix_params_above} is below every training size "
            f"{sizes.tolist()}; no size to take the fixed hyperparameters from."
        )
    return int(below.max()), (sizes <= fix_params_above) & do_search


def _draw_all_training_sets(splits, sizes, codes, seeds, searched_size):
    """Every training set, keyed ``(fold, size index, resample)``, drawn before any fit.

    Drawing is cheap, and drawing up front makes the sets independent of ``n_jobs``.
    """
    n_resamples = seeds.shape[2]
    draws = {}
    for k, (tr, _) in enumerate(splits):
        pool_classes = np.unique(codes[tr])
        for j, s in enumerate(sizes):
            min_count = 2 if searched_size[j] else 1
            if s < min_count * pool_classes.size:
                raise ValueError(
                    f"Training size {s} is too small: every drawn set must contain each of "
                    f"the {pool_classes.size} classes at least {min_count} time(s)"
                    + (" for the inner grid search." if min_count == 2 else ".")
                )
            for r in range(n_resamples):
                gen = np.random.default_rng(seeds[k, j, r])
                draws[k, j, r] = _draw_training_set(
                    gen, tr, codes, int(s), min_count, k, pool_classes
                )
    return draws


def _fit_all(draws, splits, sizes, searched_size, ref_size, candidates, reporter, **job):
    """Fit and score one classifier per drawn set; ``{key: (correct, best, params, score)}``.

    With ``ref_size`` the searched sizes run first; each fold's most often selected setting
    at the reference size (ties: the earliest in ``ParameterGrid`` order) is then used
    without a search for the larger sizes.
    """
    n_jobs = job.pop("n_jobs")
    n_folds, n_sizes = len(splits), sizes.size
    n_resamples = len(draws) // (n_folds * n_sizes)
    outputs = {}
    parallel = Parallel(n_jobs=n_jobs, prefer="threads", return_as="generator_unordered")

    def run(keys, params_for):
        for key, out in parallel(
            delayed(_run_job)(
                key,
                job["estimator"],
                job["X"],
                job["y"],
                draws[key],
                splits[key[0]][1],
                bool(searched_size[key[1]]),
                job["param_grid"],
                params_for(key),
                job["inner_cv"],
                job["scoring"],
            )
            for key in keys
        ):
            outputs[key] = out
            k, j, r = key
            reporter.describe(
                f"size {int(sizes[j])}, fold {k + 1}/{n_folds}, resample {r + 1}/{n_resamples}"
            )
            reporter.update(1)

    all_keys = [
        (k, j, r) for j in range(n_sizes) for k in range(n_folds) for r in range(n_resamples)
    ]
    do_search = candidates is not None and len(candidates) > 1
    if ref_size is not None and do_search:
        run([key for key in all_keys if searched_size[key[1]]], lambda key: None)
        j_ref = int(np.flatnonzero(sizes == ref_size)[0])
        fixed = {}
        for k in range(n_folds):
            chosen = [outputs[k, j_ref, r][1] for r in range(n_resamples)]
            fixed[k] = candidates[int(np.bincount(chosen, minlength=len(candidates)).argmax())]
        run([key for key in all_keys if not searched_size[key[1]]], lambda key: fixed[key[0]])
    else:
        single = candidates[0] if candidates is not None and not do_search else None
        run(all_keys, lambda key: single)
    return outputs


def _aggregate(outputs, splits, sizes, searched_size, candidates, n_samples, n_resamples):
    """Per-sample accuracies, their mean and standard error, and the selection records.

    Sums are over integers, so the result does not depend on the order jobs completed in.
    """
    n_sizes, n_folds = sizes.size, len(splits)
    correct_sum = np.zeros((n_sizes, n_samples), dtype=np.int64)
    test_counts = np.zeros((n_sizes, n_samples), dtype=np.int64)
    selected = []
    for j, s in enumerate(sizes):
        for k in range(n_folds):
            test_idx = splits[k][1]
            for r in range(n_resamples):
                correct, _, params, inner_score = outputs[k, j, r]
                np.add.at(correct_sum[j], test_idx, correct.astype(np.int64))
                np.add.at(test_counts[j], test_idx, 1)
                if candidates is not None:
                    selected.append(
                        {
                            "size": int(s),
                            "fold": k,
                            "resample": r,
                            "params": dict(params),
                            "searched": bool(searched_size[j]),
                            "inner_score": inner_score,
                        }
                    )
    with np.errstate(invalid="ignore", divide="ignore"):
        per_sample = np.where(test_counts > 0, correct_sum / np.maximum(test_counts, 1), np.nan)
    tested = test_counts > 0
    mean = np.full(n_sizes, np.nan)
    stderr = np.full(n_sizes, np.nan)
    for j in range(n_sizes):
        values = per_sample[j, tested[j]]
        if values.size:
            mean[j] = values.mean()
        if values.size > 1:
            stderr[j] = values.std(ddof=1) / np.sqrt(values.size)
    return LearningCurveResult(
        train_sizes=sizes,
        mean_accuracy=mean,
        stderr_accuracy=stderr,
        per_sample_accuracy=per_sample,
        test_counts=test_counts,
        selected_params=selected,
        n_folds=n_folds,
        n_resamples=n_resamples,
    )
