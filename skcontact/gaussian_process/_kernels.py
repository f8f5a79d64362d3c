"""Gaussian-process kernels on contact sets: Bhattacharyya and contact count."""

from __future__ import annotations

import numpy as np
from sklearn.gaussian_process.kernels import GenericKernelMixin, Hyperparameter, Kernel

from ..kernels._bhattacharyya import BhattacharyyaKernel, _check_reg_covar
from ..kernels._count import ContactCountKernel
from ..kernels._gaussian import build_sigma0
from ._gradients import bhattacharyya_gram_gradient
from ._input import to_contact_sets

__all__ = ["BhattacharyyaGPKernel", "ContactCountGPKernel"]


def _kernel_values(transformer, X, Y=None):
    """``K(X, Y)`` of a skcontact set kernel with its current hyperparameters (no fit, no cache).

    The kernels' public ``pairwise`` method: the GP code uses no private hook of the kernels.
    """
    return transformer.pairwise(X, Y)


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
        return np.ones(len(to_contact_sets(X)))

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
        X = to_contact_sets(X)
        if Y is not None and eval_gradient:
            raise ValueError("Gradient can only be evaluated when Y is None.")
        if Y is not None:
            Y = to_contact_sets(Y, name="Y", n_features=X.n_features if len(X) else None)
        if not eval_gradient:
            if len(X) == 0 or (Y is not None and len(Y) == 0):
                return np.zeros((len(X), len(X) if Y is None else len(Y)))
            return _kernel_values(self.to_transformer(cache=False), X, Y)
        s, group, n_theta = self._structure(X.n_features)
        return bhattacharyya_gram_gradient(X, s, group, n_theta, _check_reg_covar(self.reg_covar))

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
        a = np.log1p(to_contact_sets(X).counts.astype(np.float64))
        b = a if Y is None else np.log1p(to_contact_sets(Y, name="Y").counts.astype(np.float64))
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
