"""Learned kernel hyperparameters: the Bhattacharyya kernel as a Gaussian-process kernel.

Grid search over the hyperparameter covariance ``Sigma0`` grows exponentially with the
number of per-dimension (ARD) standard deviations (Kroemer et al., 2018, Section 3.3.2). This
module makes the hyperparameters differentiable instead:

* :class:`BhattacharyyaGPKernel` -- the Bhattacharyya kernel as a
  :class:`sklearn.gaussian_process.kernels.Kernel` on contact sets, with hyperparameters
  ``log sigma_p``, ``log sigma_n`` (ISO) or ``log sigma0`` per dimension (ARD) and analytic
  gradients, so that :class:`~sklearn.gaussian_process.GaussianProcessClassifier` can fit
  them by maximising its (Laplace) log-marginal likelihood;
* :class:`ContactCountGPKernel` -- the contact-count kernel likewise (learn
  ``BhattacharyyaGPKernel() * ContactCountGPKernel()`` together);
* :func:`as_gp_input` -- contact sets in the form ``GaussianProcessClassifier`` accepts;
* :func:`tune_kernel_hyperparameters` -- maximises the Laplace log-marginal likelihood of
  ``C * kernel`` with L-BFGS-B (summed over the one-vs-rest problems of a multiclass task);
* :class:`LearnedKernelLogisticRegression` -- kernel logistic regression whose kernel
  hyperparameters and ``C`` are set that way instead of by a grid search;
* :func:`as_kernel_transformer`, :class:`GPKernelTransformer` -- (learned)
  Gaussian-process kernels as kernel transformers (``fit`` / ``transform`` returning Gram
  rows).

Gradient of the Bhattacharyya kernel
------------------------------------
With ``Sigma_i = C_i + Sigma0 + reg I``, ``Sigma0 = diag(s)``, ``s_k = sigma_k**2``,
``S = (Sigma_i + Sigma_j) / 2``, ``dmu = mu_i - mu_j`` and ``k = exp(-D_B)``,

``D_B = 1/8 dmu^T S^-1 dmu + 1/2 ln det S - 1/4 ln det Sigma_i - 1/4 ln det Sigma_j``.

Since ``d Sigma_i / d s_k = d S / d s_k = E_kk``,

``d D_B / d s_k = -1/8 (S^-1 dmu)_k**2 + 1/2 (S^-1)_kk - 1/4 (Sigma_i^-1)_kk
- 1/4 (Sigma_j^-1)_kk``,

``d k / d log sigma_k = -k * 2 s_k * d D_B / d s_k``; a shared ``sigma`` (ISO ``sigma_p``)
sums the terms of its dimensions. Pairs with an empty set have constant values (0 or 1) and
zero gradient.
"""

from __future__ import annotations

import numbers

import numba
import numpy as np
from scipy.optimize import minimize
from sklearn.base import BaseEstimator, ClassifierMixin, TransformerMixin, clone
from sklearn.gaussian_process import GaussianProcessClassifier
from sklearn.gaussian_process.kernels import ConstantKernel as GPConstantKernel
from sklearn.gaussian_process.kernels import GenericKernelMixin, Hyperparameter, Kernel
from sklearn.gaussian_process.kernels import Product as GPProduct
from sklearn.gaussian_process.kernels import Sum as GPSum
from sklearn.utils import Bunch, check_random_state
from sklearn.utils.multiclass import check_classification_targets
from sklearn.utils.validation import check_is_fitted, column_or_1d

from ._contact_sets import ContactSets, check_contact_sets
from ._estimator import CachedParamNamesMixin
from .kernels._base import contact_input_tags
from .kernels._bhattacharyya import BhattacharyyaKernel, _check_reg_covar
from .kernels._compose import ConstantKernel, ProductKernel, SumKernel
from .kernels._count import ContactCountKernel
from .kernels._gaussian import build_sigma0, set_moments
from .linear_model import KernelLogisticRegression

__all__ = [
    "BhattacharyyaGPKernel",
    "ContactCountGPKernel",
    "GPKernelTransformer",
    "LearnedKernelLogisticRegression",
    "as_gp_input",
    "as_kernel_transformer",
    "tune_kernel_hyperparameters",
]

_NJIT = {"cache": True, "nogil": True, "fastmath": False, "error_model": "numpy"}
# Half-width (in log units, a factor e**2 = 7.4) of the boxes of the hyperparameter search,
# and the most boxes per optimiser run (see _trust_box_lbfgs).
_BOX_RADIUS = 2.0
_MAX_BOXES = 10


# --------------------------------------------------------------------------------------------
# compiled loops
# --------------------------------------------------------------------------------------------
@numba.njit(**_NJIT)
def _cholesky(A, L):
    """Lower Cholesky factor of the symmetric ``A`` into ``L``; False if not positive definite."""
    d = A.shape[0]
    for j in range(d):
        s = A[j, j]
        for m in range(j):
            s -= L[j, m] * L[j, m]
        if not s > 0.0:
            return False
        ljj = np.sqrt(s)
        L[j, j] = ljj
        for i in range(j + 1, d):
            t = A[i, j]
            for m in range(j):
                t -= L[i, m] * L[j, m]
            L[i, j] = t / ljj
        for i in range(j):
            L[i, j] = 0.0
    return True


