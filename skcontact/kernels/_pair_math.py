"""Pair maths of the Bhattacharyya engine shared by ``_engine.py`` and the generated ``_unrolled.py``.

A leaf module (it imports only :mod:`._fastexp`): the generated per-``d`` loops import their
helpers from here, and ``_engine`` imports both, so the import graph has no cycle. See
``_engine.py`` for the maths and the bitwise-determinism rules these functions follow.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from ._fastexp import exp_neg_scalar

__all__ = ["BLOCK", "block_generic", "exp_times", "ldl_generic", "special_value"]

# Width of a block of pairs processed together (one SIMD-friendly inner loop).
BLOCK = 64

_NJIT = {"cache": True, "nogil": True, "fastmath": {"contract"}, "error_model": "numpy"}


@numba.njit(**_NJIT)
def ldl_generic(Hx, Mx, i, Hy, My, j, A, bb, lv, floor):
    """``(det S, 1 / det S, q)`` of one pair: the unrolled factorisation, as loops."""
    d = Mx.shape[0]
    ntri = (d * (d + 1)) // 2
    for e in range(ntri):
        A[e] = Hx[e, i] + Hy[e, j]
    for k in range(d):
        bb[k] = Mx[k, i] - My[k, j]
    det_ = 1.0
    pinv = 1.0
    q_ = 0.0
    for k in range(d):
        kk = (k * (k + 1)) // 2 + k
        A[kk] = max(A[kk], floor)
        iv = 1.0 / A[kk]
        det_ *= A[kk]
        pinv *= iv
        q_ += bb[k] * bb[k] * iv
        for m in range(k + 1, d):
            base = (m * (m + 1)) // 2
            lv[m] = A[base + k] * iv
            bb[m] -= lv[m] * bb[k]
            for c in range(k + 1, m + 1):
                A[base + c] -= lv[m] * A[(c * (c + 1)) // 2 + k]
    return det_, pinv, q_


@numba.njit(**_NJIT)
def block_generic(Hx, Mx, Gx, i, Hy, My, Gy, j0, expo, ratio, floor):
    """``expo[j] = -q / 8`` and ``ratio[j] = G_i G_j / sqrt(det S)`` for ``j0 <= j < j0 + BLOCK``.

    The same operations as the unrolled ``_unrolled.block_d*`` functions, as loops (used for
    ``d`` above ``_codegen.MAX_UNROLLED_D``).
    """
    d = Mx.shape[0]
    A = np.empty((d * (d + 1)) // 2)
    bb = np.empty(d)
    lv = np.empty(d)
    for j in range(j0, j0 + BLOCK):
        _, pinv, q_ = ldl_generic(Hx, Mx, i, Hy, My, j, A, bb, lv, floor)
        expo[j] = -0.125 * q_
        ratio[j] = (Gx[i] * Gy[j]) * math.sqrt(pinv)


@numba.njit(**_NJIT)
def _ldl_log_xy(Hx, Mx, i, Hy, My, j, d, work, floor):
    """One pair in the log domain: returns ``(log det S, quad, smallest pivot)``.

    Used for sets of extreme scale or conditioning. Pivots are clamped at ``floor`` (the
    exact lower bound 1 of whitened pair matrices) and multipliers at their exact bound
    ``|l_mk| <= sqrt(S_mm / p_k)``, so that rounding in nearly singular matrices cannot
    overflow: the result is always finite. Stops early (returning the non-positive pivot)
    when ``S`` is not positive definite.
    """
    ntri = (d * (d + 1)) // 2
    A = work[:ntri]
    bb = work[ntri : ntri + d]
    dg = work[ntri + d : ntri + 2 * d]
    for e in range(ntri):
        A[e] = Hx[e, i] + Hy[e, j]
    for k in range(d):
        bb[k] = Mx[k, i] - My[k, j]
        dg[k] = A[(k * (k + 1)) // 2 + k]
    logdet = 0.0
    quad = 0.0
    minpiv = np.inf
    for k in range(d):
        kk = (k * (k + 1)) // 2 + k
        p = max(A[kk], floor)
        minpiv = min(minpiv, p)
        if not p > 0.0:
            return logdet, quad, minpiv
        logdet += math.log(p)
        inv = 1.0 / p
        quad += bb[k] * bb[k] * inv
        for m in range(k + 1, d):
            base = (m * (m + 1)) // 2
            lim = math.sqrt(dg[m] * inv)
            lm = min(max(A[base + k] * inv, -lim), lim)
            bb[m] -= lm * bb[k]
            for c in range(k + 1, m + 1):
                A[base + c] -= lm * A[(c * (c + 1)) // 2 + k]
    return logdet, quad, minpiv


@numba.njit(**_NJIT)
def exp_times(expo, ratio, out, j0, j1):
    """``out[j] = min(exp(expo[j]) * ratio[j], 1)`` for ``j0 <= j < j1`` (vectorised exp)."""
    for j in range(j0, j1):
        out[j] = min(exp_neg_scalar(expo[j]) * ratio[j], 1.0)


@numba.njit(**_NJIT)
def special_value(Hx, Mx, LRx, Ex, Bx, i, Hy, My, LRy, Ey, By, j, work, floor):
    """Kernel value of a pair with an empty set or a set of extreme scale."""
    if Ex[i] == 1 or Ey[j] == 1:
        return 1.0 if (Ex[i] == 1 and Ey[j] == 1) else 0.0
    # Extreme scales: the same factorisation in the log domain.
    logdet, q, _ = _ldl_log_xy(Hx, Mx, i, Hy, My, j, Mx.shape[0], work, floor)
    v = math.exp(-0.125 * q + (0.5 * (LRx[i] + LRy[j]) - 0.5 * logdet))
    return min(v, 1.0) if v >= 0.0 else 0.0
