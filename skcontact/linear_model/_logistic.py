"""Kernel logistic regression (Kroemer et al., Section 2.4).

The classifier models the probability of the positive class as

.. math::

    p(y = 1 \\mid x) = \\sigma\\Big(\\theta_0 + \\sum_{j=1}^{m} \\theta_j k(x, x_j)\\Big),

with :math:`\\sigma(a) = 1 / (1 + e^{-a})`, and fits the weights by Newton's method (iteratively
reweighted least squares) in the dual, i.e. directly on the Gram matrix of the training samples.
"""

import numbers
import warnings
from typing import ClassVar

import numpy as np
from scipy.linalg import eigvalsh
from scipy.special import expit, log_expit, logsumexp
from sklearn.base import BaseEstimator, ClassifierMixin, _fit_context
from sklearn.exceptions import ConvergenceWarning
from sklearn.metrics.pairwise import PAIRWISE_KERNEL_FUNCTIONS, pairwise_kernels
from sklearn.utils._param_validation import HasMethods, Interval, StrOptions
from sklearn.utils.class_weight import compute_class_weight
from sklearn.utils.multiclass import check_classification_targets
from sklearn.utils.validation import check_is_fitted, column_or_1d, validate_data

from .._estimator import CachedParamNamesMixin, is_kernel
from .._kernel_input import fit_kernel_gram, inherit_input_tags, kernel_rows, reject_bool_params
from ._blas import small_problem_blas_limit
from ._newton import _symmetrize, newton_binary

__all__ = ["KernelLogisticRegression"]


def _is_plain_finite_matrix(X):
    """Whether ``X`` is a 2-D, non-empty, finite float64 ndarray (no validation needed)."""
    return (
        type(X) is np.ndarray
        and X.dtype == np.float64
        and X.ndim == 2
        and X.size > 0
        and bool(np.isfinite(X).all())
    )


def _ovr_log_proba(scores):
    """Log of the one-vs-rest probabilities sigmoid(scores) normalised over the classes."""
    log_p = log_expit(scores)
    return log_p - logsumexp(log_p, axis=1, keepdims=True)


def _check_sample_weight(sample_weight, n_samples):
    if sample_weight is None:
        return np.ones(n_samples)
    sw = np.asarray(sample_weight, dtype=np.float64)
    if sw.ndim == 0:
        sw = np.full(n_samples, float(sw))
    if sw.shape != (n_samples,):
        raise ValueError(
            f"sample_weight.shape == {sw.shape}, expected {(n_samples,)} "
            "(one weight per training sample)."
        )
    if not np.all(np.isfinite(sw)):
        bad = int(np.flatnonzero(~np.isfinite(sw))[0])
        raise ValueError(f"sample_weight must be finite; sample {bad} has weight {sw[bad]}.")
    if np.any(sw < 0):
        bad = int(np.flatnonzero(sw < 0)[0])
        raise ValueError(f"Negative values in sample_weight are invalid; sample {bad}: {sw[bad]}.")
    return sw


