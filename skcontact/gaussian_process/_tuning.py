"""Kernel hyperparameters (and ``C``) by the Laplace log-marginal likelihood, with L-BFGS-B."""

from __future__ import annotations

import numbers

import numpy as np
from scipy.optimize import minimize
from sklearn.base import clone
from sklearn.gaussian_process import GaussianProcessClassifier
from sklearn.gaussian_process.kernels import ConstantKernel as GPConstantKernel
from sklearn.gaussian_process.kernels import Kernel
from sklearn.utils import Bunch, check_random_state
from sklearn.utils._param_validation import Interval, validate_params
from sklearn.utils.multiclass import check_classification_targets
from sklearn.utils.validation import column_or_1d

from ._input import as_gp_input, to_contact_sets

__all__ = ["tune_kernel_hyperparameters"]

# Half-width (in log units, a factor e**2 = 7.4) of the boxes of the hyperparameter search,
# and the most boxes per optimiser run (see _trust_box_lbfgs).
_BOX_RADIUS = 2.0
_MAX_BOXES = 10


def _trust_box_lbfgs(objective, start, bounds, penalty, max_iter, radius=_BOX_RADIUS):
    """L-BFGS-B in boxes of half-width ``radius`` (log units) re-centred on each result.

    A plain L-BFGS-B run may start with a long projected step into a corner of the bounds
    (e.g. the largest ``C`` with the smallest standard deviations), where the Laplace
    approximation overflows or a poor local optimum is found. Here every run stays within
    ``radius`` of its starting point; a run ending on a face of its box (not on a bound)
    starts the next box there. Returns ``(theta, objective value)``.
    """
    theta = np.asarray(start, dtype=np.float64)
    value = objective(theta)[0]
    if not np.isfinite(value) or value >= penalty:
        return theta, np.inf
    iterations = 0
    for _ in range(_MAX_BOXES):
        lo = np.maximum(bounds[:, 0], theta - radius)
        hi = np.minimum(bounds[:, 1], theta + radius)
        res = minimize(
            objective,
            theta,
            jac=True,
            method="L-BFGS-B",
            bounds=np.column_stack([lo, hi]),
            options={"maxiter": max(max_iter - iterations, 1)},
        )
        iterations += int(res.nit)
        if not (np.isfinite(res.fun) and res.fun < value):
            break
        improvement = value - res.fun
        theta, value = res.x, res.fun
        on_face = (
            (np.isclose(theta, lo) & (lo > bounds[:, 0]))
            | (np.isclose(theta, hi) & (hi < bounds[:, 1]))
        ).any()
        if not on_face or improvement < 1e-6 * (1.0 + abs(value)) or iterations >= max_iter:
            break
    return theta, value


# Shared with LearnedKernelLogisticRegression, whose fit passes its parameters on.
TUNING_CONSTRAINTS = {
    "C": [Interval(numbers.Real, 0, np.inf, closed="neither")],
    "learn_C": ["boolean"],
    "C_bounds": [tuple, list],
    "n_restarts": [Interval(numbers.Integral, 0, None, closed="left")],
    "max_iter": [Interval(numbers.Integral, 1, None, closed="left")],
    "random_state": ["random_state"],
}


def _check_C_bounds(C_bounds):
    """``(low, high)`` of positive finite numbers with ``low <= high``."""
    ok = len(C_bounds) == 2 and all(
        isinstance(b, numbers.Real) and not isinstance(b, bool) and np.isfinite(b) and b > 0
        for b in C_bounds
    )
    if not ok or C_bounds[0] > C_bounds[1]:
        raise ValueError(
            "C_bounds must be a pair (low, high) of positive finite numbers with low <= high, "
            f"got {C_bounds!r}."
        )
    return float(C_bounds[0]), float(C_bounds[1])


