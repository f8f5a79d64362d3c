"""The Bhattacharyya kernel between Gaussian fits of contact sets (paper, Section 2.3)."""

from __future__ import annotations

import numbers
from typing import ClassVar

import numpy as np
from sklearn.utils._param_validation import Interval
from sklearn.utils.validation import check_is_fitted

from .._contact_sets import check_contact_sets
from ._base import _TEMPORARIES, COMMON_CONSTRAINTS, SIGMA0_CONSTRAINTS, _SetKernelBase
from ._blocks import rows_per_block
from ._engine import PARALLEL_MIN_PAIRS, cross_rows, gram, prepare_stats
from ._gaussian import set_moments

__all__ = ["BhattacharyyaKernel", "bhattacharyya_kernel"]


def _check_reg_covar(reg_covar):
    # The GP kernels (skcontact.gaussian_process) are not estimators and validate their
    # reg_covar with this; the kernel transformers use _parameter_constraints.
    if isinstance(reg_covar, bool) or not isinstance(reg_covar, numbers.Real):
        raise TypeError(f"reg_covar must be a real number, got {type(reg_covar).__name__}.")
    reg = float(reg_covar)
    if not np.isfinite(reg) or reg < 0:
        raise ValueError(f"reg_covar must be finite and non-negative, got {reg_covar}.")
    return reg


