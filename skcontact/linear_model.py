"""Kernel logistic regression (Kroemer et al., Section 2.4).

The classifier models the probability of the positive class as

.. math::

    p(y = 1 \\mid x) = \\sigma\\Big(\\theta_0 + \\sum_{j=1}^{m} \\theta_j k(x, x_j)\\Big),

with :math:`\\sigma(a) = 1 / (1 + e^{-a})`, and fits the weights by Newton's method (iteratively
reweighted least squares) in the dual, i.e. directly on the Gram matrix of the training samples.
"""

import contextlib
import dataclasses
import numbers
import threading
import warnings

import numpy as np
from numba import njit
from scipy.linalg import eigvalsh, lapack
from scipy.special import expit, log_expit, logsumexp
from sklearn.base import BaseEstimator, ClassifierMixin, clone
from sklearn.exceptions import ConvergenceWarning
from sklearn.metrics.pairwise import PAIRWISE_KERNEL_FUNCTIONS, pairwise_kernels
from sklearn.utils import get_tags
from sklearn.utils.class_weight import compute_class_weight
from sklearn.utils.multiclass import check_classification_targets
from sklearn.utils.validation import check_is_fitted, column_or_1d, validate_data

from ._estimator import CachedParamNamesMixin

__all__ = ["KernelLogisticRegression"]

# |y f| beyond this is treated as this value when forming the Newton weights. The weights are
# then ~1e-130 (instead of underflowing to 0 against a residual that overflows to inf); the
# gradient is unaffected to machine precision.
_MARGIN_CLIP = 600.0
# Armijo sufficient-decrease constant and the longest backtracking sequence.
_ARMIJO = 1e-4
_MAX_HALVINGS = 40
# Relative objective change treated as "flat" (rounding level) by the line search.
_FLAT = 64 * np.finfo(float).eps
# Chord (simplified-Newton) steps reuse the last factorisation once the last full Newton step
# moved the decision values by at most _CHORD_START, and are kept while each contracts the
# previous step by at least _CHORD_RATE.
_CHORD_START = 0.5
_CHORD_RATE = 0.25


# --------------------------------------------------------------------------------------------
# compiled helpers (the O(n) and O(n^2) element-wise work of one Newton step)
# --------------------------------------------------------------------------------------------
@njit(cache=True, nogil=True)
def _newton_weights(f, y, sqrt_s, c):
    """Square-root weights ``S`` and scaled working response ``C * t`` at decision values f.

    With z = y f, W = s sigma(z) sigma(-z) = S**2 and t = S f + sqrt(s) y exp(-z / 2), so that
    S * t = W f - s (p - y01) without ever dividing by S.
    """
    n = f.shape[0]
    S = np.empty(n)
    ct = np.empty(n)
    for i in range(n):
        z = y[i] * f[i]
        if z > _MARGIN_CLIP:
            z = _MARGIN_CLIP
        elif z < -_MARGIN_CLIP:
            z = -_MARGIN_CLIP
        h = 0.5 * z
        S[i] = sqrt_s[i] * 0.5 / np.cosh(h)
        ct[i] = c * (S[i] * f[i] + sqrt_s[i] * y[i] * np.exp(-h))
    return S, ct


@njit(cache=True, nogil=True)
def _fill_system(K, S, c, out):
    """Lower triangle of ``B = I + c * diag(S) K diag(S)`` into the C-ordered ``out``."""
    n = K.shape[0]
    for i in range(n):
        cs = c * S[i]
        for j in range(i):
            out[i, j] = cs * K[i, j] * S[j]
        out[i, i] = 1.0 + cs * K[i, i] * S[i]


