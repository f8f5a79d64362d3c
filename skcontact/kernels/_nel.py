"""The normalized expected likelihood (NEL) kernel (paper, Section 3.1.1)."""

from __future__ import annotations

import numbers
from typing import ClassVar

import numpy as np
from sklearn.utils._param_validation import Interval

from . import _nel_engine as engine
from ._base import COMMON_CONSTRAINTS, SIGMA0_CONSTRAINTS, _SetKernelBase

__all__ = ["NormalizedExpectedLikelihoodKernel"]


class _NELStatistics:
    """Hyperparameter-independent data of a collection of sets, as the engine needs them.

    ``rows`` are the positions of the sets in their root dataset and ``source`` its token;
    they fix which set of a pair is the outer loop, so that every pair of one dataset is
    summed in the same order in every call (see ``_compute_gram``).
    """

    __slots__ = ("offsets", "points", "rows", "source")

    def __init__(self, X):
        self.points = X.points
        self.offsets = X.offsets
        self.rows = X.root_rows
        self.source = X.source

    def __len__(self):
        return self.offsets.size - 1


def _whiten(points, variances):
    """Split contacts into whitened continuous and exact-match coordinates (feature-major).

    Continuous coordinates are ``x_k / (2 sqrt(Sigma0_kk))`` so that squared distances are
    ``1/4 (x - y)^T Sigma0^-1 (x - y)``. Dimensions with zero variance -- or whose whitened
    values would overflow -- are exact-match dimensions (the ``sigma -> 0`` limit).
    """
    variances = np.asarray(variances, dtype=np.float64)
    with np.errstate(divide="ignore", over="ignore", invalid="ignore"):
        scale = 0.5 / np.sqrt(variances)
        Z = points * scale
    continuous = (variances > 0) & np.isfinite(scale) & np.all(np.isfinite(Z), axis=0)
    Zt = np.ascontiguousarray(Z[:, continuous].T)
    Et = np.ascontiguousarray(points[:, ~continuous].T)
    return Zt, Et


def _normalize(raw, diag_rows, diag_cols):
    """``raw / sqrt(diag_rows diag_cols)`` with the empty-set rule (symmetric in rounding)."""
    empty_r = diag_rows <= 0.0
    empty_c = diag_cols <= 0.0
    dr = np.where(empty_r, 1.0, diag_rows)
    dc = np.where(empty_c, 1.0, diag_cols)
    # The product dr * dc is commutative in floating point, so k(a, b) and k(b, a) round alike.
    K = raw / np.sqrt(dr[:, None] * dc[None, :])
    np.minimum(K, 1.0, out=K)
    if empty_r.any() and empty_c.any():
        K[np.ix_(empty_r, empty_c)] = 1.0
    return K