class BhattacharyyaKernel(_SetKernelBase):
    """Bhattacharyya kernel between Gaussian fits of contact sets.

    Each set ``X_i`` of contacts in ``R^d`` is represented by the Gaussian
    ``N(mu_i, Sigma_i)`` with ``mu_i`` the mean contact and
    ``Sigma_i = C_i + Sigma0 + reg_covar * I``, where ``C_i`` is the biased covariance of the
    contacts and ``Sigma0`` a diagonal hyperparameter covariance saying which contacts count
    as similar (Kroemer et al., 2018, Section 2.3). The kernel is

    ``k(X_i, X_j) = integral sqrt(N(x | mu_i, Sigma_i) N(x | mu_j, Sigma_j)) dx = exp(-D_B)``,
    ``D_B = 1/8 dmu^T S^-1 dmu + 1/2 ln(det S / sqrt(det Sigma_i det Sigma_j))``,
    ``S = (Sigma_i + Sigma_j) / 2``, ``dmu = mu_i - mu_j``,

    evaluated in closed form (the paper's ``C exp(-M/4)``), in the log domain where needed:
    values lie in ``[0, 1]``, are exactly 1 for identical Gaussians and underflow to 0 (never
    NaN) for far-apart sets. By definition ``k(empty, empty) = 1`` and ``k(empty, X) = 0``.

    ``fit`` remembers the training sets, ``transform`` returns ``K(X, X_train)`` and
    ``fit_transform`` the symmetric Gram matrix, so the kernel composes with
    ``SVC(kernel="precomputed")`` and
    :class:`~skcontact.linear_model.KernelLogisticRegression` in a pipeline. When ``X`` and
    the training sets are views of one dataset (as in cross-validation), rows of a cached
    Gram matrix of the whole dataset are returned, identical to direct computation.

    Parameters
    ----------
    sigma_p : float, default=0.01
        ISO structure: standard deviation added to the first ``n_position_dims`` dimensions
        (metres; the default 1 cm is in the middle of the paper's grid 0.5-15 cm).
    sigma_n : float, default=0.1
        ISO structure: standard deviation added to the remaining dimensions (unit normals;
        the paper's grid is 0.05-1.5). ``sigma_p = sigma_n = 0`` is the Zero structure.
    sigma0 : float or array-like of shape (d,), default=None
        ARD structure: one standard deviation per dimension, overriding ``sigma_p`` and
        ``sigma_n`` (see :func:`ard_grid`).
    n_position_dims : int, default=3
        Number of leading position dimensions of a contact (all of them when ``d`` is
        smaller).
    reg_covar : float, default=1e-6
        Variance added to every dimension of every ``Sigma_i`` (as in
        :class:`sklearn.mixture.GaussianMixture`), so that the kernel stays defined when
        ``Sigma0`` has zeros and a set's contacts do not span all ``d`` dimensions (e.g. the
        rank-2 covariance of contacts between two flat faces in 6-D, or a single contact).
        It acts like a floor of ``sqrt(reg_covar)`` = 1 mm (for positions in metres) on
        every ``sigma``: values change by a relative ``O(reg_covar / sigma^2)`` when
        ``Sigma0`` is positive, while with ``Sigma0 = 0`` differences smaller than about
        ``sqrt(reg_covar)`` are not resolved. With ``reg_covar=0`` a singular covariance
        raises ``ValueError`` naming the sample.
    n_jobs : int, default=None
        Number of threads for large Gram matrices (joblib; ``None`` means 1 unless in a
        :func:`joblib.parallel_config` context, ``-1`` all cores). Small problems run
        serially.
    cache : bool, default=True
        Whether Gram matrices of whole datasets may be cached and sliced across folds and
        calls (see :func:`set_cache_limit`). Results are identical either way.
    dtype : {numpy.float64, numpy.float32}, default=numpy.float64
        Dtype of the returned kernel matrices. Values are computed in float64 and rounded
        once per strip of rows, so ``dtype=np.float32`` equals the float64 result cast and
        halves the memory of large Gram matrices (20,000 sets: 1.6 GB instead of 3.2 GB).

    Attributes
    ----------
    X_fit_ : ContactSets
        The training sets.
    fit_statistics_ : tuple of ndarray
        Means ``(n_train, d)``, covariances ``(n_train, d, d)`` and sizes of the training
        sets.
    effective_params_ : tuple
        The validated hyperparameters the kernel values depend on.
    n_contact_features_ : int
        Number of features per contact ``d``.

    See Also
    --------
    bhattacharyya_kernel : The same kernel as a function.
    iso_grid, ard_grid : The paper's hyperparameter grids.

    Notes
    -----
    **Scale.** Large matrices are computed in row blocks dispatched with joblib: threads by
    default (``n_jobs``), or the backend of an enclosing :func:`joblib.parallel_config`, e.g.
    ``with joblib.parallel_config(backend="dask"):`` on a ``dask.distributed`` cluster, with
    identical results. ``transform`` keeps its temporaries below scikit-learn's
    ``working_memory``; :func:`~skcontact.kernels.iter_gram_blocks` streams matrices larger
    than memory, and :class:`~skcontact.kernel_approximation.ContactNystroem` gives
    low-rank features for linear models on 10^5-10^6 sets.

    The per-set moments are computed once per call; per pair the engine factorises one
    ``d x d`` matrix in a space whitened by ``(Sigma0 + reg_covar I)^(-1/2)`` (the kernel is
    invariant under a common linear map), vectorised across pairs, upper triangle only,
    threads for large matrices. Precision: about ``1e-15`` against exact arithmetic for
    well-scaled data (values below ``exp(-708)``, about ``3e-308``, are returned as 0); when the contacts of a set spread over more than ~1e6 times
    ``sqrt(Sigma0 + reg_covar)`` in some dimension, ``C_i + Sigma0`` is no longer resolved
    in float64 and values between different sets lose accuracy (they stay finite and in
    ``[0, 1]``, and identical sets still give exactly 1). Choose ``reg_covar`` on the scale
    of the data's resolution.

    References
    ----------
    .. [1] O. Kroemer, S. Leischnig, S. Luettgen, J. Peters, "A kernel-based approach to
       learning contact distributions for robot manipulation tasks", Autonomous Robots,
       2018.
    .. [2] T. Jebara, R. Kondor, A. Howard, "Probability product kernels", JMLR 5, 2004.

    Examples
    --------
    >>> import numpy as np
    >>> from skcontact.kernels import BhattacharyyaKernel
    >>> rng = np.random.default_rng(0)
    >>> X = [rng.normal(size=(n, 6)) for n in (3, 5, 4)]
    >>> kernel = BhattacharyyaKernel(sigma_p=0.5, sigma_n=0.5)
    >>> K = kernel.fit_transform(X)
    >>> K.shape, bool(np.all(np.diag(K) == 1.0)), bool(np.all(K == K.T))
    ((3, 3), True, True)
    >>> kernel.transform([rng.normal(size=(2, 6))]).shape
    (1, 3)
    """

    _parameter_constraints: ClassVar[dict] = {
        **SIGMA0_CONSTRAINTS,
        "reg_covar": [Interval(numbers.Real, 0, np.inf, closed="left")],
        **COMMON_CONSTRAINTS,
    }

    def __init__(
        self,
        sigma_p=0.01,
        sigma_n=0.1,
        sigma0=None,
        n_position_dims=3,
        reg_covar=1e-6,
        n_jobs=None,
        cache=True,
        dtype=np.float64,
    ):
        self.sigma_p = sigma_p
        self.sigma_n = sigma_n
        self.sigma0 = sigma0
        self.n_position_dims = n_position_dims
        self.reg_covar = reg_covar
        self.n_jobs = n_jobs
        self.cache = cache
        self.dtype = dtype

    _native_dtype = True

    def _set_statistics(self, X):
        return set_moments(X)

    def _effective_params(self, d):
        diag = self._sigma0_diag(d) + float(self.reg_covar)
        return ("bhattacharyya", int(d), tuple(float(v) for v in diag))

    def _compute_gram(self, stats_X, stats_Y, params, *, n_jobs, dtype=np.float64):
        diag_add = np.array(params[2], dtype=np.float64)
        sx = self._prepared(stats_X, params, diag_add, "X")
        sy = None if stats_Y is None else self._prepared(stats_Y, params, diag_add, "X_fit")
        return gram(sx, sy, n_jobs=n_jobs, dtype=dtype)

    def _prepared(self, stats, params, diag_add, name):
        """``prepare_stats`` of ``stats``, kept for the training sets' statistics.

        Preparing (whitening and factorising) the training covariances costs as much as a
        few hundred kernel rows; ``transform`` of one candidate would pay it on every call.
        The prepared training statistics are therefore kept with the fitted kernel, keyed by
        the statistics object and the parameters (``fit`` and a new ``fit_statistics_`` drop
        them; pickling never includes them). The engine only reads them, so results are
        bitwise the same as preparing them again.
        """
        if stats is not getattr(self, "_cache_fit_statistics", None):
            return prepare_stats(*stats, diag_add, name=name)
        kept = getattr(self, "_cache_prepared_fit", None)
        if kept is not None and kept[0] is stats and kept[1] == params:
            return kept[2]
        prepared = prepare_stats(*stats, diag_add, name=name)
        self._cache_prepared_fit = (stats, params, prepared)
        return prepared

    def _kernel_matrix(self, X, symmetric):
        # A few new sets against the training sets (online prediction): one compiled call
        # for their statistics and rows, bitwise the values of the general path below
        # (which also runs serially and in one block at this size).
        n_x, n_t = len(X), len(self.X_fit_)
        # (one row is always one block; more rows: as working_memory allows)
        one_block = n_x == 1 or rows_per_block(_TEMPORARIES * 8 * n_t, n_x) >= n_x
        if not symmetric and n_x * n_t < PARALLEL_MIN_PAIRS and one_block:
            dtype = self._output_dtype()
            if not (self._cache_enabled() and X.source == self.X_fit_.source):
                K = cross_rows(X.points, X.offsets, self._prepared_fit(), name="X")
                return K if dtype == np.float64 else K.astype(dtype)
        return super()._kernel_matrix(X, symmetric)

    def _prepared_fit(self):
        """The training sets' prepared statistics for the fitted parameters (kept)."""
        stats = self.fit_statistics_
        params = self.effective_params_
        kept = getattr(self, "_cache_prepared_fit", None)
        if kept is not None and kept[0] is stats and kept[1] == params:
            return kept[2]
        return self._prepared(stats, params, np.array(params[2], dtype=np.float64), "X_fit")

    def _transform_validated(self, X):
        """``transform`` of validated :class:`~skcontact.ContactSets` (online prediction).

        The checks of ``transform`` without its input conversion and scikit-learn's output
        wrapper (``set_output`` does not apply: the result is always an ndarray, as in the
        default configuration); same values, bit for bit.
        """
        if not hasattr(self, "X_fit_"):
            check_is_fitted(self, "X_fit_")  # raises NotFittedError
        n_train = len(self.X_fit_)
        if len(X) == 0:
            return np.empty((0, n_train), dtype=self._output_dtype())
        if X.n_features != self.n_contact_features_:
            raise ValueError(
                f"X has contacts with {X.n_features} features, but the kernel was fitted on "
                f"{self.n_contact_features_}."
            )
        return self._kernel_matrix(X, symmetric=X is self.X_fit_)