@numba.njit(**_NJIT)
def _inverse_diagonal(L, Linv, out):
    """``diag(A^-1)`` from the Cholesky factor ``L`` of ``A`` (``Linv`` is workspace)."""
    d = L.shape[0]
    for c in range(d):
        for r in range(d):
            Linv[r, c] = 0.0
        Linv[c, c] = 1.0 / L[c, c]
        for r in range(c + 1, d):
            t = 0.0
            for m in range(c, r):
                t -= L[r, m] * Linv[m, c]
            Linv[r, c] = t / L[r, r]
    for k in range(d):
        t = 0.0
        for r in range(k, d):
            t += Linv[r, k] * Linv[r, k]
        out[k] = t


@numba.njit(**_NJIT)
def _set_terms(covs, counts, diag_add):
    """``ln det Sigma_i`` and ``diag(Sigma_i^-1)``; returns the first failing set or -1."""
    n, d = covs.shape[0], covs.shape[1]
    logdet = np.zeros(n)
    invdiag = np.zeros((n, d))
    A = np.empty((d, d))
    L = np.empty((d, d))
    W = np.empty((d, d))
    for i in range(n):
        if counts[i] == 0:
            continue
        for a in range(d):
            for b in range(d):
                A[a, b] = covs[i, a, b]
            A[a, a] += diag_add[a]
        if not _cholesky(A, L):
            return logdet, invdiag, i
        t = 0.0
        for a in range(d):
            t += np.log(L[a, a])
        logdet[i] = 2.0 * t
        _inverse_diagonal(L, W, invdiag[i])
    return logdet, invdiag, -1


@numba.njit(**_NJIT)
def _pair(mx, cx, ldx, ivx, my, cy, ldy, ivy, diag_add, A, L, W, dmu, v, sdiag, dD):
    """``D_B`` of one pair and ``dD_B / ds_k`` into ``dD``; returns (D_B, ok)."""
    d = mx.shape[0]
    for a in range(d):
        for b in range(d):
            A[a, b] = 0.5 * (cx[a, b] + cy[a, b])
        A[a, a] += diag_add[a]
        dmu[a] = mx[a] - my[a]
    if not _cholesky(A, L):
        return 0.0, False
    logdet = 0.0
    for a in range(d):
        logdet += np.log(L[a, a])
    logdet *= 2.0
    # v = S^-1 dmu by forward and back substitution
    for a in range(d):
        t = dmu[a]
        for m in range(a):
            t -= L[a, m] * v[m]
        v[a] = t / L[a, a]
    for a in range(d - 1, -1, -1):
        t = v[a]
        for m in range(a + 1, d):
            t -= L[m, a] * v[m]
        v[a] = t / L[a, a]
    q = 0.0
    for a in range(d):
        q += dmu[a] * v[a]
    _inverse_diagonal(L, W, sdiag)
    for a in range(d):
        dD[a] = -0.125 * v[a] * v[a] + 0.5 * sdiag[a] - 0.25 * ivx[a] - 0.25 * ivy[a]
    return 0.125 * q + 0.5 * logdet - 0.25 * (ldx + ldy), True


@numba.njit(**_NJIT)
def _gram_gradient(means, covs, counts, logdet, invdiag, diag_add, scale, group, n_theta):
    """Symmetric Gram matrix and its gradient w.r.t. the log standard deviations.

    ``scale[k] = 2 s_k`` and ``group[k]`` the hyperparameter of dimension ``k`` (-1: none).
    Returns ``K``, ``G`` of shape (n, n, n_theta) and the first failing pair (or -1, -1).
    """
    n, d = means.shape
    K = np.zeros((n, n))
    G = np.zeros((n, n, n_theta))
    A = np.empty((d, d))
    L = np.empty((d, d))
    W = np.empty((d, d))
    dmu = np.empty(d)
    v = np.empty(d)
    sdiag = np.empty(d)
    dD = np.empty(d)
    for i in range(n):
        for j in range(i, n):
            ei = counts[i] == 0
            ej = counts[j] == 0
            if ei or ej:
                K[i, j] = 1.0 if (ei and ej) else 0.0
                K[j, i] = K[i, j]
                continue
            if i == j:
                K[i, i] = 1.0
                continue
            D, ok = _pair(
                means[i], covs[i], logdet[i], invdiag[i],
                means[j], covs[j], logdet[j], invdiag[j],
                diag_add, A, L, W, dmu, v, sdiag, dD,
            )  # fmt: skip
            if not ok:
                return K, G, i, j
            k = np.exp(-D)
            if k > 1.0:
                k = 1.0
            K[i, j] = k
            K[j, i] = k
            for a in range(d):
                g = group[a]
                if g >= 0:
                    G[i, j, g] -= k * scale[a] * dD[a]
            for g in range(n_theta):
                G[j, i, g] = G[i, j, g]
    return K, G, -1, -1