class NormalizedExpectedLikelihoodKernel(_SetKernelBase):
    """Normalized expected likelihood (NEL) kernel between contact sets (a paper baseline).

    Each set ``X_i = {x_i1, ..., x_in_i}`` is represented by the mixture with one Gaussian per
    contact, ``f_i(x) = (1/n_i) sum_h N(x | x_ih, Sigma0)``, and two sets are compared by the
    normalised inner product of their mixtures (Kroemer et al., 2018, Section 3.1.1):

    ``k(X_i, X_j) = <f_i, f_j> / sqrt(<f_i, f_i> <f_j, f_j>)``,
    ``<f_i, f_j> = (1/(n_i n_j)) sum_h sum_l N(x_ih | x_jl, 2 Sigma0)``.

    The Gaussian normalisation constants and the ``1/(n_i n_j)`` weights cancel, so with
    ``S_ij = sum_h sum_l exp(-1/4 (x_ih - x_jl)^T Sigma0^-1 (x_ih - x_jl))``,
    ``k = S_ij / sqrt(S_ii S_jj)``. Values lie in ``[0, 1]``; ``k = 1`` for identical sets
    (more generally for sets with the same distribution of contacts, e.g. a set and the same
    set repeated twice), and it tends to 0 as the mixtures stop overlapping. By definition
    ``k(empty, empty) = 1`` and ``k(empty, X) = 0``. The Gram matrix is positive
    semi-definite.

    **Zero standard deviations.** ``Sigma0`` must be positive definite for the Gaussians to
    exist; a zero standard deviation in a dimension (e.g. the paper's Zero structure, or ARD
    settings with zeros) is taken as the limit ``sigma -> 0`` of the kernel, which exists
    because the normalisation cancels the diverging constants: in such a dimension two
    contacts contribute only if they are **exactly equal** there (factor 1 instead of 0).
    Self pairs always match, so ``S_ii >= n_i`` and the kernel stays finite; with every
    standard deviation zero it measures the overlap of the sets as multisets. Use
    ``reg_covar > 0`` to smooth such dimensions instead.

    **Computation.** A fused compiled loop over all pairs of contacts (no ``P x P`` matrix):
    contacts are whitened once by ``Sigma0^-1/2 / 2``, then for every pair of sets the
    exponentials of squared distances are accumulated, with a vectorised ``exp``. Only the
    upper triangle of a Gram matrix is computed; large problems run on ``n_jobs`` threads.
    Within one dataset every pair is summed in one fixed order, so Gram matrices are exactly
    symmetric and values do not depend on which other sets are in the call; cached Gram
    matrices (sliced across cross-validation folds) equal direct computations bit for bit.

    Parameters
    ----------
    sigma_p : float, default=0.01
        ISO structure: standard deviation of ``Sigma0`` for the first ``n_position_dims``
        dimensions (metres; the paper's grid is 0.5-15 cm).
    sigma_n : float, default=0.1
        ISO structure: standard deviation for the remaining dimensions (normals or forces;
        the paper's grid is 0.05-1.5).
    sigma0 : float or array-like of shape (d,), default=None
        ARD structure: one standard deviation per dimension, overriding ``sigma_p`` and
        ``sigma_n``.
    n_position_dims : int, default=3
        Number of leading position dimensions of a contact (all of them when ``d`` is
        smaller).
    reg_covar : float, default=0.0
        Variance added to every diagonal entry of ``Sigma0``. The default keeps the exact
        paper kernel (and the exact-match rule for zero standard deviations).
    n_jobs : int, default=None
        Number of threads for large Gram matrices (joblib; ``None`` means 1 unless in a
        :func:`joblib.parallel_config` context, ``-1`` all cores). Small problems run
        serially.
    cache : bool, default=True
        Whether Gram matrices of whole datasets may be cached and sliced across folds and
        calls (see :func:`~skcontact.kernels.set_cache_limit`). Results are identical either
        way.
    dtype : {numpy.float64, numpy.float32}, default=numpy.float64
        Dtype of the returned kernel matrices; values are computed in float64 row blocks and
        cast, so ``dtype=np.float32`` equals the float64 result cast.

    Attributes
    ----------
    X_fit_ : ContactSets
        The training sets.
    fit_statistics_ : object
        Packed training contacts and their positions in their dataset.
    effective_params_ : tuple
        The validated hyperparameters the kernel values depend on (the diagonal of
        ``Sigma0 + reg_covar I``).
    n_contact_features_ : int
        Number of features per contact ``d``.

    See Also
    --------
    BhattacharyyaKernel : The paper's kernel between single-Gaussian fits of the sets.
    BagOfContacts, ExpChi2Kernel : The other baselines.

    References
    ----------
    .. [1] O. Kroemer, S. Leischnig, S. Luettgen, J. Peters, "A kernel-based approach to
       learning contact distributions for robot manipulation tasks", Autonomous Robots,
       2018.
    .. [2] T. Jebara, R. Kondor, A. Howard, "Probability product kernels", JMLR 5, 2004.

    Examples
    --------
    >>> import numpy as np
    >>> from skcontact.kernels import NormalizedExpectedLikelihoodKernel
    >>> rng = np.random.default_rng(0)
    >>> X = [rng.normal(size=(n, 6)) for n in (3, 5, 4)]
    >>> kernel = NormalizedExpectedLikelihoodKernel(sigma_p=0.5, sigma_n=0.5)
    >>> K = kernel.fit_transform(X)
    >>> K.shape, bool(np.all(np.diag(K) == 1.0)), bool(np.all(K == K.T))
    ((3, 3), True, True)
    >>> kernel.transform([rng.normal(size=(2, 6))]).shape
    (1, 3)

    In a pipeline with a classifier taking precomputed kernels:

    >>> from sklearn.pipeline import make_pipeline
    >>> from skcontact.linear_model import KernelLogisticRegression
    >>> y = np.array([0, 1, 0])
    >>> clf = make_pipeline(NormalizedExpectedLikelihoodKernel(sigma_p=0.5, sigma_n=0.5),
    ...                     KernelLogisticRegression(kernel="precomputed")).fit(X, y)
    >>> clf.predict(X).shape
    (3,)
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
        reg_covar=0.0,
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

    # ------------------------------------------------------------------ base-class hooks
    def _set_statistics(self, X):
        return _NELStatistics(X)

    def _effective_params(self, d):
        diag = self._sigma0_diag(d) + float(self.reg_covar)
        return ("nel", int(d), tuple(float(v) for v in diag))

    def _compute_gram(self, stats_X, stats_Y, params, *, n_jobs):
        variances = np.array(params[2], dtype=np.float64)
        ZX, EX = _whiten(stats_X.points, variances)
        offX = stats_X.offsets
        diagX = engine.nel_self_sums(ZX, EX, offX)
        if stats_Y is None:
            return self._symmetric(ZX, EX, offX, diagX, stats_X.rows, n_jobs)
        ZY, EY = _whiten(stats_Y.points, variances)
        offY = stats_Y.offsets
        diagY = engine.nel_self_sums(ZY, EY, offY)
        raw = engine.nel_cross_sums(ZX, EX, offX, ZY, EY, offY, n_jobs=n_jobs)
        if stats_X.source == stats_Y.source:
            # Pairs of one dataset are summed with the set that comes first in the dataset
            # as the outer loop (as in its symmetric Gram matrix); recompute the others
            # transposed so that the value of a pair never depends on the call.
            swap = stats_X.rows[:, None] > stats_Y.rows[None, :]
            if swap.any():
                rx = np.flatnonzero(swap.any(axis=1))
                cy = np.flatnonzero(swap.any(axis=0))
                sub_x = _subset(ZX, EX, offX, rx)
                sub_y = _subset(ZY, EY, offY, cy)
                raw_t = engine.nel_cross_sums(*sub_y, *sub_x, n_jobs=n_jobs).T
                block = raw[np.ix_(rx, cy)]
                raw[np.ix_(rx, cy)] = np.where(swap[np.ix_(rx, cy)], raw_t, block)
        K = _normalize(raw, diagX, diagY)
        if stats_X.source == stats_Y.source:
            # The same set of the dataset on both sides: exactly 1, as on a Gram diagonal.
            K[stats_X.rows[:, None] == stats_Y.rows[None, :]] = 1.0
        return K

    @staticmethod
    def _symmetric(Z, E, off, diag, rows, n_jobs):
        n = off.size - 1
        order = np.argsort(rows, kind="stable")
        if np.all(order == np.arange(n)):
            raw = engine.nel_sym_sums(Z, E, off, n_jobs=n_jobs)
            K = _normalize(raw, diag, diag)
        else:
            # Compute in dataset order (the fixed summation order of each pair), then undo.
            Zs, Es, offs = _subset(Z, E, off, order)
            raw = engine.nel_sym_sums(Zs, Es, offs, n_jobs=n_jobs)
            inv = np.empty(n, dtype=np.int64)
            inv[order] = np.arange(n)
            K = _normalize(raw, diag[order], diag[order])[np.ix_(inv, inv)]
        K[rows[:, None] == rows[None, :]] = 1.0
        return K


def _subset(Z, E, off, sets):
    """Whitened coordinates and offsets of the sets ``sets`` (in that order)."""
    counts = np.diff(off)[sets]
    new_off = np.zeros(sets.size + 1, dtype=np.int64)
    np.cumsum(counts, out=new_off[1:])
    starts = off[:-1][sets]
    gather = np.repeat(starts - new_off[:-1], counts) + np.arange(new_off[-1])
    return (
        np.ascontiguousarray(Z[:, gather]),
        np.ascontiguousarray(E[:, gather]),
        new_off,
    )