def bhattacharyya_kernel(
    X,
    Y=None,
    *,
    sigma_p=0.01,
    sigma_n=0.1,
    sigma0=None,
    n_position_dims=3,
    reg_covar=1e-6,
    n_jobs=None,
    dtype=np.float64,
):
    """Bhattacharyya kernel matrix between two collections of contact sets.

    See :class:`BhattacharyyaKernel` for the definition and the parameters.

    Parameters
    ----------
    X : ContactSets, list of (n_i, d) arrays, or NaN-padded (n_samples, max_n, d) array
        First contact sets.
    Y : same types as X, default=None
        Second contact sets; ``None`` means ``X`` (the symmetric Gram matrix, computed
        from its upper triangle).
    sigma_p : float, default=0.01
        Position standard deviation of the ISO ``Sigma0``.
    sigma_n : float, default=0.1
        Standard deviation of the remaining dimensions of the ISO ``Sigma0``.
    sigma0 : float or array-like of shape (d,), default=None
        Per-dimension standard deviations (ARD ``Sigma0``), overriding the ISO values.
    n_position_dims : int, default=3
        Number of leading position dimensions.
    reg_covar : float, default=1e-6
        Variance added to every dimension of every set's covariance.
    n_jobs : int, default=None
        Number of threads for large matrices (or workers of the joblib backend in a
        :func:`joblib.parallel_config` context, e.g. dask).
    dtype : {numpy.float64, numpy.float32}, default=numpy.float64
        Output dtype (values computed in float64 and cast).

    Returns
    -------
    K : ndarray of shape (n_samples_X, n_samples_Y)
        Kernel values in ``[0, 1]``.

    Examples
    --------
    >>> import numpy as np
    >>> from skcontact.kernels import bhattacharyya_kernel
    >>> X = [np.zeros((1, 2)), np.array([[0.0, 0.0], [1.0, 0.0]]), np.empty((0, 2))]
    >>> bhattacharyya_kernel(X, sigma0=[1.0, 1.0]).round(3)
    array([[1.  , 0.97, 0.  ],
           [0.97, 1.  , 0.  ],
           [0.  , 0.  , 1.  ]])
    """
    X = check_contact_sets(X)
    est = BhattacharyyaKernel(
        sigma_p=sigma_p,
        sigma_n=sigma_n,
        sigma0=sigma0,
        n_position_dims=n_position_dims,
        reg_covar=reg_covar,
        n_jobs=n_jobs,
        cache=False,
        dtype=dtype,
    )
    est._validate_params()
    params = est._effective_params(X.n_features)
    dtype = est._output_dtype()
    stats_X = est._set_statistics(X)
    if Y is None:
        return est._compute_gram(stats_X, None, params, n_jobs=n_jobs, dtype=dtype)
    Y = check_contact_sets(Y, n_features=X.n_features, name="Y")
    if len(Y) and len(X) and Y.n_features != X.n_features:
        raise ValueError(
            f"Y has contacts with {Y.n_features} features, X with {X.n_features}; they must agree."
        )
    diag_add = np.array(params[2], dtype=np.float64)
    sx = prepare_stats(*stats_X, diag_add, name="X")
    sy = prepare_stats(*est._set_statistics(Y), diag_add, name="Y")
    return gram(sx, sy, n_jobs=n_jobs, dtype=dtype)