@njit(cache=True, nogil=True)
def _symmetrize(K):
    """``(K + K.T) / 2`` (a new C-ordered array), ``max |K - K.T|`` and ``max |tril(K)|``.

    The lower triangle is computed row by row; the mirror copy works on 64 x 64 tiles so that
    the transposed writes stay in cache.
    """
    n = K.shape[0]
    out = np.empty((n, n))
    asym = 0.0
    scale = 0.0
    for i in range(n):
        for j in range(i + 1):
            a = K[i, j]
            b = K[j, i]
            asym = max(asym, abs(a - b))
            scale = max(scale, abs(a))
            out[i, j] = 0.5 * (a + b)
    tile = 64
    for i0 in range(0, n, tile):
        for j0 in range(0, i0 + 1, tile):
            for i in range(i0, min(i0 + tile, n)):
                for j in range(j0, min(j0 + tile, i)):
                    out[j, i] = out[i, j]
    return out, asym, scale


@njit(cache=True, nogil=True)
def _objective(f, y, s, c, theta, k_theta):
    """``c * sum_i s_i log(1 + exp(-y_i f_i)) + theta . K theta / 2``."""
    loss = 0.0
    pen = 0.0
    for i in range(f.shape[0]):
        m = -y[i] * f[i]
        if m > 0:
            loss += s[i] * (m + np.log1p(np.exp(-m)))
        else:
            loss += s[i] * np.log1p(np.exp(m))
        pen += theta[i] * k_theta[i]
    return c * loss + 0.5 * pen


@njit(cache=True, nogil=True)
def _residual(f, y, s, c, theta):
    """Dual residual ``theta + c s (p - y01)`` and ``c sum_i s_i (p_i - y01_i)``."""
    n = f.shape[0]
    r = np.empty(n)
    gamma = 0.0
    for i in range(n):
        z = y[i] * f[i]
        if z >= 0:
            e = np.exp(-z)
            q = e / (1.0 + e)
        else:
            q = 1.0 / (1.0 + np.exp(z))
        g = -c * s[i] * y[i] * q
        r[i] = theta[i] + g
        gamma += g
    return r, gamma


@njit(cache=True, nogil=True)
def _slope(f, y, s, c, d_f, k_theta, d_theta):
    """Directional derivative of the objective along (d_theta, d_b) (with d_f = K d_theta + d_b)."""
    g = 0.0
    pen = 0.0
    for i in range(f.shape[0]):
        z = y[i] * f[i]
        # d loss / d f_i = -y_i sigma(-z_i)
        if z >= 0:
            e = np.exp(-z)
            q = e / (1.0 + e)
        else:
            q = 1.0 / (1.0 + np.exp(z))
        g -= s[i] * y[i] * q * d_f[i]
        pen += k_theta[i] * d_theta[i]
    return c * g + pen


def _newton_direction(K, f, b, y, sqrt_s, C, fit_intercept, work):
    """Full Newton step from decision values f (intercept b): the new iterate (a, K a, b').

    Returns ``None`` if the Newton system is not positive definite, else
    ``(a, K a, b', factor)`` where ``factor = (U, S, B^{-1} S, S . B^{-1} S)`` is kept for
    chord steps (``None`` when no valid factor is available). See :func:`_newton_binary`.
    """
    S, ct = _newton_weights(f, y, sqrt_s, C)
    _fill_system(K, S, C, work)
    # ``work.T`` is a Fortran-ordered view whose upper triangle is the lower triangle of work.
    U, info = lapack.dpotrf(work.T, lower=0, clean=0, overwrite_a=1)
    if info != 0:
        return None
    if fit_intercept:
        rhs = np.empty((S.shape[0], 2), order="F")
        rhs[:, 0] = ct
        rhs[:, 1] = S
        sol, _ = lapack.dpotrs(U, rhs, lower=0, overwrite_b=1)
        x1 = sol[:, 0]
        x2 = sol[:, 1]
        denom = S @ x2
        if denom > 0:
            beta = (S @ x1) / denom
            factor = (U, S, x2.copy(), denom)
        else:  # all weights underflowed: keep the intercept
            beta = C * b
            factor = None
        u = x1 - beta * x2
        b_new = beta / C
    else:
        u, _ = lapack.dpotrs(U, ct, lower=0, overwrite_b=1)
        b_new = 0.0
        factor = (U, S, None, None)
    a = S * u
    return a, K @ a, b_new, factor


