"""Kernels on summary statistics of contact sets: the number of contacts and the moments."""

from __future__ import annotations

import numbers
from typing import ClassVar

import numpy as np
from sklearn.base import _fit_context
from sklearn.utils._param_validation import Interval

from .._estimator import ContactTags
from ._base import N_JOBS_CONSTRAINT, _SetKernelBase
from ._gaussian import set_moments

__all__ = ["ContactCountKernel", "ContactMomentsKernel"]


# Both kernels take a finite, non-negative gamma; n_jobs and cache as every set kernel.
_CONSTRAINTS = {
    "gamma": [Interval(numbers.Real, 0, np.inf, closed="left")],
    "n_jobs": N_JOBS_CONSTRAINT,
    "cache": ["boolean"],
}


class ContactCountKernel(_SetKernelBase):
    """RBF kernel on the logarithm of the number of contacts of each set.

    ``k(X_i, X_j) = exp(-gamma * (log(1 + n_i) - log(1 + n_j))**2)`` with ``n_i`` the number of
    contacts of set ``i``. The Bhattacharyya kernel compares the *distributions* of contacts
    and is blind to how many there are; on blind grasps the number of contacts predicts
    success strongly, so ``BhattacharyyaKernel() * ContactCountKernel()`` ("similar contact
    distribution and a similar number of contacts") is a natural composite. The logarithm
    makes one extra contact matter more for small sets than for large ones; empty sets
    (``n = 0``) are legal.

    Parameters
    ----------
    gamma : float, default=1.0
        Inverse squared length scale on ``log(1 + n)`` (finite, ``>= 0``; 0 gives the constant
        kernel 1). With ``gamma=1``, sets of 3 and 4 contacts have ``k = 0.95``, sets of 1 and
        6 contacts ``k = 0.21``.
    n_jobs : int, default=None
        Unused (the kernel is cheap); kept for the common kernel interface.
    cache : bool, default=True
        Whether Gram matrices of whole datasets may be cached and sliced across folds.

    Attributes
    ----------
    X_fit_ : ContactSets
        The training sets.
    fit_statistics_ : ndarray of shape (n_train,)
        ``log(1 + n_i)`` of the training sets.
    effective_params_ : tuple
        The validated ``gamma``.
    n_contact_features_ : int
        Number of features per contact ``d``.

    See Also
    --------
    skcontact.kernels.ProductKernel : Combine it with a contact-distribution kernel.

    Examples
    --------
    >>> import numpy as np
    >>> from skcontact.kernels import ContactCountKernel
    >>> X = [np.zeros((n, 3)) for n in (0, 1, 3)]
    >>> ContactCountKernel(gamma=1.0).fit_transform(X).round(3)
    array([[1.   , 0.619, 0.146],
           [0.619, 1.   , 0.619],
           [0.146, 0.619, 1.   ]])
    """

    _parameter_constraints: ClassVar[dict] = dict(_CONSTRAINTS)

    def __init__(self, gamma=1.0, n_jobs=None, cache=True):
        self.gamma = gamma
        self.n_jobs = n_jobs
        self.cache = cache

    def _set_statistics(self, X):
        return np.log1p(X.counts.astype(np.float64))

    def _effective_params(self, d):
        return ("contact_count", float(self.gamma))

    def _compute_gram(self, stats_X, stats_Y, params, *, n_jobs):
        gamma = params[1]
        other = stats_X if stats_Y is None else stats_Y
        diff = stats_X[:, None] - other[None, :]
        return np.exp(-gamma * (diff * diff))