# --------------------------------------------------------------------------------------------
# input conversion
# --------------------------------------------------------------------------------------------
class _GPContactSet:
    """One contact set as an opaque scalar object (an element of :func:`as_gp_input`).

    NumPy and scikit-learn's validation treat it as a single object, so a 1-D object array of
    them passes ``check_array(..., dtype=None, ensure_2d=False)``.
    """

    __slots__ = ("points",)

    def __init__(self, points):
        self.points = points

    def __getstate__(self):
        return self.points

    def __setstate__(self, state):
        self.points = state

    def __repr__(self):
        return f"<contact set: {self.points.shape[0]} contacts, d={self.points.shape[1]}>"


def as_gp_input(X):
    """Contact sets in the form :class:`~sklearn.gaussian_process.GaussianProcessClassifier` takes.

    Gaussian-process estimators validate ``X`` with :func:`sklearn.utils.check_array` even for
    kernels on generic objects, which rejects ragged sets. This returns a 1-D object array
    with one opaque element per set, which passes that validation and which
    :class:`BhattacharyyaGPKernel` (like every function here) accepts.

    Parameters
    ----------
    X : ContactSets, list of (n_i, d) arrays, or NaN-padded (n_samples, max_n, d) array
        Contact sets.

    Returns
    -------
    ndarray of object of shape (n_samples,)
        One element per set.

    Examples
    --------
    >>> import numpy as np
    >>> from skcontact.gaussian_process import as_gp_input
    >>> Xg = as_gp_input([np.zeros((2, 3)), np.ones((1, 3))])
    >>> Xg.shape, Xg.dtype
    ((2,), dtype('O'))
    """
    X = check_contact_sets(X)
    out = np.empty(len(X), dtype=object)
    for i, x in enumerate(X):
        out[i] = _GPContactSet(x)
    return out


def _to_contact_sets(X, name="X", n_features=None):
    if isinstance(X, ContactSets):
        return check_contact_sets(X, n_features=n_features, name=name)
    if isinstance(X, np.ndarray) and X.dtype == object and X.ndim == 1:
        items = list(X)
    elif isinstance(X, list | tuple):
        items = list(X)
    else:
        return check_contact_sets(X, n_features=n_features, name=name)
    if items and all(isinstance(x, _GPContactSet) for x in items):
        width = items[0].points.shape[1]
        return check_contact_sets(
            [x.points for x in items], n_features=n_features or width, name=name
        )
    return check_contact_sets(items, n_features=n_features, name=name)


# --------------------------------------------------------------------------------------------
# the Gaussian-process kernel
# --------------------------------------------------------------------------------------------
def _check_bounds(bounds, name):
    if isinstance(bounds, str):
        if bounds != "fixed":
            raise ValueError(f"{name} must be a (low, high) pair or 'fixed', got {bounds!r}.")
        return bounds
    arr = np.asarray(bounds, dtype=np.float64)
    if arr.shape[-1] != 2 or not np.all(arr > 0) or not np.all(arr[..., 0] <= arr[..., 1]):
        raise ValueError(
            f"{name} must be positive (low, high) pairs with low <= high, got {bounds!r}."
        )
    return bounds


class _NormalisedSetKernelMixin:
    """``diag`` and ``is_stationary`` of the normalised Gaussian-process kernels on contact sets."""

    def diag(self, X):
        """Diagonal of ``K(X, X)``: ones (the kernel is normalised; ``k(empty, empty) = 1``).

        Parameters
        ----------
        X : contact sets
            Samples.

        Returns
        -------
        ndarray of shape (n_samples,)
            Ones.
        """
        return np.ones(len(_to_contact_sets(X)))

    def is_stationary(self):
        """Whether the kernel is stationary: no (it is not a function of ``X - Y``).

        Returns
        -------
        bool
            False.
        """
        return False