def _chord_direction(K, factor, f, y, s, C, theta):
    """Simplified-Newton step (d_theta, K d_theta, d_b) with a frozen factorisation.

    With the factor of the current point this is exactly the Newton step.
    """
    U, S, x2, denom = factor
    r, gamma = _residual(f, y, s, C, theta)
    x1, _ = lapack.dpotrs(U, C * (S * (K @ r)), lower=0, overwrite_b=1)
    if x2 is not None:
        beta = (S @ x1 - gamma) / denom
        u = x1 - beta * x2
        d_b = beta / C
    else:
        u = x1
        d_b = 0.0
    d_theta = S * u - r
    return d_theta, K @ d_theta, d_b


# Below this many training samples the Newton systems are too small for a multithreaded BLAS
# to help, and on a busy machine its threads slow each factorisation down by up to 10x (the
# paper's protocol fits ~10^5 such models); they are solved on one BLAS thread.
_SINGLE_THREAD_BLAS_BELOW = 512


class _OneBlasThread:
    """Reference-counted "one BLAS thread" section, safe when entered from several threads.

    The BLAS thread count is process-wide: the first thread to enter limits it, the last one
    to leave restores the previous setting (a plain ``threadpoolctl`` context per thread could
    restore the limit in the wrong order and leave BLAS single-threaded for good).
    """

    def __init__(self):
        self._lock = threading.Lock()
        self._depth = 0
        self._context = None
        self._controller = None  # created on first use (inspecting the BLAS libraries is slow)

    def __enter__(self):
        with self._lock:
            if self._depth == 0:
                if self._controller is None:
                    from threadpoolctl import ThreadpoolController

                    self._controller = ThreadpoolController()
                self._context = self._controller.limit(limits=1, user_api="blas")
                self._context.__enter__()
            self._depth += 1
        return self

    def __exit__(self, *exc):
        with self._lock:
            self._depth -= 1
            if self._depth == 0:
                context, self._context = self._context, None
                context.__exit__(None, None, None)
        return False


_ONE_BLAS_THREAD = _OneBlasThread()


def _small_problem_blas_limit(n):
    """Context limiting BLAS to one thread for small Newton systems (no-op otherwise)."""
    if n >= _SINGLE_THREAD_BLAS_BELOW:
        return contextlib.nullcontext()
    return _ONE_BLAS_THREAD