class KernelLogisticRegression(ClassifierMixin, CachedParamNamesMixin, BaseEstimator):
    """Kernel logistic regression fitted by Newton's method (IRLS) in the dual.

    For a binary problem the model is (Kroemer et al., 2018, Section 2.4)

    .. math::

        p(y = c_1 \\mid x) = \\sigma(f(x)), \\qquad
        f(x) = \\theta_0 + \\sum_{j=1}^{m} \\theta_j k(x, x_j),

    with :math:`\\sigma(a) = 1 / (1 + e^{-a})` and :math:`c_1` = ``classes_[1]``. (The paper
    writes :math:`(1 + e^{\\alpha})^{-1}`, i.e. the opposite sign of the weights; here a positive
    decision value favours ``classes_[1]``, as everywhere in scikit-learn.) The weights
    minimise

    .. math::

        C \\sum_{i=1}^{m} s_i \\log\\big(1 + e^{-\\tilde y_i f(x_i)}\\big)
        + \\tfrac12 \\theta^\\top K \\theta,

    where :math:`\\tilde y_i \\in \\{-1, +1\\}`, :math:`s_i` is the sample weight times the class
    weight, :math:`K` is the training Gram matrix and the intercept :math:`\\theta_0` is not
    penalised. This is the objective of :class:`sklearn.linear_model.LogisticRegression` with the
    same ``C``: for ``kernel="linear"`` the representer theorem gives :math:`w = X^\\top\\theta`
    and :math:`\\|w\\|^2 = \\theta^\\top K \\theta`, so both estimators fit the same model.
    Dividing by ``C`` gives the equivalent form :math:`\\sum_i s_i \\ell_i + \\theta^\\top K
    \\theta / (2C)`.

    Multiclass problems are solved **one-vs-rest**: one binary model per class (each with its
    own intercept), and ``predict_proba`` normalises the per-class probabilities to sum to one.

    Parameters
    ----------
    C : float, default=1.0
        Inverse regularisation strength (must be positive and finite). Larger values fit the
        training data more closely.
    kernel : "precomputed", str, callable or kernel transformer, default="precomputed"
        How similarities are obtained.

        - ``"precomputed"``: ``X`` holds Gram rows. ``fit`` takes the square, symmetric training
          Gram matrix ``K(X_train, X_train)``; the prediction methods take
          ``K(X_new, X_train)`` of shape ``(n_samples, n_train)``.
        - a kernel transformer (any object with ``fit(X)`` and ``transform(X)`` returning Gram
          rows ``K(X, X_fit)``, e.g. :class:`skcontact.BhattacharyyaKernel`): it is cloned and
          fitted on the training data inside ``fit`` (attribute ``kernel_``), so its
          parameters are tunable as ``kernel__<name>`` (e.g. ``kernel__sigma_p``) by
          :class:`~sklearn.model_selection.GridSearchCV`. ``X`` is passed to it unchanged (for
          example a :class:`skcontact.ContactSets`).
        - a scikit-learn pairwise kernel name (``"rbf"``, ``"linear"``, ``"poly"``,
          ``"laplacian"``, ...) or a callable on two 1-D feature vectors, evaluated with
          :func:`sklearn.metrics.pairwise.pairwise_kernels` on 2-D feature arrays ``X``.
    kernel_params : dict, default=None
        Keyword arguments for a kernel given by name or callable (e.g. ``{"gamma": 0.5}``).
        Must be ``None`` for ``"precomputed"`` and for kernel transformers (set those on the
        transformer instead).
    fit_intercept : bool, default=True
        Whether to fit the unpenalised intercept :math:`\\theta_0`.
    tol : float, default=1e-6
        Stopping tolerance: the iterations stop once a (full, or simplified) Newton step
        changes every training decision value :math:`f(x_i)` (a log-odds) by at most ``tol``.
        That step is taken; since the iterations converge (super-)linearly fast at that point,
        the training decision values are then accurate to about ``tol`` or better.
    max_iter : int, default=100
        Maximum number of iterations per binary problem. An iteration is either a Newton step
        (one Cholesky factorisation of an ``(n_train, n_train)`` matrix) or, close to the
        optimum, a simplified-Newton step that reuses the last factorisation (two
        matrix-vector products). A :class:`~sklearn.exceptions.ConvergenceWarning` is raised
        when the limit is reached before convergence.
    class_weight : dict or "balanced", default=None
        Weights ``{class_label: weight}`` multiplying the sample weights, as in
        :class:`~sklearn.linear_model.LogisticRegression`; ``"balanced"`` uses
        ``n_samples / (n_classes * weighted_class_count)``.
    warm_start : bool, default=False
        When True and the estimator was fitted before on the same number of training samples
        with the same classes, Newton's method starts from the previous ``dual_coef_`` and
        ``intercept_`` instead of from zero (otherwise it starts cold). This changes only the
        starting point: the objective is strictly convex in the decision values, so the fitted
        model is the same to solver tolerance; along a path of increasing ``C`` on one Gram
        matrix it usually saves Newton iterations.

    Attributes
    ----------
    classes_ : ndarray of shape (n_classes,)
        Class labels.
    dual_coef_ : ndarray of shape (1, n_train) or (n_classes, n_train)
        Kernel expansion weights :math:`\\theta_j` (one row for binary problems, one row per
        class for one-vs-rest). At the optimum ``dual_coef_ = -C s (p - y)``, so samples with
        zero weight get a zero coefficient.
    intercept_ : ndarray of shape (1,) or (n_classes,)
        Intercepts :math:`\\theta_0` (zeros if ``fit_intercept=False``).
    n_iter_ : ndarray of shape (1,) or (n_classes,)
        Number of iterations (Newton and simplified-Newton steps) of each binary problem.
    kernel_ : object
        The fitted clone of ``kernel`` (kernel-transformer mode only).
    X_fit_ : ndarray or sparse matrix of shape (n_train, n_features)
        Training features (named or callable kernels only).
    n_features_in_ : int
        Number of features seen during ``fit`` (for ``"precomputed"``: ``n_train``). Not set
        in kernel-transformer mode, where ``X`` is not a feature matrix.
    feature_names_in_ : ndarray of shape (n_features_in_,)
        Feature names seen during ``fit``, when ``X`` has string column names.

    Notes
    -----
    Each Newton step solves the symmetric system ``B = I + C S K S`` (``S = diag(sqrt(w))``
    with the IRLS weights ``w``), whose eigenvalues are all at least one when ``K`` is positive
    semi-definite, by one Cholesky factorisation; the intercept is eliminated through a Schur
    complement. This never forms ``K W K`` and needs **no jitter**: singular or nearly singular
    Gram matrices (duplicated samples, low-rank kernels) and perfectly separable data (where the
    weights become tiny) are handled as they are. The training Gram matrix is symmetrised as
    ``(K + K.T) / 2``. If it is not positive semi-definite and the factorisation fails, a
    :class:`UserWarning` is raised and ``K`` is shifted to ``K + (-lambda_min + 1e-10 *
    mean(diag K)) I`` for fitting only (this adds a multiple of the identity kernel on the
    training samples). Steps are safeguarded by Armijo backtracking on the objective. Near the
    optimum the last factorisation is reused for simplified-Newton (chord) steps as long as
    each one shrinks the previous step at least fourfold, which saves about a third of the
    factorisations for moderate ``C``. Fitting one model costs O(n_train^3) per factorisation
    and O(n_train^2) memory.

    ``warm_start`` assumes that the training samples of consecutive fits correspond index by
    index (the same training set, e.g. a path over ``C``); it is not meant for warm starting
    across different training sets (resampled or cross-validation folds), for which there is
    no correspondence between the coefficients.

    The Newton solve is compiled and releases the GIL, so independent fits (e.g. the
    (setting, fold) fits of a model selection) run in parallel on threads.

    There is no ``multi_class`` option: one-vs-rest keeps every subproblem an
    ``(n_train, n_train)`` system, whereas a multinomial Newton step would need an
    ``(n_classes * n_train)``-sized one.

    References
    ----------
    O. Kroemer, S. Leischnig, S. Luettgen, J. Peters. A kernel-based approach to learning
    contact distributions for robot manipulation tasks. Autonomous Robots 42, 2018.

    Examples
    --------
    >>> import numpy as np
    >>> from sklearn.metrics.pairwise import rbf_kernel
    >>> from skcontact.linear_model import KernelLogisticRegression
    >>> rng = np.random.default_rng(0)
    >>> X = rng.normal(size=(40, 2))
    >>> y = (X[:, 0] * X[:, 1] > 0).astype(int)
    >>> clf = KernelLogisticRegression(C=10.0).fit(rbf_kernel(X, X, gamma=1.0), y)
    >>> X_new = np.array([[1.0, 1.0], [1.0, -1.0]])
    >>> clf.predict(rbf_kernel(X_new, X, gamma=1.0))
    array([1, 0])
    >>> clf2 = KernelLogisticRegression(C=10.0, kernel="rbf", kernel_params={"gamma": 1.0})
    >>> clf2.fit(X, y).predict(X_new)
    array([1, 0])
    >>> np.allclose(clf2.predict_proba(X_new), clf.predict_proba(rbf_kernel(X_new, X, gamma=1.0)))
    True
    """

    def __init__(
        self,
        C=1.0,
        *,
        kernel="precomputed",
        kernel_params=None,
        fit_intercept=True,
        tol=1e-6,
        max_iter=100,
        class_weight=None,
        warm_start=False,
    ):
        self.C = C
        self.kernel = kernel
        self.kernel_params = kernel_params
        self.fit_intercept = fit_intercept
        self.tol = tol
        self.max_iter = max_iter
        self.class_weight = class_weight
        self.warm_start = warm_start

    _parameter_constraints: ClassVar[dict] = {
        "C": [Interval(numbers.Real, 0, np.inf, closed="neither")],
        "kernel": [
            StrOptions({"precomputed"} | set(PAIRWISE_KERNEL_FUNCTIONS)),
            callable,
            HasMethods(["fit", "transform"]),
        ],
        "kernel_params": [dict, None],
        "fit_intercept": ["boolean"],
        "tol": [Interval(numbers.Real, 0, None, closed="left")],
        "max_iter": [Interval(numbers.Integral, 1, None, closed="left")],
        "class_weight": [dict, StrOptions({"balanced"}), None],
        "warm_start": ["boolean"],
    }

    # ----------------------------------------------------------------------------------------
    def __sklearn_tags__(self):
        tags = super().__sklearn_tags__()
        if is_kernel(self.kernel):
            tags.input_tags.pairwise = False
            return inherit_input_tags(tags, self.kernel)
        is_precomputed = isinstance(self.kernel, str) and self.kernel == "precomputed"
        tags.input_tags.pairwise = is_precomputed
        tags.input_tags.sparse = not is_precomputed
        return tags

    def __sklearn_is_fitted__(self):
        """Whether ``fit`` has run (a pipeline asks this on every prediction).

        Returns
        -------
        fitted : bool
            True once ``dual_coef_`` is set.
        """
        return hasattr(self, "dual_coef_")

    # ----------------------------------------------------------------------------------------
    def _mode(self):
        """How ``kernel`` gives similarities: "precomputed", "object" or "pairwise"."""
        kernel = self.kernel
        if isinstance(kernel, str):
            return "precomputed" if kernel == "precomputed" else "pairwise"
        if isinstance(kernel, type):
            # A class is callable and has fit/transform: the constraints cannot tell it apart.
            raise TypeError(
                f"kernel must be an instance, got the class {kernel.__name__}; "
                f"use kernel={kernel.__name__}(...)."
            )
        return "object" if is_kernel(kernel) else "pairwise"

    def _check_params(self):
        """Checks the declared constraints cannot express; returns the kernel mode."""
        reject_bool_params(self, ("C", "max_iter"))
        mode = self._mode()
        if self.kernel_params is not None and mode != "pairwise":
            raise ValueError(
                "kernel_params is only used with a kernel given by name or callable; "
                f"got kernel_params={self.kernel_params!r} with kernel={self.kernel!r}."
            )
        return mode

    def _pairwise(self, X, Y):
        params = self.kernel_params or {}
        with np.errstate(over="ignore", invalid="ignore"):  # overflow is reported below
            K = pairwise_kernels(X, Y, metric=self.kernel, filter_params=True, **params)
        K = np.asarray(K, dtype=np.float64)
        if not np.isfinite(K).all():
            i, j = (int(v) for v in np.argwhere(~np.isfinite(K))[0])
            raise ValueError(
                f"kernel={self.kernel!r} gives a non-finite value for sample {i}: K[{i}, {j}] = "
                f"{K[i, j]}. Rescale the features or change kernel_params."
            )
        return K

    def _train_gram(self, X, y, mode):
        """The training Gram matrix and the labels, for every kernel mode."""
        if mode == "object":
            y = column_or_1d(y, warn=True)
            self.kernel_, K = fit_kernel_gram(self.kernel, X)
            if y.shape[0] != K.shape[0]:
                raise ValueError(
                    f"X has {K.shape[0]} samples (Gram matrix {K.shape}) but y has "
                    f"{y.shape[0]} labels."
                )
            return K, y
        if mode == "precomputed":
            y_arr = np.asarray(y)
            if _is_plain_finite_matrix(X) and y_arr.ndim == 1 and y_arr.shape[0] == X.shape[0]:
                # Trusted fast path (the protocol fits ~10^5 small models): exactly what
                # validate_data would return for such input, without its per-call overhead.
                self.n_features_in_ = X.shape[1]
                if hasattr(self, "feature_names_in_"):
                    del self.feature_names_in_
            else:
                X, y = validate_data(self, X, y, dtype=np.float64)
            if X.shape[0] != X.shape[1]:
                raise ValueError(
                    "With kernel='precomputed', fit expects the square training Gram matrix "
                    f"K(X_train, X_train); got an array of shape {X.shape}."
                )
            return X, y
        X, y = validate_data(self, X, y, accept_sparse=("csr", "csc"), dtype=np.float64)
        self.X_fit_ = X
        return self._pairwise(X, None), y

    def _test_gram(self, X):
        """Gram rows ``K(X, X_train)`` of new samples, for every kernel mode."""
        mode = self._mode()
        if mode == "object":
            return kernel_rows(self.kernel_, X, self.dual_coef_.shape[1])
        if mode == "precomputed":
            if _is_plain_finite_matrix(X) and X.shape[1] == getattr(self, "n_features_in_", -1):
                if not hasattr(self, "feature_names_in_"):
                    return X
            X = validate_data(self, X, dtype=np.float64, reset=False)
            return X
        X = validate_data(self, X, accept_sparse=("csr", "csc"), dtype=np.float64, reset=False)
        return self._pairwise(X, self.X_fit_)

    @staticmethod
    def _encode_classes(y):
        """``classes_`` and the index of every label in it (at least two classes)."""
        y = np.asarray(y)
        if not (y.ndim == 1 and y.dtype.kind in "biu"):
            # (1-D integer/boolean labels are always valid class labels; skip the slow check)
            check_classification_targets(y)
        classes, y_idx = np.unique(y, return_inverse=True)
        if classes.shape[0] < 2:
            raise ValueError(
                "KernelLogisticRegression needs samples of at least 2 classes in the data, but "
                f"the data contains only one class: {classes[0]!r}."
            )
        return y, classes, y_idx

    def _check_class_weight_dict(self, classes):
        unknown = set(self.class_weight) - set(classes.tolist())
        if unknown:
            raise ValueError(
                f"class_weight has keys {sorted(unknown, key=str)} that are not class "
                f"labels; classes={classes}."
            )
        for label, weight in self.class_weight.items():
            if isinstance(weight, bool) or not isinstance(weight, numbers.Real):
                raise TypeError(
                    f"class_weight[{label!r}] must be a number, got {type(weight).__name__}."
                )
            if not np.isfinite(weight) or weight < 0:
                raise ValueError(
                    f"class_weight[{label!r}] = {weight!r}: class weights must be finite and "
                    "non-negative (negative weights are not allowed)."
                )

    def _sample_weights(self, sample_weight, y, classes, y_idx):
        """Per-sample weights ``s`` (sample weight times class weight), checked."""
        s = _check_sample_weight(sample_weight, y_idx.shape[0])
        if self.class_weight is not None:
            if isinstance(self.class_weight, dict):
                self._check_class_weight_dict(classes)
            cw = compute_class_weight(
                self.class_weight, classes=classes, y=y, sample_weight=s.copy()
            )
            s = s * cw[y_idx]
        class_totals = np.bincount(y_idx, weights=s, minlength=classes.shape[0])
        if np.any(class_totals <= 0):
            empty = classes[class_totals <= 0]
            raise ValueError(
                "Every class needs a positive total sample weight; the weights of class(es) "
                f"{empty.tolist()} are all zero (a model with one effective class cannot be "
                "fitted)."
            )
        return s

    @staticmethod
    def _symmetric_gram(K):
        """``(K + K.T) / 2``, refusing a matrix that is not symmetric to rounding."""
        K, asym, scale = _symmetrize(K)
        if asym > 1e-6 * max(scale, np.finfo(float).tiny):
            raise ValueError(
                "The training Gram matrix must be symmetric (max |K - K.T| = "
                f"{asym:.3g}). With kernel='precomputed', fit takes K(X_train, X_train)."
            )
        return K

    @staticmethod
    def _warn_status(status, n_iter, max_iter, tol):
        if status == "max_iter":
            warnings.warn(
                f"KernelLogisticRegression did not converge in max_iter={max_iter} Newton "
                f"iterations (tol={tol}); increase max_iter or decrease C.",
                ConvergenceWarning,
                stacklevel=5,
            )
        elif status == "line_search":
            warnings.warn(
                "KernelLogisticRegression: the line search could not decrease the "
                f"objective after {n_iter} Newton iterations; the result may be inaccurate.",
                ConvergenceWarning,
                stacklevel=5,
            )

    def _solve(self, K, y_idx, s, n_problems, start=None):
        """One binary Newton problem per class (one in all for two classes).

        ``start`` is None (cold start) or ``(dual_coef, intercept)`` of a previous fit of the
        same shape (warm start). If a Newton system is not positive definite, every problem is
        solved again on the shifted Gram matrix (see :meth:`_shift_indefinite`).
        """
        n = K.shape[0]
        C, tol, max_iter = float(self.C), float(self.tol), int(self.max_iter)
        fit_intercept = bool(self.fit_intercept)
        dual_coef = np.empty((n_problems, n))
        intercept = np.zeros(n_problems)
        n_iter = np.empty(n_problems, dtype=np.int32)
        work = np.empty((n, n))
        K_fit = K
        shifted = False
        k = 0
        while k < n_problems:
            pos = 1 if n_problems == 1 else k
            y_pm = np.where(y_idx == pos, 1.0, -1.0)
            theta0 = b0 = None
            if start is not None:
                theta0, b0 = start[0][k], start[1][k]
            with small_problem_blas_limit(n):
                theta, b, it, status = newton_binary(
                    K_fit, y_pm, s, C, fit_intercept, tol, max_iter, work, theta0, b0
                )
            if status == "not_pd":
                if shifted:
                    raise np.linalg.LinAlgError(
                        "The Newton system is not positive definite even after shifting the "
                        "Gram matrix; check the kernel values."
                    )
                K_fit = self._shift_indefinite(K)
                shifted = True
                k = 0
                continue
            self._warn_status(status, it, max_iter, tol)
            dual_coef[k] = theta
            intercept[k] = b
            n_iter[k] = it
            k += 1
        if not (np.isfinite(dual_coef).all() and np.isfinite(intercept).all()):
            raise ValueError(
                "The fit produced non-finite coefficients: the training Gram matrix has values "
                f"up to {float(np.abs(K).max()):.3g}; rescale the kernel or decrease C."
            )
        return dual_coef, intercept, n_iter

    # ----------------------------------------------------------------------------------------
    @_fit_context(prefer_skip_nested_validation=True)
    def fit(self, X, y, sample_weight=None):
        """Fit the model.

        Parameters
        ----------
        X : array-like of shape (n_train, n_train), (n_train, n_features) or contact sets
            Training Gram matrix (``kernel="precomputed"``), feature matrix (kernel by name or
            callable), or whatever the kernel transformer accepts (e.g. a
            :class:`skcontact.ContactSets` of ``n_train`` sets).
        y : array-like of shape (n_train,)
            Class labels (at least two classes).
        sample_weight : array-like of shape (n_train,), default=None
            Non-negative per-sample weights; an integer weight is equivalent to repeating the
            sample.

        Returns
        -------
        self : KernelLogisticRegression
            The fitted estimator.
        """
        mode = self._check_params()
        previous = self._previous_solution() if self.warm_start else None
        K, y = self._train_gram(X, y, mode)
        y, classes, y_idx = self._encode_classes(y)
        self.classes_ = classes
        s = self._sample_weights(sample_weight, y, classes, y_idx)
        K = self._symmetric_gram(K)
        n_problems = 1 if classes.shape[0] == 2 else classes.shape[0]
        start = None
        if previous is not None:
            prev_classes, prev_coef, prev_intercept = previous
            if (
                prev_coef.shape == (n_problems, K.shape[0])
                and prev_classes.shape == classes.shape
                and np.array_equal(prev_classes, classes)
            ):
                start = (prev_coef, prev_intercept)
        self.dual_coef_, self.intercept_, self.n_iter_ = self._solve(K, y_idx, s, n_problems, start)
        return self

    def _previous_solution(self):
        """``(classes_, dual_coef_, intercept_)`` of the last fit, or None if never fitted."""
        try:
            return self.classes_, self.dual_coef_, self.intercept_
        except AttributeError:
            return None

    @staticmethod
    def _shift_indefinite(K):
        n = K.shape[0]
        lam_min = float(eigvalsh(K, subset_by_index=[0, 0])[0])
        scale = max(float(np.mean(np.diag(K))), np.finfo(float).tiny)
        shift = max(-lam_min, 0.0) + 1e-10 * scale
        warnings.warn(
            f"The training Gram matrix is not positive semi-definite (smallest eigenvalue "
            f"{lam_min:.3g}); fitting with K + {shift:.3g} * I.",
            UserWarning,
            stacklevel=5,
        )
        K_fit = K.copy()
        K_fit.flat[:: n + 1] += shift
        return K_fit

    # ----------------------------------------------------------------------------------------
    def decision_function(self, X):
        """Decision values (log-odds) ``f(x) = intercept_ + K(x, X_train) @ dual_coef_.T``.

        Parameters
        ----------
        X : array-like of shape (n_samples, n_train), (n_samples, n_features) or contact sets
            Gram rows ``K(X, X_train)`` (``kernel="precomputed"``), features, or inputs of the
            kernel transformer.

        Returns
        -------
        scores : ndarray of shape (n_samples,) or (n_samples, n_classes)
            For binary problems, positive values favour ``classes_[1]``; for multiclass, one
            one-vs-rest score per class.
        """
        if not hasattr(self, "dual_coef_"):
            check_is_fitted(self)  # raises NotFittedError
        return self._scores_of_rows(self._test_gram(X))

    def predict(self, X):
        """Predict class labels.

        Parameters
        ----------
        X : array-like of shape (n_samples, n_train), (n_samples, n_features) or contact sets
            As for :meth:`decision_function`.

        Returns
        -------
        y_pred : ndarray of shape (n_samples,)
            Predicted labels (the class with the largest probability).
        """
        return self._labels_of_scores(self.decision_function(X))

    def predict_log_proba(self, X):
        """Logarithm of the class probabilities, computed without underflow.

        Parameters
        ----------
        X : array-like of shape (n_samples, n_train), (n_samples, n_features) or contact sets
            As for :meth:`decision_function`.

        Returns
        -------
        log_proba : ndarray of shape (n_samples, n_classes)
            Log-probabilities of the classes in the order of ``classes_``.
        """
        scores = self.decision_function(X)
        if scores.ndim == 1:
            return np.column_stack([log_expit(-scores), log_expit(scores)])
        return _ovr_log_proba(scores)

    def predict_proba(self, X):
        """Class probabilities.

        Parameters
        ----------
        X : array-like of shape (n_samples, n_train), (n_samples, n_features) or contact sets
            As for :meth:`decision_function`.

        Returns
        -------
        proba : ndarray of shape (n_samples, n_classes)
            Probabilities of the classes in the order of ``classes_``; rows sum to one. For
            multiclass problems these are the one-vs-rest probabilities ``sigmoid(f_k)``
            normalised over the classes.
        """
        return self._proba_of_scores(self.decision_function(X))

    # Prediction from Gram rows, shared by the public methods and the online predictor
    # (skcontact.pipeline.online_predictor), so both give the same values bit for bit.
    def _scores_of_rows(self, K):
        """Decision values of float64 Gram rows ``K`` (checked finite afterwards)."""
        with np.errstate(over="ignore", invalid="ignore"):  # overflow is reported below
            scores = K @ self.dual_coef_.T + self.intercept_
        if not np.isfinite(scores).all():
            i = int(np.argwhere(~np.isfinite(scores))[0][0])
            raise ValueError(
                f"The decision value of sample {i} is not finite: its kernel values (up to "
                f"{float(np.abs(K[i]).max()):.3g}) overflow or are not finite; check the "
                "scale of the input."
            )
        if self.dual_coef_.shape[0] == 1:
            return scores.ravel()
        return scores

    def _labels_of_scores(self, scores):
        """Predicted labels of decision values."""
        if scores.ndim == 1:
            return self.classes_[(scores > 0).astype(np.intp)]
        return self.classes_[np.argmax(scores, axis=1)]

    @staticmethod
    def _proba_of_scores(scores):
        """Class probabilities of decision values."""
        if scores.ndim == 1:
            # [sigmoid(-s), sigmoid(s)] in place: element by element the values of
            # np.column_stack([expit(-s), expit(s)]), without the temporaries.
            proba = np.empty((scores.shape[0], 2))
            np.negative(scores, out=proba[:, 0])
            proba[:, 1] = scores
            return expit(proba, out=proba)
        return np.exp(_ovr_log_proba(scores))

    def _online_rows(self, K):
        """Gram rows that need no validation (the kernel step's own output), else None.

        A float64 2-D ndarray of the training width, when fitted with
        ``kernel="precomputed"`` on an array without feature names: exactly the input that
        ``_test_gram`` passes through after its finiteness check, which ``_scores_of_rows``
        repeats on the scores (a non-finite kernel value gives a non-finite score).
        """
        if (
            type(K) is np.ndarray
            and K.dtype == np.float64
            and K.ndim == 2
            and K.shape[0] > 0
            and K.shape[1] == getattr(self, "n_features_in_", -1)
            and isinstance(self.kernel, str)
            and self.kernel == "precomputed"
            and hasattr(self, "dual_coef_")
            and not hasattr(self, "feature_names_in_")
        ):
            return K
        return None