class BhattacharyyaGPKernel(_NormalisedSetKernelMixin, GenericKernelMixin, Kernel):
    """The Bhattacharyya kernel on contact sets as a Gaussian-process kernel.

    The same kernel as :class:`~skcontact.BhattacharyyaKernel` (Kroemer et al., 2018,
    Section 2.3), ``k(X_i, X_j) = exp(-D_B)`` between the Gaussian fits
    ``N(mu_i, C_i + Sigma0 + reg_covar I)``, as a
    :class:`sklearn.gaussian_process.kernels.Kernel`: its hyperparameters are the logarithms
    of the standard deviations in ``Sigma0``, with analytic gradients (see the module
    docstring), so :class:`~sklearn.gaussian_process.GaussianProcessClassifier` and
    :func:`tune_kernel_hyperparameters` can fit them by maximising a marginal likelihood
    instead of searching a grid. Combine it with scikit-learn's kernels as usual
    (``ConstantKernel() * BhattacharyyaGPKernel()``).

    ``X`` may be a :class:`~skcontact.ContactSets`, a list of ``(n_i, d)`` arrays, a
    NaN-padded array, or the output of :func:`as_gp_input` (the form
    ``GaussianProcessClassifier.fit`` accepts).

    Parameters
    ----------
    sigma_p : float, default=0.01
        ISO structure: standard deviation of the first ``n_position_dims`` dimensions
        (metres). A hyperparameter unless ``sigma0`` is given. Must be positive to be learned
        (its logarithm is the hyperparameter).
    sigma_n : float, default=0.1
        ISO structure: standard deviation of the remaining dimensions.
    sigma0 : float or array-like of shape (d,), default=None
        ARD structure: one standard deviation per dimension (an array), or one shared by all
        dimensions (a scalar). When given, it is the hyperparameter and ``sigma_p``,
        ``sigma_n`` are ignored.
    sigma_p_bounds : pair of float or "fixed", default=(1e-4, 1.0)
        Bounds of ``sigma_p``; ``"fixed"`` excludes it from the hyperparameters.
    sigma_n_bounds : pair of float or "fixed", default=(1e-3, 10.0)
        Bounds of ``sigma_n``.
    sigma0_bounds : pair of float, array of pairs or "fixed", default=(1e-4, 10.0)
        Bounds of every entry of ``sigma0``.
    n_position_dims : int, default=3
        Number of leading position dimensions (ISO structure).
    reg_covar : float, default=1e-6
        Variance added to every dimension of every set's covariance (see
        :class:`~skcontact.BhattacharyyaKernel`); not a hyperparameter.

    Examples
    --------
    >>> import numpy as np
    >>> from skcontact.gaussian_process import BhattacharyyaGPKernel
    >>> rng = np.random.default_rng(0)
    >>> X = [rng.normal(size=(n, 6)) for n in (1, 4, 3)]
    >>> kernel = BhattacharyyaGPKernel(sigma_p=0.5, sigma_n=0.5)
    >>> K, dK = kernel(X, eval_gradient=True)
    >>> K.shape, dK.shape, kernel.theta.round(3).tolist()
    ((3, 3), (3, 3, 2), [-0.693, -0.693])
    >>> ard = BhattacharyyaGPKernel(sigma0=np.full(6, 0.5))
    >>> ard(X, eval_gradient=True)[1].shape
    (3, 3, 6)
    """

    def __init__(
        self,
        sigma_p=0.01,
        sigma_n=0.1,
        sigma0=None,
        sigma_p_bounds=(1e-4, 1.0),
        sigma_n_bounds=(1e-3, 10.0),
        sigma0_bounds=(1e-4, 10.0),
        n_position_dims=3,
        reg_covar=1e-6,
    ):
        self.sigma_p = sigma_p
        self.sigma_n = sigma_n
        self.sigma0 = sigma0
        self.sigma_p_bounds = sigma_p_bounds
        self.sigma_n_bounds = sigma_n_bounds
        self.sigma0_bounds = sigma0_bounds
        self.n_position_dims = n_position_dims
        self.reg_covar = reg_covar

    # ------------------------------------------------------------------ hyperparameters
    @property
    def _ard(self):
        return self.sigma0 is not None

    @property
    def hyperparameter_sigma_p(self):
        """Hyperparameter ``sigma_p`` (fixed under the ARD structure)."""
        bounds = _check_bounds(self.sigma_p_bounds, "sigma_p_bounds")
        return Hyperparameter("sigma_p", "numeric", bounds, fixed=self._ard or bounds == "fixed")

    @property
    def hyperparameter_sigma_n(self):
        """Hyperparameter ``sigma_n`` (fixed under the ARD structure)."""
        bounds = _check_bounds(self.sigma_n_bounds, "sigma_n_bounds")
        return Hyperparameter("sigma_n", "numeric", bounds, fixed=self._ard or bounds == "fixed")

    @property
    def hyperparameter_sigma0(self):
        """Hyperparameter ``sigma0`` (one entry per dimension; fixed under ISO)."""
        bounds = _check_bounds(self.sigma0_bounds, "sigma0_bounds")
        n = 1 if self.sigma0 is None else max(int(np.size(self.sigma0)), 1)
        fixed = (not self._ard) or (isinstance(bounds, str) and bounds == "fixed")
        return Hyperparameter("sigma0", "numeric", bounds, n_elements=n, fixed=fixed)

    # ------------------------------------------------------------------ structure
    def _structure(self, d):
        """Variances ``s`` of Sigma0 and the hyperparameter index of every dimension."""
        s = build_sigma0(d, self.sigma_p, self.sigma_n, self.sigma0, self.n_position_dims)
        group = np.full(d, -1, dtype=np.int64)
        index = 0
        for hp in self.hyperparameters:
            if hp.fixed:
                continue
            if hp.name == "sigma_p":
                group[: min(int(self.n_position_dims), d)] = index
                index += 1
            elif hp.name == "sigma_n":
                group[min(int(self.n_position_dims), d) :] = index
                index += 1
            elif hp.name == "sigma0":
                if np.ndim(self.sigma0) == 0:
                    group[:] = index
                    index += 1
                else:
                    group[:] = index + np.arange(d)
                    index += d
        return s, group, index

    def to_transformer(self, **kwargs):
        """The equivalent :class:`~skcontact.BhattacharyyaKernel` (a kernel transformer).

        Parameters
        ----------
        **kwargs : dict
            Extra parameters of the transformer (``n_jobs``, ``cache``).

        Returns
        -------
        BhattacharyyaKernel
            With the same ``sigma_p``, ``sigma_n``, ``sigma0``, ``n_position_dims`` and
            ``reg_covar``.
        """
        sigma0 = self.sigma0
        if sigma0 is not None:
            sigma0 = np.asarray(sigma0, dtype=np.float64).copy() if np.ndim(sigma0) else sigma0
            if np.ndim(sigma0) == 0:
                sigma0 = float(sigma0)
        return BhattacharyyaKernel(
            sigma_p=float(self.sigma_p),
            sigma_n=float(self.sigma_n),
            sigma0=sigma0,
            n_position_dims=self.n_position_dims,
            reg_covar=self.reg_covar,
            **kwargs,
        )

    # ------------------------------------------------------------------ evaluation
    def __call__(self, X, Y=None, eval_gradient=False):
        """Return ``K(X, Y)`` and optionally its gradient w.r.t. the log-hyperparameters.

        Parameters
        ----------
        X : ContactSets, list of (n_i, d) arrays, NaN-padded array or :func:`as_gp_input`
            Left argument.
        Y : same types as X, default=None
            Right argument; ``None`` means ``X``.
        eval_gradient : bool, default=False
            Also return the gradient (only when ``Y`` is None).

        Returns
        -------
        K : ndarray of shape (n_samples_X, n_samples_Y)
            Kernel values in ``[0, 1]``.
        K_gradient : ndarray of shape (n_samples_X, n_samples_X, n_dims)
            ``dK / d theta`` with ``theta`` the log standard deviations (when
            ``eval_gradient``).
        """
        X = _to_contact_sets(X)
        if Y is not None and eval_gradient:
            raise ValueError("Gradient can only be evaluated when Y is None.")
        if Y is not None:
            Y = _to_contact_sets(Y, name="Y", n_features=X.n_features if len(X) else None)
        transformer = self.to_transformer(cache=False)
        if not eval_gradient:
            if len(X) == 0 or (Y is not None and len(Y) == 0):
                return np.zeros((len(X), len(X) if Y is None else len(Y)))
            d = X.n_features
            params = transformer._effective_params(d)
            stats_X = transformer._set_statistics(X)
            stats_Y = None if Y is None else transformer._set_statistics(Y)
            return transformer._compute_gram(stats_X, stats_Y, params, n_jobs=None)
        d = X.n_features
        s, group, n_theta = self._structure(d)
        diag_add = s + _check_reg_covar(self.reg_covar)
        means, covs, counts = set_moments(X)
        logdet, invdiag, bad = _set_terms(covs, counts, diag_add)
        if bad >= 0:
            raise ValueError(
                f"X: sample {bad} has a singular covariance C_i + Sigma0 + reg_covar * I; use a "
                "positive reg_covar or positive standard deviations."
            )
        K, G, i, j = _gram_gradient(
            means, covs, counts, logdet, invdiag, diag_add, 2.0 * s, group, n_theta
        )
        if i >= 0:
            raise ValueError(f"X: samples {i} and {j} give a singular average covariance.")
        return K, G

    def __repr__(self):
        if self._ard:
            sigma = np.round(np.atleast_1d(np.asarray(self.sigma0, dtype=float)), 5).tolist()
            return f"BhattacharyyaGP(sigma0={sigma})"
        return f"BhattacharyyaGP(sigma_p={self.sigma_p:.4g}, sigma_n={self.sigma_n:.4g})"


