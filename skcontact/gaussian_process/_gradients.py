"""Analytic gradient of the Bhattacharyya Gram matrix w.r.t. the log standard deviations.

See the package docstring for the formula. Per pair it needs ``S^-1 dmu`` and ``diag(S^-1)``
besides ``D_B``, so it factorises ``S`` by Cholesky and keeps the factor; the kernels engine
(:mod:`skcontact.kernels._engine`) factorises whitened pair matrices square-root free and keeps
only ``dmu^T S^-1 dmu`` and ``det S`` (what the values need), so it has nothing to reuse here
beyond the set moments (:func:`skcontact.kernels.set_moments`).
"""

from __future__ import annotations

import numba
import numpy as np

from ..kernels._gaussian import set_moments

__all__ = ["bhattacharyya_gram_gradient"]

_NJIT = {"cache": True, "nogil": True, "fastmath": False, "error_model": "numpy"}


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


def bhattacharyya_gram_gradient(X, s, group, n_theta, reg_covar):
    """Symmetric Gram matrix ``K(X, X)`` and ``dK / d log sigma`` of validated contact sets.

    Parameters
    ----------
    X : ContactSets
        Validated contact sets with ``d`` features per contact.
    s : ndarray of shape (d,)
        Variances of ``Sigma0``.
    group : ndarray of int of shape (d,)
        Hyperparameter index of every dimension (-1: fixed).
    n_theta : int
        Number of free hyperparameters.
    reg_covar : float
        Checked, non-negative regularisation variance.

    Returns
    -------
    K : ndarray of shape (n, n)
    G : ndarray of shape (n, n, n_theta)

    Raises
    ------
    ValueError
        When a set's or a pair's covariance is singular (naming the sample).
    """
    diag_add = s + reg_covar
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