def _newton_binary(K, y, s, C, fit_intercept, tol, max_iter, work):
    """Minimise ``C sum_i s_i log(1 + exp(-y_i f_i)) + theta^T K theta / 2`` with f = K theta + b.

    Parameters
    ----------
    K : ndarray of shape (n, n)
        Symmetric positive semi-definite training Gram matrix (C-contiguous float64).
    y : ndarray of shape (n,)
        Labels in {-1, +1} (float64).
    s : ndarray of shape (n,)
        Non-negative sample weights; both classes carry positive total weight.
    C, fit_intercept, tol, max_iter
        As in :class:`KernelLogisticRegression`.
    work : ndarray of shape (n, n)
        Scratch space for the Newton system (overwritten).

    Returns
    -------
    theta, b, n_iter, status
        ``status`` is ``"converged"``, ``"max_iter"``, ``"line_search"`` or ``"not_pd"``.

    Notes
    -----
    Setting the gradient of the objective to zero and factoring out K (which is legitimate for
    every K, singular or not, because it selects the representer solution
    ``theta = -C s (p - y01)``), a Newton step for the new iterate (a, b') reads::

        (I + C W K) a + C W 1 b' = W f - s (p - y01),     1^T a = 0 (with intercept),

    with W = diag(s p (1 - p)). Writing a = S u with S = W^(1/2) gives the symmetric system::

        [B    S1] [u   ]   [C t]
        [1^T S 0] [C b'] = [ 0 ],   B = I + C S K S,

    whose block B has all eigenvalues >= 1: one Cholesky factorisation per Newton step, no
    jitter on K, and no K W K product. The intercept comes from a Schur complement (a second
    right-hand side of the same factorisation). Steps are safeguarded by Armijo backtracking on
    the exact objective, which is cheap because all quantities along the step are O(n) updates.

    Close to the optimum the weights W hardly change, so the last factorisation is reused for
    simplified-Newton ("chord") steps, each costing two matrix-vector products instead of a
    factorisation. With the residual r = theta + C s (p - y01) and the frozen S, the step is
    d_theta = -r + S u with::

        [B    S1] [u      ]   [C S K r          ]
        [1^T S 0] [C d_b  ] = [C 1^T s (p - y01)]

    A chord step is kept only if it contracts the previous step by at least ``_CHORD_RATE`` and
    decreases the objective; otherwise a fresh Newton step is taken.
    """
    n = K.shape[0]
    sqrt_s = np.sqrt(s)
    theta = np.zeros(n)
    k_theta = np.zeros(n)
    if fit_intercept:
        w_pos = s[y > 0].sum()
        w_neg = s[y < 0].sum()
        b = float(np.log(w_pos / w_neg))
    else:
        b = 0.0
    f = np.full(n, b)
    obj = _objective(f, y, s, C, theta, k_theta)
    status = "max_iter"
    n_iter = 0
    # factorisation available for chord steps: (U, S, B^{-1} S, denominator)
    factor = None
    prev_step = np.inf
    while n_iter < max_iter:
        if factor is not None and prev_step <= _CHORD_START:
            d_theta, d_k_theta, d_b = _chord_direction(K, factor, f, y, s, C, theta)
            d_f = d_k_theta + d_b
            step = np.abs(d_f).max()
            if step <= tol or step <= _CHORD_RATE * prev_step:
                slope = _slope(f, y, s, C, d_f, k_theta, d_theta)
                theta_t = theta + d_theta
                k_theta_t = k_theta + d_k_theta
                f_t = f + d_f
                obj_t = _objective(f_t, y, s, C, theta_t, k_theta_t)
                if step <= tol or (slope < 0 and obj_t <= obj + _ARMIJO * slope):
                    n_iter += 1
                    theta, k_theta, f, obj = theta_t, k_theta_t, f_t, obj_t
                    b += d_b
                    prev_step = step
                    if step <= tol:
                        status = "converged"
                        break
                    continue
            # the chord step was not good enough: refactorise at the current point
        n_iter += 1
        newton = _newton_direction(K, f, b, y, sqrt_s, C, fit_intercept, work)
        if newton is None:
            status = "not_pd"
            break
        a, k_a, b_new, factor = newton
        f_new = k_a + b_new
        d_f = f_new - f
        step = np.abs(d_f).max()
        if step <= tol:
            theta, k_theta, b, f = a, k_a, b_new, f_new
            status = "converged"
            break
        d_theta = a - theta
        d_k_theta = k_a - k_theta
        slope = _slope(f, y, s, C, d_f, k_theta, d_theta)
        if slope >= 0:
            # Not a descent direction: the objective is flat to machine precision.
            status = "converged"
            break
        t = 1.0
        accepted = False
        for _ in range(_MAX_HALVINGS):
            f_t = f + t * d_f
            theta_t = theta + t * d_theta
            k_theta_t = k_theta + t * d_k_theta
            obj_t = _objective(f_t, y, s, C, theta_t, k_theta_t)
            if obj_t <= obj + _ARMIJO * t * slope or obj_t - obj <= _FLAT * abs(obj):
                accepted = True
                break
            t *= 0.5
        if not accepted:
            status = "line_search"
            break
        theta, k_theta, f, obj = theta_t, k_theta_t, f_t, obj_t
        b = b + t * (b_new - b)
        prev_step = step if t == 1.0 else np.inf
    return theta, b, n_iter, status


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