class ContactCountGPKernel(_NormalisedSetKernelMixin, GenericKernelMixin, Kernel):
    """RBF kernel on ``log(1 + n_i)`` (number of contacts) as a Gaussian-process kernel.

    ``k(X_i, X_j) = exp(-gamma * (log(1 + n_i) - log(1 + n_j))**2)``, the kernel of
    :class:`~skcontact.kernels.ContactCountKernel`, with hyperparameter ``log gamma`` and
    ``dk / d log gamma = -gamma * (log(1 + n_i) - log(1 + n_j))**2 * k``. Multiply it with
    :class:`BhattacharyyaGPKernel` to learn the composite kernel's hyperparameters together.

    Parameters
    ----------
    gamma : float, default=1.0
        Inverse squared length scale on ``log(1 + n)`` (positive to be learned).
    gamma_bounds : pair of float or "fixed", default=(1e-3, 1e3)
        Bounds of ``gamma``.

    Examples
    --------
    >>> import numpy as np
    >>> from skcontact.gaussian_process import BhattacharyyaGPKernel, ContactCountGPKernel
    >>> X = [np.zeros((n, 3)) for n in (1, 2, 4)]
    >>> kernel = BhattacharyyaGPKernel(sigma_p=0.1) * ContactCountGPKernel(gamma=2.0)
    >>> K, dK = kernel(X, eval_gradient=True)
    >>> K.shape, dK.shape
    ((3, 3), (3, 3, 3))
    """

    def __init__(self, gamma=1.0, gamma_bounds=(1e-3, 1e3)):
        self.gamma = gamma
        self.gamma_bounds = gamma_bounds

    @property
    def hyperparameter_gamma(self):
        """Hyperparameter ``gamma``."""
        return Hyperparameter("gamma", "numeric", _check_bounds(self.gamma_bounds, "gamma_bounds"))

    def __call__(self, X, Y=None, eval_gradient=False):
        """Return ``K(X, Y)`` and optionally its gradient w.r.t. ``log gamma``.

        Parameters
        ----------
        X : ContactSets, list of (n_i, d) arrays, NaN-padded array or :func:`as_gp_input`
            Left argument.
        Y : same types as X, default=None
            Right argument; ``None`` means ``X``.
        eval_gradient : bool, default=False
            Also return the gradient (only when ``Y`` is None).

        Returns
        -------
        K : ndarray of shape (n_samples_X, n_samples_Y)
            Kernel values.
        K_gradient : ndarray of shape (n_samples_X, n_samples_X, n_dims)
            Gradient (when ``eval_gradient``); ``n_dims`` is 0 with fixed bounds.
        """
        if Y is not None and eval_gradient:
            raise ValueError("Gradient can only be evaluated when Y is None.")
        gamma = float(self.gamma)
        if not np.isfinite(gamma) or gamma < 0:
            raise ValueError(f"gamma must be finite and non-negative, got {self.gamma!r}.")
        a = np.log1p(_to_contact_sets(X).counts.astype(np.float64))
        b = a if Y is None else np.log1p(_to_contact_sets(Y, name="Y").counts.astype(np.float64))
        sq = (a[:, None] - b[None, :]) ** 2
        K = np.exp(-gamma * sq)
        if not eval_gradient:
            return K
        if self.hyperparameter_gamma.fixed:
            return K, np.empty((len(a), len(a), 0))
        return K, (-gamma * sq * K)[:, :, None]

    def to_transformer(self, **kwargs):
        """The equivalent :class:`~skcontact.kernels.ContactCountKernel` (a transformer).

        Parameters
        ----------
        **kwargs : dict
            Extra parameters of the transformer (``n_jobs``, ``cache``).

        Returns
        -------
        ContactCountKernel
            With the same ``gamma``.
        """
        return ContactCountKernel(gamma=float(self.gamma), **kwargs)

    def __repr__(self):
        return f"ContactCountGP(gamma={self.gamma:.4g})"


