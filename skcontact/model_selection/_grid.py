"""A grid search that shares each first-step setting's output and parallelises on threads."""

import time

import numpy as np
from sklearn.base import _fit_context, clone, is_classifier
from sklearn.metrics import check_scoring
from sklearn.model_selection import GridSearchCV, ParameterGrid, check_cv
from sklearn.model_selection._validation import _warn_or_raise_about_fit_failures
from sklearn.utils import indexable
from sklearn.utils._metadata_requests import _routing_enabled

from ._search import _first_step_settings, _scores_by_accuracy, _shared_first_step_scores


class ContactGridSearchCV(GridSearchCV):
    """Exhaustive grid search that computes each kernel setting's Gram matrix once.

    A drop-in :class:`~sklearn.model_selection.GridSearchCV` (same constructor, same fitted
    attributes, the same ``cv_results_`` scores, ranks and ``best_params_``) for pipelines whose
    first step is a contact-set kernel (or a row-wise transformer such as
    :class:`~skcontact.kernels.BagOfContacts`). For every setting of the first step its output
    is computed once on all of ``X`` and sliced per fold; only the later steps (typically
    :class:`~skcontact.linear_model.KernelLogisticRegression`) are fitted per fold and
    candidate, on ``n_jobs`` threads that share the data and the Gram matrices.

    Parameters
    ----------
    estimator : estimator object
        The estimator to tune; the shortcut applies to a :class:`~sklearn.pipeline.Pipeline`
        whose first step declares shareable contact tags.
    param_grid : dict or list of dict
        The grid, as for :class:`~sklearn.model_selection.GridSearchCV`.
    scoring : str, callable, list, tuple, dict or None, default=None
        Strategy to evaluate the candidates. The shortcut applies to ``None`` and to
        ``"accuracy"`` with a classifier whose ``score`` is plain accuracy.
    n_jobs : int or None, default=None
        Number of jobs: threads on the shortcut (for training folds of at least 200 samples;
        smaller fits are mostly Python work that holds the GIL and run serially), joblib's
        active backend otherwise.
    refit : bool, str or callable, default=True
        Refit the best candidate on all of ``X``, as for ``GridSearchCV``.
    cv : int, cross-validation generator or iterable, default=None
        The splitting strategy, as for ``GridSearchCV``.
    verbose : int, default=0
        Verbosity.
    pre_dispatch : int or str, default="2*n_jobs"
        Used by the ``GridSearchCV`` fallback only.
    error_score : "raise" or numeric, default=np.nan
        Score of a failing fit; ``"raise"`` re-raises, as for ``GridSearchCV``.
    return_train_score : bool, default=False
        ``True`` always runs the ``GridSearchCV`` fallback.

    Attributes
    ----------
    cv_results_ : dict of numpy (masked) ndarrays
        The same keys and scores as ``GridSearchCV``'s; fit and score times are measured, the
        shared first-step time split equally among the fits that use it.
    best_estimator_ : estimator
        The candidate refitted on all of ``X`` (when ``refit`` is not False).
    best_score_ : float
        Mean cross-validated score of the best candidate.
    best_params_ : dict
        The best candidate's parameters.
    best_index_ : int
        Index of the best candidate in ``cv_results_``.
    scorer_ : callable
        The scorer used.
    n_splits_ : int
        Number of cross-validation splits.
    refit_time_ : float
        Seconds spent refitting the best candidate.
    multimetric_ : bool
        Whether several metrics were evaluated.

    See Also
    --------
    sklearn.model_selection.GridSearchCV : The search this one reproduces.
    skcontact.model_selection.contact_learning_curve : The paper's protocol, which uses the
        same shortcut for its inner searches.

    Notes
    -----
    A set kernel with ``exact_pairs`` gives bitwise the values of ``fit(X[train])
    .transform(X[test])`` as slices of its Gram matrix on ``X``, so the later steps receive
    bitwise the inputs ``GridSearchCV`` would give them and the scores are identical.

    On the shortcut the ``n_jobs`` fits run on joblib **threads**: no worker process starts,
    nothing is pickled and the kernel cache is shared, so ``n_jobs=2`` is not slower than
    serial even on the first search of a fresh process (``GridSearchCV(n_jobs=2)`` pays for
    starting worker processes that each import scikit-learn, and recomputes each Gram
    matrix in every worker). When the shortcut does not apply (another estimator, scoring,
    ``return_train_score=True``, fit parameters, routed metadata, callbacks, or a first-step
    setting that fails) ``fit`` is ``GridSearchCV.fit`` unchanged, with joblib's active
    backend.

    Examples
    --------
    >>> from sklearn.pipeline import make_pipeline
    >>> from skcontact.datasets import make_grasping
    >>> from skcontact.kernels import BhattacharyyaKernel
    >>> from skcontact.linear_model import KernelLogisticRegression
    >>> from skcontact.model_selection import ContactGridSearchCV
    >>> X, y = make_grasping(n_samples=40, random_state=0, return_X_y=True)
    >>> pipe = make_pipeline(BhattacharyyaKernel(), KernelLogisticRegression())
    >>> grid = {"bhattacharyyakernel__sigma_p": [0.02, 0.05]}
    >>> search = ContactGridSearchCV(pipe, grid, cv=3, n_jobs=2).fit(X, y)
    >>> sorted(search.best_params_)
    ['bhattacharyyakernel__sigma_p']
    """

    @_fit_context(
        # The wrapped estimator is validated when it is fitted.
        prefer_skip_nested_validation=False
    )
    def fit(self, X, y=None, **params):
        """Run fit with all sets of parameters.

        Parameters
        ----------
        X : ContactSets, list of arrays or array-like
            The contact sets (or any input the estimator accepts).
        y : array-like of shape (n_samples,), default=None
            Target.
        **params : dict of str -> object
            ``groups`` for the splitter, and parameters passed to the estimator's ``fit``
            (any of them other than ``groups`` runs the ``GridSearchCV`` fallback).

        Returns
        -------
        self : ContactGridSearchCV
            The fitted search.
        """
        if not self._lean_fit(X, y, params):
            super().fit(X, y, **params)
        return self

    def _lean_applies(self, y, params):
        """Whether the estimator, scoring and options allow the shared-first-step path."""
        if y is None or set(params) - {"groups"} or _routing_enabled():
            return False
        if self.return_train_score or getattr(self, "_skl_callbacks", None):
            return False
        if not (self.scoring is None or self.scoring == "accuracy"):
            return False
        return self.scoring is None or _scores_by_accuracy(self.estimator)

    def _lean_fit(self, X, y, params):
        """Fit through the shared-first-step path; False (nothing set) when it does not apply."""
        if not self._lean_applies(y, params):
            return False
        scorer = check_scoring(self.estimator, self.scoring)
        candidates = list(ParameterGrid(self.param_grid))
        if not candidates or _first_step_settings(self.estimator, candidates) is None:
            return False
        groups = params.get("groups")
        X, y, groups = indexable(X, y, groups)
        cv = check_cv(self.cv, y, classifier=is_classifier(self.estimator))
        n_splits = cv.get_n_splits(X, y, groups)
        folds = list(cv.split(X, y, groups))
        if len(folds) != n_splits:
            raise ValueError(
                f"cv.split and cv.get_n_splits return inconsistent results. "
                f"Expected {n_splits} splits, got {len(folds)}"
            )
        if not folds:
            return False  # GridSearchCV raises its own error for an empty splitter
        if self.verbose > 0:
            print(
                f"Fitting {n_splits} folds for each of {len(candidates)} candidates, "
                f"totalling {n_splits * len(candidates)} fits (shared first step, threads)"
            )
        y_arr = np.asarray(y)
        fold_scores = _shared_first_step_scores(
            self.estimator,
            X,
            y_arr,
            candidates,
            folds,
            n_jobs=self.n_jobs,
            error_score=self.error_score,
        )
        if fold_scores is None:
            return False
        self._checked_cv_orig = cv
        self.n_splits_ = n_splits
        # The per-(candidate, fold) records GridSearchCV's _fit_and_score returns, in its
        # order (candidate-major), so that its own formatting builds cv_results_.
        out = [
            {
                "test_scores": fold_scores.scores[c, f],
                "fit_time": fold_scores.fit_times[c, f],
                "score_time": fold_scores.score_times[c, f],
                "n_test_samples": len(folds[f][1]),
                "fit_error": fold_scores.fit_errors[c][f],
            }
            for c in range(len(candidates))
            for f in range(n_splits)
        ]
        _warn_or_raise_about_fit_failures(out, self.error_score)
        results = self._format_results(candidates, n_splits, out)
        self.multimetric_ = False
        self.best_index_ = self._select_best_index(self.refit, "score", results)
        if not callable(self.refit):
            self.best_score_ = results["mean_test_score"][self.best_index_]
        self.best_params_ = results["params"][self.best_index_]
        if self.refit:
            self.best_estimator_ = clone(self.estimator).set_params(
                **clone(self.best_params_, safe=False)
            )
            start = time.time()
            self.best_estimator_.fit(X, y)
            self.refit_time_ = time.time() - start
            if hasattr(self.best_estimator_, "feature_names_in_"):
                self.feature_names_in_ = self.best_estimator_.feature_names_in_
        self.scorer_ = scorer
        self.cv_results_ = results
        return True