def _is_kernel_object(kernel):
    return (
        not isinstance(kernel, (str, type))
        and hasattr(kernel, "fit")
        and hasattr(kernel, "transform")
    )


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
    ):
        self.C = C
        self.kernel = kernel
        self.kernel_params = kernel_params
        self.fit_intercept = fit_intercept
        self.tol = tol
        self.max_iter = max_iter
        self.class_weight = class_weight

    # ----------------------------------------------------------------------------------------
    def __sklearn_tags__(self):
        tags = super().__sklearn_tags__()
        kernel = self.kernel
        if _is_kernel_object(kernel):
            try:
                kernel_input = get_tags(kernel).input_tags
            except Exception:  # not a scikit-learn estimator: keep the defaults
                kernel_input = None
            if kernel_input is not None:
                tags.input_tags = dataclasses.replace(kernel_input, pairwise=False)
            else:
                tags.input_tags.pairwise = False
        else:
            is_precomputed = isinstance(kernel, str) and kernel == "precomputed"
            tags.input_tags.pairwise = is_precomputed
            tags.input_tags.sparse = not is_precomputed
        return tags

    # ----------------------------------------------------------------------------------------
    def _mode(self):
        kernel = self.kernel
        if isinstance(kernel, str):
            if kernel == "precomputed":
                return "precomputed"
            if kernel not in PAIRWISE_KERNEL_FUNCTIONS:
                raise ValueError(
                    f"kernel={kernel!r} is not supported: use 'precomputed', one of "
                    f"{sorted(PAIRWISE_KERNEL_FUNCTIONS)}, a callable, or a kernel transformer "
                    "object with fit(X) and transform(X)."
                )
            return "pairwise"
        if isinstance(kernel, type):
            raise TypeError(
                f"kernel must be an instance, got the class {kernel.__name__}; "
                f"use kernel={kernel.__name__}(...)."
            )
        if _is_kernel_object(kernel):
            return "object"
        if callable(kernel):
            return "pairwise"
        raise TypeError(
            "kernel must be 'precomputed', a pairwise kernel name, a callable or an object with "
            f"fit(X) and transform(X); got {type(kernel).__name__}."
        )

    def _check_params(self):
        C = self.C
        if not isinstance(C, numbers.Real) or isinstance(C, bool) or not np.isfinite(C) or C <= 0:
            raise ValueError(f"C must be a positive finite number, got {C!r}.")
        if not isinstance(self.tol, numbers.Real) or not self.tol >= 0:
            raise ValueError(f"tol must be a non-negative number, got {self.tol!r}.")
        if (
            not isinstance(self.max_iter, numbers.Integral)
            or isinstance(self.max_iter, bool)
            or self.max_iter < 1
        ):
            raise ValueError(f"max_iter must be a positive integer, got {self.max_iter!r}.")
        mode = self._mode()
        if self.kernel_params is not None:
            if mode != "pairwise":
                raise ValueError(
                    "kernel_params is only used with a kernel given by name or callable; "
                    f"got kernel_params={self.kernel_params!r} with kernel={self.kernel!r}."
                )
            if not isinstance(self.kernel_params, dict):
                raise TypeError(
                    f"kernel_params must be a dict or None, got {type(self.kernel_params)}."
                )
        cw = self.class_weight
        if not (cw is None or isinstance(cw, dict) or (isinstance(cw, str) and cw == "balanced")):
            raise ValueError(f"class_weight must be None, 'balanced' or a dict; got {cw!r}.")
        return mode

    def _pairwise(self, X, Y):
        params = self.kernel_params or {}
        return pairwise_kernels(X, Y, metric=self.kernel, filter_params=True, **params)

    def _train_gram(self, X, y, mode):
        if mode == "object":
            y = column_or_1d(y, warn=True)
            kernel = clone(self.kernel, safe=False)  # deep copy if not an estimator
            if hasattr(kernel, "fit_transform"):
                K = kernel.fit_transform(X)
            else:
                K = kernel.fit(X).transform(X)
            self.kernel_ = kernel
            K = np.asarray(K, dtype=np.float64)
            n = K.shape[0] if K.ndim == 2 else -1
            if K.ndim != 2 or K.shape[1] != n:
                raise ValueError(
                    f"The kernel object {type(kernel).__name__} returned an array of shape "
                    f"{K.shape} for the training data; expected a square Gram matrix."
                )
            if not np.all(np.isfinite(K)):
                raise ValueError(
                    f"The kernel object {type(kernel).__name__} returned non-finite values."
                )
            if y.shape[0] != n:
                raise ValueError(
                    f"X has {n} samples (Gram matrix {K.shape}) but y has {y.shape[0]} labels."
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
        mode = self._mode()
        if mode == "object":
            K = np.asarray(self.kernel_.transform(X), dtype=np.float64)
            n_train = self.dual_coef_.shape[1]
            if K.ndim != 2 or K.shape[1] != n_train:
                raise ValueError(
                    f"The kernel object {type(self.kernel_).__name__} returned an array of "
                    f"shape {K.shape}; expected (n_samples, {n_train})."
                )
            return K
        if mode == "precomputed":
            if _is_plain_finite_matrix(X) and X.shape[1] == getattr(self, "n_features_in_", -1):
                if not hasattr(self, "feature_names_in_"):
                    return X
            X = validate_data(self, X, dtype=np.float64, reset=False)
            return X
        X = validate_data(self, X, accept_sparse=("csr", "csc"), dtype=np.float64, reset=False)
        return self._pairwise(X, self.X_fit_)

    # ----------------------------------------------------------------------------------------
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
        K, y = self._train_gram(X, y, mode)
        n = K.shape[0]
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
        self.classes_ = classes
        s = _check_sample_weight(sample_weight, n)
        if self.class_weight is not None:
            if isinstance(self.class_weight, dict):
                unknown = set(self.class_weight) - set(classes.tolist())
                if unknown:
                    raise ValueError(
                        f"class_weight has keys {sorted(unknown, key=str)} that are not class "
                        f"labels; classes={classes}."
                    )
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

        K, asym, scale = _symmetrize(K)
        if asym > 1e-6 * max(scale, np.finfo(float).tiny):
            raise ValueError(
                "The training Gram matrix must be symmetric (max |K - K.T| = "
                f"{asym:.3g}). With kernel='precomputed', fit takes K(X_train, X_train)."
            )

        n_problems = 1 if classes.shape[0] == 2 else classes.shape[0]
        C = float(self.C)
        tol = float(self.tol)
        max_iter = int(self.max_iter)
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
            with _small_problem_blas_limit(n):
                theta, b, it, status = _newton_binary(
                    K_fit, y_pm, s, C, fit_intercept, tol, max_iter, work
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
            if status == "max_iter":
                warnings.warn(
                    f"KernelLogisticRegression did not converge in max_iter={max_iter} Newton "
                    f"iterations (tol={tol}); increase max_iter or decrease C.",
                    ConvergenceWarning,
                    stacklevel=2,
                )
            elif status == "line_search":
                warnings.warn(
                    "KernelLogisticRegression: the line search could not decrease the "
                    f"objective after {it} Newton iterations; the result may be inaccurate.",
                    ConvergenceWarning,
                    stacklevel=2,
                )
            dual_coef[k] = theta
            intercept[k] = b
            n_iter[k] = it
            k += 1
        self.dual_coef_ = dual_coef
        self.intercept_ = intercept
        self.n_iter_ = n_iter
        return self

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
            stacklevel=3,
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
        check_is_fitted(self)
        K = self._test_gram(X)
        scores = K @ self.dual_coef_.T + self.intercept_
        if self.dual_coef_.shape[0] == 1:
            return scores.ravel()
        return scores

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
        scores = self.decision_function(X)
        if scores.ndim == 1:
            return self.classes_[(scores > 0).astype(np.intp)]
        return self.classes_[np.argmax(scores, axis=1)]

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
        scores = self.decision_function(X)
        if scores.ndim == 1:
            return np.column_stack([expit(-scores), expit(scores)])
        return np.exp(_ovr_log_proba(scores))