def as_kernel_transformer(kernel):
    """Turn a (learned) Gaussian-process kernel into a contact-set kernel transformer.

    :class:`BhattacharyyaGPKernel` becomes :class:`~skcontact.BhattacharyyaKernel`,
    :class:`ContactCountGPKernel` becomes :class:`~skcontact.kernels.ContactCountKernel`,
    scikit-learn's ``Product``, ``Sum`` and ``ConstantKernel`` become
    :class:`~skcontact.kernels.ProductKernel`, :class:`~skcontact.kernels.SumKernel` and
    :class:`~skcontact.kernels.ConstantKernel` of the converted parts (so the Gram caches of
    the skcontact kernels are used); any other kernel is wrapped in
    :class:`GPKernelTransformer`.

    Parameters
    ----------
    kernel : sklearn.gaussian_process.kernels.Kernel
        The kernel.

    Returns
    -------
    transformer : object
        A kernel transformer with the same values.

    Examples
    --------
    >>> from sklearn.gaussian_process.kernels import ConstantKernel
    >>> from skcontact.gaussian_process import BhattacharyyaGPKernel, as_kernel_transformer
    >>> as_kernel_transformer(ConstantKernel(2.0) * BhattacharyyaGPKernel(sigma_p=0.05))
    (ConstantKernel(value=2.0) * BhattacharyyaKernel(sigma_p=0.05))
    """
    if isinstance(kernel, BhattacharyyaGPKernel | ContactCountGPKernel):
        return kernel.to_transformer()
    if isinstance(kernel, GPProduct):
        return ProductKernel(as_kernel_transformer(kernel.k1), as_kernel_transformer(kernel.k2))
    if isinstance(kernel, GPSum):
        return SumKernel(as_kernel_transformer(kernel.k1), as_kernel_transformer(kernel.k2))
    if type(kernel) is GPConstantKernel:
        return ConstantKernel(value=float(kernel.constant_value))
    return GPKernelTransformer(kernel)