@validate_params(
    {"kernel": [Kernel], "X": "no_validation", "y": ["array-like"], **TUNING_CONSTRAINTS},
    prefer_skip_nested_validation=True,
)
def tune_kernel_hyperparameters(
    kernel,
    X,
    y,
    *,
    C=1.0,
    learn_C=True,
    C_bounds=(1e-2, 1e3),
    n_restarts=0,
    max_iter=100,
    random_state=None,
):
    """Fit kernel hyperparameters (and ``C``) by the Laplace log-marginal likelihood.

    The latent function of a Gaussian-process classifier with prior covariance ``C * k`` and
    the logistic likelihood has its posterior mode at the kernel logistic regression solution
    with regularisation ``C`` (without intercept), since the GP prior term
    ``f^T (C K)^-1 f / 2`` equals ``theta^T K theta / (2 C)`` for ``f = K theta``. The
    objective maximised here is the Laplace approximation of that model's log-marginal
    likelihood (Rasmussen and Williams, 2006, Section 3.4), computed by
    :class:`~sklearn.gaussian_process.GaussianProcessClassifier`, with its analytic gradient,
    by L-BFGS-B over the log-hyperparameters within their bounds. For more than two classes
    the objective is the sum of the one-vs-rest problems' likelihoods with one shared kernel.

    Parameters
    ----------
    kernel : sklearn.gaussian_process.kernels.Kernel
        Initial kernel, e.g. :class:`BhattacharyyaGPKernel` (ISO or ARD). Its ``theta`` is the
        starting point.
    X : ContactSets, list of (n_i, d) arrays, or NaN-padded array
        Training contact sets.
    y : array-like of shape (n_samples,)
        Class labels (at least two classes).
    C : float, default=1.0
        Amplitude of the prior covariance (KLR's ``C``), the starting value when ``learn_C``.
    learn_C : bool, default=True
        Whether ``C`` is learned too (within ``C_bounds``).
    C_bounds : pair of float, default=(1e-2, 1e3)
        Bounds of ``C``.
    n_restarts : int, default=0
        Extra optimiser runs from log-uniformly drawn starting points within the bounds; the
        best run is kept.
    max_iter : int, default=100
        L-BFGS-B iterations per run (all boxes together, see Notes).
    random_state : int, RandomState instance or None, default=None
        Draws the restarts' starting points.

    Notes
    -----
    Each run is a sequence of L-BFGS-B searches in boxes of half-width 2 (log units, a factor
    of 7.4 in every hyperparameter) intersected with the bounds, each box centred on the
    previous result while that result lies on a face of its box. This keeps the first steps
    from jumping into a corner of the bounds (where the Laplace approximation may overflow),
    a failure mode of a single unrestricted run on this objective.

    Returns
    -------
    result : Bunch
        ``kernel`` (the learned kernel, a clone), ``C`` (the learned or given ``C``),
        ``log_marginal_likelihood`` (at the optimum), ``initial_log_marginal_likelihood``,
        ``theta`` (log-hyperparameters of ``C * kernel``), ``n_evaluations`` (objective
        evaluations over all runs).

    Examples
    --------
    >>> import numpy as np
    >>> from skcontact.gaussian_process import BhattacharyyaGPKernel, tune_kernel_hyperparameters
    >>> rng = np.random.default_rng(0)
    >>> X = [rng.normal(loc=c, scale=0.3, size=(4, 2)) for c in (0, 1) * 10]
    >>> y = np.array([0, 1] * 10)
    >>> res = tune_kernel_hyperparameters(BhattacharyyaGPKernel(sigma0=[1.0, 1.0]), X, y)
    >>> bool(res.log_marginal_likelihood >= res.initial_log_marginal_likelihood)
    True
    """
    X = to_contact_sets(X)
    y = column_or_1d(y, warn=True)
    check_classification_targets(y)
    if y.shape[0] != len(X):
        raise ValueError(f"X has {len(X)} samples but y has {y.shape[0]} labels.")
    classes = np.unique(y)
    if classes.shape[0] < 2:
        raise ValueError(f"y needs at least two classes, got {classes.tolist()}.")
    C = float(C)
    if learn_C:
        lo, hi = _check_C_bounds(C_bounds)
        C = min(max(C, lo), hi)
    amplitude = GPConstantKernel(C, (lo, hi) if learn_C else "fixed")
    full = amplitude * clone(kernel)
    if full.n_dims == 0:
        raise ValueError("The kernel has no free hyperparameters to learn.")
    Xg = as_gp_input(X)
    targets = [y] if classes.shape[0] == 2 else [(y == c).astype(int) for c in classes]
    gpcs = [
        GaussianProcessClassifier(kernel=full, optimizer=None, warm_start=True).fit(Xg, t)
        for t in targets
    ]
    n_eval = 0

    penalty = None

    def objective(theta):
        nonlocal n_eval
        n_eval += 1
        value, grad = 0.0, np.zeros_like(theta)
        with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
            for gpc in gpcs:
                v, g = gpc.log_marginal_likelihood(theta, eval_gradient=True, clone_kernel=False)
                value += v
                grad += g
        if penalty is not None and not (np.isfinite(value) and np.all(np.isfinite(grad))):
            # The Laplace approximation overflowed (huge latent values at an extreme C):
            # a large finite value makes the line search back off instead of stopping.
            return penalty, np.zeros_like(theta)
        return -value, -grad

    bounds = full.bounds
    theta0 = np.clip(full.theta, bounds[:, 0], bounds[:, 1])
    initial = -objective(theta0)[0]
    if not np.isfinite(initial):
        raise ValueError(
            "The log-marginal likelihood is not finite at the initial hyperparameters; choose "
            "another starting point (smaller C or larger standard deviations)."
        )
    penalty = -initial + 1e3 * (1.0 + abs(initial))
    starts = [theta0]
    rng = check_random_state(random_state)
    for _ in range(int(n_restarts)):
        starts.append(rng.uniform(bounds[:, 0], bounds[:, 1]))
    best_theta, best_value = theta0, -initial
    for start in starts:
        theta, value = _trust_box_lbfgs(objective, start, bounds, penalty, int(max_iter))
        if value < best_value:
            best_theta, best_value = theta, value
    learned = full.clone_with_theta(best_theta)
    return Bunch(
        kernel=learned.k2,
        C=float(learned.k1.constant_value),
        log_marginal_likelihood=float(-best_value),
        initial_log_marginal_likelihood=float(initial),
        theta=best_theta,
        n_evaluations=n_eval,
    )