class ContactMomentsKernel(_SetKernelBase):
    """RBF kernel on standardised summary moments of each contact set.

    Each set is summarised by the feature vector ``z_i = [n_i, mu_i, triu(C_i)]`` (number of
    contacts, mean contact, upper triangle of the biased covariance; zeros for an empty set),
    every feature standardised with the mean and standard deviation over the *training* sets,
    and ``k(X_i, X_j) = exp(-gamma * ||z_i - z_j||**2 / p)`` with ``p`` the number of
    features (so ``gamma`` does not depend on ``d``). Unlike the Bhattacharyya kernel it
    weights every moment by its spread in the data (a data-driven ARD), at the price of
    treating the moments as unrelated numbers; multiplied with the Bhattacharyya kernel it
    adds that scaling to the distribution comparison.

    Parameters
    ----------
    gamma : float, default=1.0
        Inverse squared length scale on the standardised moments, per feature (finite,
        ``>= 0``).
    standardize : bool, default=True
        Standardise the features with the training sets' statistics. With ``False`` the raw
        moments are used (units mix: metres, unit normals, counts).
    n_jobs : int, default=None
        Unused (the kernel is cheap); kept for the common kernel interface.
    cache : bool, default=True
        Whether Gram matrices of whole datasets may be cached. With ``standardize=True`` the
        key includes the fitted scaling, so different training folds never share entries.

    Attributes
    ----------
    X_fit_ : ContactSets
        The training sets.
    fit_statistics_ : ndarray of shape (n_train, p)
        The raw moments of the training sets.
    feature_mean_, feature_scale_ : ndarray of shape (p,)
        The standardisation (zeros and ones with ``standardize=False``); features constant
        over the training sets get scale 1.
    effective_params_ : tuple
        ``gamma`` and the standardisation.
    n_contact_features_ : int
        Number of features per contact ``d``.

    Examples
    --------
    >>> import numpy as np
    >>> from skcontact.kernels import ContactMomentsKernel
    >>> rng = np.random.default_rng(0)
    >>> X = [rng.normal(size=(n, 3)) for n in (1, 4, 6)]
    >>> K = ContactMomentsKernel(gamma=0.5).fit_transform(X)
    >>> K.shape, bool(np.all(np.diag(K) == 1.0))
    ((3, 3), True)
    """

    _parameter_constraints: ClassVar[dict] = {**_CONSTRAINTS, "standardize": ["boolean"]}

    def __init__(self, gamma=1.0, standardize=True, n_jobs=None, cache=True):
        self.gamma = gamma
        self.standardize = standardize
        self.n_jobs = n_jobs
        self.cache = cache

    def _set_statistics(self, X):
        means, covs, counts = set_moments(X)
        d = X.n_features
        iu = np.triu_indices(d)
        out = np.empty((len(X), 1 + d + iu[0].size))
        out[:, 0] = counts
        out[:, 1 : 1 + d] = means
        out[:, 1 + d :] = covs[:, iu[0], iu[1]]
        bad = np.flatnonzero(~np.isfinite(out).all(axis=1))
        if bad.size:
            raise ValueError(
                f"Sample {int(bad[0])}: the moments of its contacts overflow (coordinates of "
                "about 1e154 or more); rescale the contacts (positions in metres)."
            )
        return out

    def _effective_params(self, d):
        return ("contact_moments", float(self.gamma))

    def _scaling(self, F):
        """Mean and scale of the moments ``F`` of the training sets (see ``standardize``)."""
        if self.standardize:
            with np.errstate(over="ignore", invalid="ignore"):
                mean = F.mean(axis=0)
                scale = F.std(axis=0)
                if not (np.all(np.isfinite(mean)) and np.all(np.isfinite(scale))):
                    # Squares of huge moments overflow: standardise the columns by their peak
                    # first (only then, so ordinary data keep their exact values).
                    peak = np.max(np.abs(F), axis=0)
                    peak[peak == 0] = 1.0
                    G = F / peak
                    mean = G.mean(axis=0) * peak
                    scale = G.std(axis=0) * peak
            if not (np.all(np.isfinite(mean)) and np.all(np.isfinite(scale))):
                raise ValueError(
                    "The spread of the training sets' moments overflows; rescale the contacts "
                    "(positions in metres)."
                )
            scale[~(scale > 1e-12 * (1.0 + np.abs(mean)))] = 1.0
        else:
            mean, scale = np.zeros(F.shape[1]), np.ones(F.shape[1])
        return mean, scale

    def _pairwise_params(self, stats_Y, d):
        mean, scale = self._scaling(stats_Y)
        return (
            *self._effective_params(d),
            tuple(float(v) for v in mean),
            tuple(float(v) for v in scale),
        )

    def __skcontact_tags__(self):
        """Declared behaviour: exact per pair only without the fitted standardisation.

        With ``standardize=True`` the values depend on the training sets (their moments'
        mean and spread), so ``fit(X[a]).transform(X[b])`` is not a slice of the Gram matrix
        of ``X``; the Gram cache still applies (its key includes the fitted scaling).

        Returns
        -------
        tags : ContactTags
            ``set_kernel=True``, ``exact_pairs=not standardize``.
        """
        return ContactTags(set_kernel=True, exact_pairs=not self.standardize)

    @_fit_context(prefer_skip_nested_validation=True)
    def fit(self, X, y=None):
        """Remember the training sets and fit the standardisation of their moments.

        Parameters
        ----------
        X : ContactSets, list of (n_i, d) arrays, or NaN-padded (n_samples, max_n, d) array
            Training contact sets.
        y : None
            Ignored.

        Returns
        -------
        self : ContactMomentsKernel
            The fitted kernel.
        """
        super().fit(X, y)
        mean, scale = self._scaling(self.fit_statistics_)
        self.feature_mean_, self.feature_scale_ = mean, scale
        self.effective_params_ = (
            *self.effective_params_,
            tuple(float(v) for v in mean),
            tuple(float(v) for v in scale),
        )
        return self

    def _compute_gram(self, stats_X, stats_Y, params, *, n_jobs):
        gamma = params[1]
        mean, scale = np.array(params[2]), np.array(params[3])
        A = (stats_X - mean) / scale
        B = A if stats_Y is None else (stats_Y - mean) / scale
        # pairwise squared distances, computed per pair (no Gram trick): deterministic per
        # pair and exactly symmetric
        sq = np.zeros((A.shape[0], B.shape[0]))
        for k in range(A.shape[1]):
            diff = A[:, k, None] - B[None, :, k]
            sq += diff * diff
        return np.exp(-(gamma / A.shape[1]) * sq)