# --------------------------------------------------------------------------------------------
# Gaussian-process kernels as kernel transformers
# --------------------------------------------------------------------------------------------
class GPKernelTransformer(TransformerMixin, CachedParamNamesMixin, BaseEstimator):
    """Use a Gaussian-process kernel as a kernel transformer (``fit`` / ``transform``).

    ``fit(X)`` remembers the training samples, ``transform(X)`` returns
    ``kernel(X, X_train)`` and ``fit_transform(X)`` the symmetric ``kernel(X)``, so a
    (learned) :class:`sklearn.gaussian_process.kernels.Kernel` plugs into
    :class:`~skcontact.linear_model.KernelLogisticRegression` or a pipeline.

    Parameters
    ----------
    kernel : sklearn.gaussian_process.kernels.Kernel
        A kernel accepting the samples (e.g. :class:`BhattacharyyaGPKernel` or
        ``ConstantKernel() * BhattacharyyaGPKernel()`` on contact sets).

    Attributes
    ----------
    X_fit_ : object
        The training samples (validated :class:`~skcontact.ContactSets` for kernels on
        contact sets).

    Examples
    --------
    >>> import numpy as np
    >>> from skcontact.gaussian_process import BhattacharyyaGPKernel, GPKernelTransformer
    >>> X = [np.zeros((1, 3)), np.ones((2, 3))]
    >>> GPKernelTransformer(BhattacharyyaGPKernel(sigma_p=1.0)).fit_transform(X).shape
    (2, 2)
    """

    def __init__(self, kernel):
        self.kernel = kernel

    def _prepare(self, X):
        if getattr(self.kernel, "requires_vector_input", True):
            return X
        return _to_contact_sets(X)

    def fit(self, X, y=None):
        """Remember the training samples.

        Parameters
        ----------
        X : contact sets or what the kernel accepts
            Training samples.
        y : None
            Ignored.

        Returns
        -------
        self : GPKernelTransformer
            The fitted transformer.
        """
        if not isinstance(self.kernel, Kernel):
            raise TypeError(
                "kernel must be a sklearn.gaussian_process.kernels.Kernel, got "
                f"{type(self.kernel).__name__}."
            )
        self.X_fit_ = self._prepare(X)
        return self

    def transform(self, X):
        """Kernel values between ``X`` and the training samples.

        Parameters
        ----------
        X : contact sets or what the kernel accepts
            Samples.

        Returns
        -------
        K : ndarray of shape (n_samples, n_train)
            ``kernel(X, X_train)``.
        """
        check_is_fitted(self, "X_fit_")
        return np.asarray(self.kernel(self._prepare(X), self.X_fit_), dtype=np.float64)

    def fit_transform(self, X, y=None):
        """Fit and return ``kernel(X)``.

        Parameters
        ----------
        X : contact sets or what the kernel accepts
            Training samples.
        y : None
            Ignored.

        Returns
        -------
        K : ndarray of shape (n_samples, n_samples)
            The training Gram matrix.
        """
        self.fit(X)
        return np.asarray(self.kernel(self.X_fit_), dtype=np.float64)

    def __sklearn_tags__(self):
        tags = super().__sklearn_tags__()
        tags.requires_fit = True
        if not getattr(self.kernel, "requires_vector_input", True):
            tags = contact_input_tags(tags)
        return tags


# --------------------------------------------------------------------------------------------
# hyperparameter learning by the Laplace log-marginal likelihood
# --------------------------------------------------------------------------------------------
def _check_C(C, name="C"):
    if isinstance(C, bool) or not isinstance(C, numbers.Real) or not np.isfinite(C) or C <= 0:
        raise ValueError(f"{name} must be a positive finite number, got {C!r}.")
    return float(C)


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
    if not isinstance(kernel, Kernel):
        raise TypeError(
            f"kernel must be a sklearn.gaussian_process.kernels.Kernel, got {type(kernel)}."
        )
    X = _to_contact_sets(X)
    y = column_or_1d(y, warn=True)
    check_classification_targets(y)
    if y.shape[0] != len(X):
        raise ValueError(f"X has {len(X)} samples but y has {y.shape[0]} labels.")
    classes = np.unique(y)
    if classes.shape[0] < 2:
        raise ValueError(f"y needs at least two classes, got {classes.tolist()}.")
    C = _check_C(C)
    if learn_C:
        lo, hi = (_check_C(b, "C_bounds") for b in C_bounds)
        if lo > hi:
            raise ValueError(f"C_bounds must be (low, high) with low <= high, got {C_bounds}.")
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


class LearnedKernelLogisticRegression(ClassifierMixin, CachedParamNamesMixin, BaseEstimator):
    """Kernel logistic regression with kernel hyperparameters learned by gradient ascent.

    ``fit`` first sets the hyperparameters of ``kernel`` (and ``C`` with ``learn_C=True``) by
    maximising the Laplace log-marginal likelihood of the corresponding Gaussian-process
    classifier with prior covariance ``C * kernel`` (see :func:`tune_kernel_hyperparameters`:
    L-BFGS-B with analytic gradients), then fits
    :class:`~skcontact.linear_model.KernelLogisticRegression` with the learned kernel and
    ``C``. One fit costs a few dozen Gram matrices and Laplace approximations instead of one
    grid search over every combination, which matters most for the ARD structure (one
    standard deviation per dimension: ``2**6 = 64`` grid settings in the paper, a 6-D
    continuous search here).

    Parameters
    ----------
    kernel : sklearn.gaussian_process.kernels.Kernel, default=None
        Kernel with the initial hyperparameters; ``None`` means
        ``BhattacharyyaGPKernel()`` (ISO). Use ``BhattacharyyaGPKernel(sigma0=...)`` for ARD,
        ``BhattacharyyaGPKernel() * ContactCountGPKernel()`` for the composite. The learned
        kernel is converted by :func:`as_kernel_transformer` for the final classifier.
    C : float, default=1.0
        Inverse regularisation strength (the initial value when ``learn_C``).
    learn_C : bool, default=True
        Learn ``C`` as the GP amplitude.
    C_bounds : pair of float, default=(1e-2, 1e3)
        Bounds of ``C``.
    n_restarts : int, default=0
        Extra optimiser runs from random starting points.
    max_iter : int, default=100
        L-BFGS-B iterations per run.
    fit_intercept : bool, default=True
        Passed to :class:`~skcontact.linear_model.KernelLogisticRegression`.
    class_weight : dict or "balanced", default=None
        Passed to :class:`~skcontact.linear_model.KernelLogisticRegression` (the likelihood
        objective is unweighted).
    random_state : int, RandomState instance or None, default=None
        Draws the restarts' starting points.

    Attributes
    ----------
    kernel_ : sklearn.gaussian_process.kernels.Kernel
        The kernel with the learned hyperparameters.
    C_ : float
        The learned (or given) ``C``.
    log_marginal_likelihood_value_ : float
        The objective at the learned hyperparameters.
    initial_log_marginal_likelihood_ : float
        The objective at the initial ones.
    estimator_ : KernelLogisticRegression
        The final classifier (its ``kernel_`` is the fitted kernel transformer).
    classes_ : ndarray of shape (n_classes,)
        Class labels.

    See Also
    --------
    BhattacharyyaGPKernel, tune_kernel_hyperparameters

    Examples
    --------
    >>> import numpy as np
    >>> from skcontact.gaussian_process import (
    ...     BhattacharyyaGPKernel, LearnedKernelLogisticRegression)
    >>> rng = np.random.default_rng(0)
    >>> X = [rng.normal(loc=c, scale=0.3, size=(4, 2)) for c in (0, 1) * 10]
    >>> y = np.array([0, 1] * 10)
    >>> clf = LearnedKernelLogisticRegression(BhattacharyyaGPKernel(sigma0=[1.0, 1.0]))
    >>> clf.fit(X, y).score(X, y)
    1.0
    """

    def __init__(
        self,
        kernel=None,
        *,
        C=1.0,
        learn_C=True,
        C_bounds=(1e-2, 1e3),
        n_restarts=0,
        max_iter=100,
        fit_intercept=True,
        class_weight=None,
        random_state=None,
    ):
        self.kernel = kernel
        self.C = C
        self.learn_C = learn_C
        self.C_bounds = C_bounds
        self.n_restarts = n_restarts
        self.max_iter = max_iter
        self.fit_intercept = fit_intercept
        self.class_weight = class_weight
        self.random_state = random_state

    def fit(self, X, y):
        """Learn the hyperparameters, then fit the kernel logistic regression.

        Parameters
        ----------
        X : ContactSets, list of (n_i, d) arrays, or NaN-padded array
            Training contact sets.
        y : array-like of shape (n_samples,)
            Class labels.

        Returns
        -------
        self : LearnedKernelLogisticRegression
            The fitted classifier.
        """
        X = _to_contact_sets(X)
        if len(X) == 0:
            raise ValueError("X holds no samples; at least one is required.")
        kernel = BhattacharyyaGPKernel() if self.kernel is None else self.kernel
        res = tune_kernel_hyperparameters(
            kernel,
            X,
            y,
            C=self.C,
            learn_C=self.learn_C,
            C_bounds=self.C_bounds,
            n_restarts=self.n_restarts,
            max_iter=self.max_iter,
            random_state=self.random_state,
        )
        self.kernel_ = res.kernel
        self.C_ = res.C
        self.log_marginal_likelihood_value_ = res.log_marginal_likelihood
        self.initial_log_marginal_likelihood_ = res.initial_log_marginal_likelihood
        transformer = as_kernel_transformer(res.kernel)
        self.estimator_ = KernelLogisticRegression(
            C=self.C_,
            kernel=transformer,
            fit_intercept=self.fit_intercept,
            class_weight=self.class_weight,
        ).fit(X, y)
        self.classes_ = self.estimator_.classes_
        return self

    def decision_function(self, X):
        """Decision values of the fitted kernel logistic regression.

        Parameters
        ----------
        X : contact sets
            Samples.

        Returns
        -------
        ndarray of shape (n_samples,) or (n_samples, n_classes)
            Decision values.
        """
        check_is_fitted(self, "estimator_")
        return self.estimator_.decision_function(_to_contact_sets(X))

    def predict_proba(self, X):
        """Class probabilities.

        Parameters
        ----------
        X : contact sets
            Samples.

        Returns
        -------
        ndarray of shape (n_samples, n_classes)
            Probabilities.
        """
        check_is_fitted(self, "estimator_")
        return self.estimator_.predict_proba(_to_contact_sets(X))

    def predict(self, X):
        """Predicted class labels.

        Parameters
        ----------
        X : contact sets
            Samples.

        Returns
        -------
        ndarray of shape (n_samples,)
            Labels.
        """
        check_is_fitted(self, "estimator_")
        return self.estimator_.predict(_to_contact_sets(X))

    def __sklearn_tags__(self):
        tags = super().__sklearn_tags__()
        return contact_input_tags(tags)
