"""Compiled (numba) loops for the Bhattacharyya kernel between Gaussian fits of contact sets.

Notation. Set ``i`` has mean ``mu_i`` and covariance ``Sigma_i = C_i + D`` with ``C_i`` its
biased contact covariance and ``D = diag(Sigma0) + reg_covar * I``. The Bhattacharyya
coefficient is invariant under one common invertible linear map of all sets, so when ``D``
is positive definite everything is first whitened by ``W = D^(-1/2)``:
``mu~_i = W mu_i`` and ``Sigma~_i = W C_i W + I`` (``>= I``, hence well conditioned at any
scale). Otherwise ``W = I`` (``Sigma~_i = C_i + D``). Per set we keep, in
structure-of-arrays layout so that the per-pair loops vectorise across pairs,

* ``H[:, i]`` -- the lower triangle of ``Sigma~_i / 2`` (packed row by row),
* ``M[:, i]`` -- ``mu~_i``,
* ``G[i] = det(Sigma~_i)^(1/4)`` and ``LR[i] = log det(Sigma~_i) / 2``.

Per pair only ``S = H_i + H_j = (Sigma~_i + Sigma~_j) / 2`` is factorised (square-root-free
LDL^T, right-looking, ``d`` divisions), giving ``1 / det S`` as the product of the reciprocal
pivots and ``q = dmu^T S^-1 dmu`` by the same forward substitution, and

    k = exp(-q / 8) * G_i G_j * sqrt(1 / det S)          (= exp(-D_B), clipped to <= 1),

with one square root and no further division per pair. ``G_i`` is rounded (by an ulp or two)
so that the pair path gives exactly 1 on identical sets. The exponential is a vectorisable
polynomial (:mod:`._fastexp`, relative error below 1e-15; values below ``exp(-708)`` are 0),
applied to a whole row of pairs at once.

For whitened sets every pivot of every pair matrix is ``>= 1`` exactly (``S >= I``), so
pivots are clamped at 1, which removes rounding trouble of nearly singular sets. Pairs
involving a set whose determinant could over- or underflow, or whose whitened variances
exceed about 1e12 (contacts spread over more than ~1e6 times ``sqrt(D)``; float64 then
cannot resolve ``C_i + D`` any more), are flagged ``BIG`` and evaluated in the log domain
with bounded multipliers: always finite, in ``[0, 1]``, exact on identical sets.

The per-``d`` pair loops are generated (``_codegen.py`` -> ``_unrolled.py``), fully
unrolled, and vectorise across the ``BLOCK`` pairs of one row block; ``d`` above
``_codegen.MAX_UNROLLED_D`` uses the loop version :func:`block_generic`. Every value is
produced by the same sequence of IEEE operations whatever the position of the pair in a
block (the only fast-math flag is ``contract``, i.e. fused multiply-adds in fixed places;
no reassociation), so values do not depend on how the Gram matrix is tiled:
``k(i, j) == k(j, i)`` and ``k(i, i) == 1`` exactly, and slices of a Gram matrix equal
directly computed blocks bit for bit (which the Gram cache relies on).
"""

from __future__ import annotations

import itertools
import math

import numba
import numpy as np

from . import _unrolled

# The pair maths shared with the generated ``_unrolled.py`` live in the leaf module
# ``_pair_math`` (so that the generated code does not import its importer); the names stay
# importable from here.
from ._pair_math import (  # noqa: F401
    _NJIT,
    BLOCK,
    _ldl_log_xy,
    block_generic,
    exp_times,
    ldl_generic,
    special_value,
)


@numba.njit(**_NJIT)
def moments(points, offsets):
    """Means and biased covariances of packed sets (two-pass; zeros for empty sets)."""
    n = offsets.shape[0] - 1
    d = points.shape[1]
    means = np.zeros((n, d))
    covs = np.zeros((n, d, d))
    for i in range(n):
        a = offsets[i]
        b = offsets[i + 1]
        cnt = b - a
        if cnt == 0:
            continue
        for r in range(a, b):
            for k in range(d):
                means[i, k] += points[r, k]
        for k in range(d):
            means[i, k] /= cnt
        if cnt == 1:
            continue
        for r in range(a, b):
            for k in range(d):
                dk = points[r, k] - means[i, k]
                for m in range(k + 1):
                    covs[i, k, m] += dk * (points[r, m] - means[i, m])
        for k in range(d):
            for m in range(k + 1):
                v = covs[i, k, m] / cnt
                covs[i, k, m] = v
                covs[i, m, k] = v
    return means, covs


@numba.njit(**_NJIT)
def prepare_arrays(means, covs, counts, diag_add, whiten, npad):
    """Whitened, halved covariances ``H`` and whitened means ``M`` (padded to ``npad``)."""
    n, d = means.shape
    ntri = (d * (d + 1)) // 2
    H = np.zeros((ntri, npad))
    M = np.zeros((d, npad))
    E = np.zeros(npad, dtype=np.uint8)
    w = np.ones(d)
    if whiten:
        for k in range(d):
            w[k] = 1.0 / math.sqrt(diag_add[k])
    # Padding columns and empty sets get Sigma~ = I (harmless dummies).
    for j in range(npad):
        for k in range(d):
            H[(k * (k + 1)) // 2 + k, j] = 0.5
    for i in range(n):
        if counts[i] == 0:
            E[i] = 1
            continue
        for k in range(d):
            M[k, i] = w[k] * means[i, k]
            base = (k * (k + 1)) // 2
            for m in range(k + 1):
                v = w[k] * covs[i, k, m] * w[m]
                if m == k:
                    v = v + 1.0 if whiten else v + diag_add[k]
                H[base + m, i] = 0.5 * v
    return H, M, E


@numba.njit(**_NJIT)
def _unit_diagonal_factor(pinv_ii):
    """``G ~ det(Sigma~)^(1/4)`` with ``min(G * G * sqrt(pinv_ii), 1) == 1`` exactly.

    ``pinv_ii`` is the pair path's ``1 / det S`` of the pair (i, i), so that the pair path gives
    exactly 1 on identical sets: the smallest double with ``fl(fl(G G) sqrt(pinv_ii)) >= 1``
    (it differs from the exact fourth root by an ulp or two).
    """
    s = math.sqrt(pinv_ii)
    g = 1.0 / math.sqrt(s)
    if not (np.isfinite(g) and g > 0.0 and np.isfinite(g * g * s)):
        return 1.0  # only sets that take the log-domain path (never used there)
    # The rounded fourth root is within a few ulps of the answer; bounded search around it.
    for _ in range(16):
        if (g * g) * s >= 1.0:
            break
        g = np.nextafter(g, np.inf)
    for _ in range(16):
        lower = np.nextafter(g, 0.0)
        if (lower * lower) * s < 1.0:
            break
        g = lower
    return g


@numba.njit(**_NJIT)
def finalize_stats(H, M, E, det, pinv, n, floor):
    """``G``, ``LR``, ``BIG`` from the diagonal factorisations; index of a bad set or -1."""
    d = M.shape[0]
    npad = H.shape[1]
    G = np.ones(npad)
    LR = np.zeros(npad)
    BIG = np.zeros(npad, dtype=np.uint8)
    work = np.empty((d * (d + 1)) // 2 + 2 * d)
    # Beyond this trace of Sigma~ the direct path could overflow (det S <= trace^d), or, for
    # whitened sets (eigenvalues >= 1), rounding in the factorisation (about 1e-16 * trace)
    # would no longer be small against the pivots.
    big_trace = min(10.0 ** (290.0 / d), 1e12 if floor >= 1.0 else np.inf)
    tiny = 10.0 ** (-290.0 / d)
    bad = -1
    for i in range(n):
        if E[i] == 1:
            continue
        trace = 0.0
        for k in range(d):
            trace += 2.0 * H[(k * (k + 1)) // 2 + k, i]
        logdet, _, minpiv = _ldl_log_xy(H, M, i, H, M, i, d, work, floor)
        if not (minpiv > 0.0) or not np.isfinite(trace) or not np.isfinite(logdet):
            if bad < 0:
                bad = i
            continue
        LR[i] = 0.5 * logdet
        # Sets whose determinants (or those of their pair matrices, whose eigenvalues lie
        # between the smallest pivot and the trace) could leave the floating-point range are
        # evaluated in the log domain.
        if trace > big_trace or minpiv < tiny or not (det[i] > 0.0) or not np.isfinite(det[i]):
            BIG[i] = 1
        else:
            G[i] = _unit_diagonal_factor(pinv[i])
    return G, LR, BIG, bad


MIRROR_ROWS = 64


@numba.njit(**_NJIT)
def mirror_strip(out, r0, r1):
    """Copy the upper-triangle strip of rows ``r0 <= a < r1`` into the lower triangle."""
    n = out.shape[1]
    for a in range(r0, r1):
        for b in range(a + 1, r1):
            out[b, a] = out[a, b]
    for j in range(r1, n):
        dst = out[j]
        for a in range(r0, r1):
            dst[a] = out[a, j]


@numba.njit(**_NJIT)
def take_rows_cols(K, rows, cols):
    """``K[np.ix_(rows, cols)]`` (a copy), several times faster than NumPy's fancy indexing."""
    out = np.empty((rows.shape[0], cols.shape[0]))
    for a in range(rows.shape[0]):
        src = K[rows[a]]
        dst = out[a]
        for b in range(cols.shape[0]):
            dst[b] = src[cols[b]]
    return out


# ---------------------------------------------------------------------------- Python drivers

# Below this many pairs the serial loop is used: starting a thread pool and dispatching row
# blocks costs on the order of a millisecond, the time of ~1e5 pairs (the benchmark prints
# 1- and 2-thread timings; on a machine without idle cores threads do not pay at any size).
PARALLEL_MIN_PAIRS = 200_000


def _functions(d):
    return _unrolled.FUNCTIONS.get(d, _unrolled.GENERIC)


class SetStats:
    """Prepared per-set statistics for one ``D = diag(Sigma0) + reg_covar * I``."""

    __slots__ = ("BIG", "E", "G", "H", "LR", "M", "SP", "d", "diag_add", "floor", "n")

    def __init__(self, H, M, G, LR, E, BIG, n, d, floor, diag_add=None):
        self.H, self.M, self.G, self.LR, self.E, self.BIG = H, M, G, LR, E, BIG
        self.n, self.d, self.floor = n, d, floor
        # The D the statistics were prepared with (for cross_rows of new sets against them).
        self.diag_add = diag_add
        # Indices of the special (empty or extreme) sets, which take the slow path.
        self.SP = np.flatnonzero((E | BIG) != 0).astype(np.int64)

    def arrays(self):
        return self.H, self.M, self.G, self.LR, self.E, self.BIG, self.SP

    @property
    def nbytes(self):
        return sum(a.nbytes for a in self.arrays())


def prepare_stats(means, covs, counts, diag_add, *, name="X", sample_ids=None):
    """Whiten and factorise the set covariances once per hyperparameter setting.

    Raises ``ValueError`` naming the sample when a covariance ``C_i + D`` is not positive
    definite (only possible when ``D`` has zeros, i.e. ``reg_covar = 0``).
    """
    n, d = means.shape
    diag_add = np.ascontiguousarray(diag_add, dtype=np.float64)
    whiten = bool(np.all(diag_add > 0.0))
    # Padding: a whole number of blocks plus one, so that symmetric rows may start anywhere.
    npad = (-(-n // BLOCK) + 1) * BLOCK
    H, M, E = prepare_arrays(
        np.ascontiguousarray(means),
        np.ascontiguousarray(covs),
        np.ascontiguousarray(counts, dtype=np.int64),
        diag_add,
        whiten,
        npad,
    )
    # Whitened covariances are >= I, so every pivot of every pair matrix is >= 1 exactly;
    # clamping at 1 only removes rounding errors of ill-conditioned sets.
    floor = 1.0 if whiten else 0.0
    det = np.ones(npad)
    pinv = np.ones(npad)
    _functions(d)[1](H, M, n, det, pinv, floor)
    G, LR, BIG, bad = finalize_stats(H, M, E, det, pinv, n, floor)
    if bad >= 0:
        _raise_not_positive_definite(name, bad if sample_ids is None else int(sample_ids[bad]), d)
    return SetStats(H, M, G, LR, E, BIG, n, d, floor, diag_add)


def _raise_not_positive_definite(name, sample, d):
    raise ValueError(
        f"{name}: sample {sample} gives a covariance C_i + Sigma0 + reg_covar * I that is not "
        "positive definite or not finite (its contacts do not span all "
        f"{d} dimensions and Sigma0 + reg_covar * I is singular there, or the values are too "
        "large). Use reg_covar > 0 or a positive Sigma0 in those dimensions."
    )


@numba.njit(**_NJIT)
def _new_set_arrays(points, offsets, diag_add, whiten):
    """``prepare_stats``'s moments and whitening of packed sets, as one compiled call."""
    n = offsets.shape[0] - 1
    npad = ((n + BLOCK - 1) // BLOCK + 1) * BLOCK
    means, covs = moments(points, offsets)
    counts = offsets[1:] - offsets[:-1]
    H, M, E = prepare_arrays(means, covs, counts, diag_add, whiten, npad)
    return H, M, E, np.ones(npad), np.ones(npad), n


@numba.njit(**_NJIT)
def _new_set_factors(H, M, E, det, pinv, n, floor):
    """``prepare_stats``'s ``G``, ``LR``, ``BIG``, special sets and first bad set (or -1)."""
    G, LR, BIG, bad = finalize_stats(H, M, E, det, pinv, n, floor)
    SP = np.flatnonzero((E | BIG) != 0).astype(np.int64)
    return G, LR, BIG, SP, bad


# K(X, Y) of new packed sets X against prepared statistics y in one compiled call per d: the
# steps of prepare_stats for X followed by the serial rows of gram, on the same compiled
# functions with the same arguments, so ``out`` receives bitwise the values of
# ``gram(prepare_stats(...), sy)``. This saves the Python work between those calls (a few
# tens of microseconds, the cost of ~1,000 pairs), which dominates the prediction of one or
# a few candidates. One function per d (not one dispatching on d) so that a first call
# compiles only its own d's loops. numba's on-disk cache does not track callees: after
# regenerating _unrolled.py, clear the cache (as for every caller of those loops).
@numba.njit(**_NJIT)
def _cross_rows_d1(points, offsets, diag_add, whiten, floor, y, ny, out):
    H, M, E, det, pinv, n = _new_set_arrays(points, offsets, diag_add, whiten)
    _unrolled.diag_d1(H, M, n, det, pinv, floor)
    G, LR, BIG, SP, bad = _new_set_factors(H, M, E, det, pinv, n, floor)
    if bad < 0:
        Hy, My, Gy, LRy, Ey, By, SPy = y
        _unrolled.rows_d1(
            H, M, G, LR, E, BIG, SP, Hy, My, Gy, LRy, Ey, By, SPy, ny, 0, n, False, out, 0, floor
        )
    return bad


@numba.njit(**_NJIT)
def _cross_rows_d2(points, offsets, diag_add, whiten, floor, y, ny, out):
    H, M, E, det, pinv, n = _new_set_arrays(points, offsets, diag_add, whiten)
    _unrolled.diag_d2(H, M, n, det, pinv, floor)
    G, LR, BIG, SP, bad = _new_set_factors(H, M, E, det, pinv, n, floor)
    if bad < 0:
        Hy, My, Gy, LRy, Ey, By, SPy = y
        _unrolled.rows_d2(
            H, M, G, LR, E, BIG, SP, Hy, My, Gy, LRy, Ey, By, SPy, ny, 0, n, False, out, 0, floor
        )
    return bad


@numba.njit(**_NJIT)
def _cross_rows_d3(points, offsets, diag_add, whiten, floor, y, ny, out):
    H, M, E, det, pinv, n = _new_set_arrays(points, offsets, diag_add, whiten)
    _unrolled.diag_d3(H, M, n, det, pinv, floor)
    G, LR, BIG, SP, bad = _new_set_factors(H, M, E, det, pinv, n, floor)
    if bad < 0:
        Hy, My, Gy, LRy, Ey, By, SPy = y
        _unrolled.rows_d3(
            H, M, G, LR, E, BIG, SP, Hy, My, Gy, LRy, Ey, By, SPy, ny, 0, n, False, out, 0, floor
        )
    return bad


@numba.njit(**_NJIT)
def _cross_rows_d4(points, offsets, diag_add, whiten, floor, y, ny, out):
    H, M, E, det, pinv, n = _new_set_arrays(points, offsets, diag_add, whiten)
    _unrolled.diag_d4(H, M, n, det, pinv, floor)
    G, LR, BIG, SP, bad = _new_set_factors(H, M, E, det, pinv, n, floor)
    if bad < 0:
        Hy, My, Gy, LRy, Ey, By, SPy = y
        _unrolled.rows_d4(
            H, M, G, LR, E, BIG, SP, Hy, My, Gy, LRy, Ey, By, SPy, ny, 0, n, False, out, 0, floor
        )
    return bad


@numba.njit(**_NJIT)
def _cross_rows_d5(points, offsets, diag_add, whiten, floor, y, ny, out):
    H, M, E, det, pinv, n = _new_set_arrays(points, offsets, diag_add, whiten)
    _unrolled.diag_d5(H, M, n, det, pinv, floor)
    G, LR, BIG, SP, bad = _new_set_factors(H, M, E, det, pinv, n, floor)
    if bad < 0:
        Hy, My, Gy, LRy, Ey, By, SPy = y
        _unrolled.rows_d5(
            H, M, G, LR, E, BIG, SP, Hy, My, Gy, LRy, Ey, By, SPy, ny, 0, n, False, out, 0, floor
        )
    return bad


@numba.njit(**_NJIT)
def _cross_rows_d6(points, offsets, diag_add, whiten, floor, y, ny, out):
    H, M, E, det, pinv, n = _new_set_arrays(points, offsets, diag_add, whiten)
    _unrolled.diag_d6(H, M, n, det, pinv, floor)
    G, LR, BIG, SP, bad = _new_set_factors(H, M, E, det, pinv, n, floor)
    if bad < 0:
        Hy, My, Gy, LRy, Ey, By, SPy = y
        _unrolled.rows_d6(
            H, M, G, LR, E, BIG, SP, Hy, My, Gy, LRy, Ey, By, SPy, ny, 0, n, False, out, 0, floor
        )
    return bad


@numba.njit(**_NJIT)
def _cross_rows_d7(points, offsets, diag_add, whiten, floor, y, ny, out):
    H, M, E, det, pinv, n = _new_set_arrays(points, offsets, diag_add, whiten)
    _unrolled.diag_d7(H, M, n, det, pinv, floor)
    G, LR, BIG, SP, bad = _new_set_factors(H, M, E, det, pinv, n, floor)
    if bad < 0:
        Hy, My, Gy, LRy, Ey, By, SPy = y
        _unrolled.rows_d7(
            H, M, G, LR, E, BIG, SP, Hy, My, Gy, LRy, Ey, By, SPy, ny, 0, n, False, out, 0, floor
        )
    return bad


@numba.njit(**_NJIT)
def _cross_rows_d8(points, offsets, diag_add, whiten, floor, y, ny, out):
    H, M, E, det, pinv, n = _new_set_arrays(points, offsets, diag_add, whiten)
    _unrolled.diag_d8(H, M, n, det, pinv, floor)
    G, LR, BIG, SP, bad = _new_set_factors(H, M, E, det, pinv, n, floor)
    if bad < 0:
        Hy, My, Gy, LRy, Ey, By, SPy = y
        _unrolled.rows_d8(
            H, M, G, LR, E, BIG, SP, Hy, My, Gy, LRy, Ey, By, SPy, ny, 0, n, False, out, 0, floor
        )
    return bad


@numba.njit(**_NJIT)
def _cross_rows_d9(points, offsets, diag_add, whiten, floor, y, ny, out):
    H, M, E, det, pinv, n = _new_set_arrays(points, offsets, diag_add, whiten)
    _unrolled.diag_d9(H, M, n, det, pinv, floor)
    G, LR, BIG, SP, bad = _new_set_factors(H, M, E, det, pinv, n, floor)
    if bad < 0:
        Hy, My, Gy, LRy, Ey, By, SPy = y
        _unrolled.rows_d9(
            H, M, G, LR, E, BIG, SP, Hy, My, Gy, LRy, Ey, By, SPy, ny, 0, n, False, out, 0, floor
        )
    return bad


@numba.njit(**_NJIT)
def _cross_rows_generic(points, offsets, diag_add, whiten, floor, y, ny, out):
    H, M, E, det, pinv, n = _new_set_arrays(points, offsets, diag_add, whiten)
    _unrolled.diag_generic(H, M, n, det, pinv, floor)
    G, LR, BIG, SP, bad = _new_set_factors(H, M, E, det, pinv, n, floor)
    if bad < 0:
        Hy, My, Gy, LRy, Ey, By, SPy = y
        _unrolled.rows_generic(
            H, M, G, LR, E, BIG, SP, Hy, My, Gy, LRy, Ey, By, SPy, ny, 0, n, False, out, 0, floor
        )
    return bad


_CROSS_ROWS = {
    1: _cross_rows_d1,
    2: _cross_rows_d2,
    3: _cross_rows_d3,
    4: _cross_rows_d4,
    5: _cross_rows_d5,
    6: _cross_rows_d6,
    7: _cross_rows_d7,
    8: _cross_rows_d8,
    9: _cross_rows_d9,
}


def cross_rows(points, offsets, sy, *, name="X", sample_ids=None):
    """Float64 ``K(X, Y)`` of packed sets ``X`` against prepared ``sy`` (serial, one call).

    Bitwise equal to ``gram(prepare_stats(*set_moments(X), sy.diag_add), sy)``, and raises
    the same ``ValueError`` naming the sample.
    """
    if points.shape[1] != sy.d or sy.diag_add is None:
        raise ValueError("Statistics prepared for different dimensions or hyperparameters.")
    n = offsets.shape[0] - 1
    out = np.empty((n, sy.n))
    if n == 0 or sy.n == 0:
        return out
    whiten = sy.floor == 1.0
    # Contiguous inputs: one compiled signature (ContactSets' arrays already are).
    points = np.ascontiguousarray(points, dtype=np.float64)
    offsets = np.ascontiguousarray(offsets, dtype=np.int64)
    func = _CROSS_ROWS.get(sy.d, _cross_rows_generic)
    bad = func(points, offsets, sy.diag_add, whiten, sy.floor, sy.arrays(), sy.n, out)
    if bad >= 0:
        _raise_not_positive_definite(
            name, bad if sample_ids is None else int(sample_ids[bad]), sy.d
        )
    return out


def _symmetric_row_splits(n, n_tasks):
    # Row i of the upper triangle holds n - i pairs; split into chunks of equal work.
    rows = np.arange(n + 1, dtype=np.float64)
    cum = rows * n - rows * (rows - 1) / 2.0
    targets = np.linspace(0.0, cum[-1], n_tasks + 1)
    bounds = np.unique(np.searchsorted(cum, targets).clip(0, n))
    bounds[0], bounds[-1] = 0, n
    return [(int(a), int(b)) for a, b in itertools.pairwise(bounds) if b > a]


def _even_splits(n, n_tasks):
    bounds = np.unique(np.linspace(0, n, n_tasks + 1).astype(np.int64))
    return [(int(a), int(b)) for a, b in itertools.pairwise(bounds) if b > a]


def gram_block(sx, sy, r0, r1):
    """Rows ``r0:r1`` of ``K(X, Y)`` as a new array (a self-contained task, e.g. for dask)."""
    out = np.empty((r1 - r0, sy.n))
    rows = _functions(sx.d)[0]
    rows(*sx.arrays(), *sy.arrays(), sy.n, r0, r1, False, out, r0, sx.floor)
    return out


@numba.njit(**_NJIT)
def store_strip(out, strip, c0, c1):
    """Write the upper-triangle strip ``strip`` (rows ``c0:c1``) and its mirror into ``out``.

    ``strip[a - c0, j]`` holds ``k(a, j)`` for ``j >= a``; ``out`` may be float32 (values are
    rounded once, from float64).
    """
    n = out.shape[1]
    for a in range(c0, c1):
        src = strip[a - c0]
        dst = out[a]
        for j in range(a, n):
            dst[j] = src[j]
    mirror_strip(out, c0, c1)


@numba.njit(**_NJIT)
def place_upper_block(out, block, r0):
    """Place a returned symmetric row block (rows ``r0:``, columns ``r0:``) and its mirror."""
    nr = block.shape[0]
    n = out.shape[1]
    for t in range(nr):
        a = r0 + t
        src = block[t]
        dst = out[a]
        for j in range(a, n):
            dst[j] = src[j - r0]
    mirror_strip(out, r0, r0 + nr)


def _sym_task(out, sx, r0, r1):
    """Rows ``r0:r1`` of the symmetric Gram of ``sx`` (upper triangle, mirrored).

    With ``out`` (same process) the rows are written in place in strips of ``MIRROR_ROWS``
    rows, each mirrored while still in cache (a strip's mirror writes only the columns of
    its own rows: tasks never overlap). Without, the block ``K[r0:r1, r0:]`` is returned
    (upper triangle valid) for :func:`place_upper_block`.
    """
    rows = _functions(sx.d)[0]
    ax = sx.arrays()
    n = sx.n
    direct = out is not None and out.dtype == np.float64
    if out is None:
        block = np.empty((r1 - r0, n - r0))
    strip = None if direct else np.empty((min(MIRROR_ROWS, r1 - r0), n))
    for c0 in range(r0, r1, MIRROR_ROWS):
        c1 = min(c0 + MIRROR_ROWS, r1)
        if direct:
            rows(*ax, *ax, n, c0, c1, True, out, 0, sx.floor)
            mirror_strip(out, c0, c1)
            continue
        rows(*ax, *ax, n, c0, c1, True, strip, c0, sx.floor)
        if out is not None:
            store_strip(out, strip, c0, c1)
        else:
            block[c0 - r0 : c1 - r0, c0 - r0 :] = strip[: c1 - c0, c0:]
    return None if out is not None else (r0, block)


def _cross_task(out, sx, sy, r0, r1):
    """Rows ``r0:r1`` of ``K(X, Y)``: in place into ``out`` or returned as ``(r0, block)``."""
    rows = _functions(sx.d)[0]
    ax, ay = sx.arrays(), sy.arrays()
    m = sy.n
    if out is not None and out.dtype == np.float64:
        rows(*ax, *ay, m, r0, r1, False, out, 0, sx.floor)
        return None
    if out is None:
        block = np.empty((r1 - r0, m))
        rows(*ax, *ay, m, r0, r1, False, block, r0, sx.floor)
        return (r0, block)
    # Narrower output: float64 strips, cast once.
    strip = np.empty((min(MIRROR_ROWS, r1 - r0), m))
    for c0 in range(r0, r1, MIRROR_ROWS):
        c1 = min(c0 + MIRROR_ROWS, r1)
        rows(*ax, *ay, m, c0, c1, False, strip, c0, sx.floor)
        out[c0:c1] = strip[: c1 - c0]
    return None


def _place_sym(out, result):
    r0, block = result
    place_upper_block(out, block, r0)


def _place_cross(out, result):
    r0, block = result
    out[r0 : r0 + block.shape[0]] = block


def gram(sx, sy=None, *, n_jobs=None, dtype=np.float64):
    """Kernel matrix between prepared statistics (symmetric Gram when ``sy`` is None).

    The symmetric case computes the upper triangle only and mirrors it. Large problems are
    split into row blocks of equal work dispatched with joblib (:func:`._blocks.dispatch`):
    threads over the compiled loops (which release the GIL) by default, or the backend of
    an enclosing :func:`joblib.parallel_config` (e.g. ``"dask"``), whose tasks return their
    blocks to be assembled here. Values are computed in float64; a float32 ``dtype`` rounds
    them once per strip of rows, so temporary memory stays at a few strips per task.
    """
    from joblib import effective_n_jobs

    from ._blocks import TASK_BYTES, dispatch

    dtype = np.dtype(dtype)
    symmetric = sy is None
    sy = sx if symmetric else sy
    if sx.d != sy.d or sx.floor != sy.floor:
        raise ValueError("Statistics prepared for different dimensions or hyperparameters.")
    n, m = sx.n, sy.n
    out = np.empty((n, m), dtype=dtype)
    if n == 0 or m == 0:
        return out
    pairs = n * (n + 1) // 2 if symmetric else n * m
    n_workers = effective_n_jobs(n_jobs) if pairs >= PARALLEL_MIN_PAIRS else 1
    n_workers = max(1, min(n_workers, n))
    if n_workers == 1:
        if symmetric:
            _sym_task(out, sx, 0, n)
        else:
            _cross_task(out, sx, sy, 0, n)
        return out
    # Enough tasks to balance the load, and blocks small enough to travel between processes.
    n_tasks = max(4 * n_workers, -(-8 * pairs // TASK_BYTES))
    n_tasks = min(n_tasks, n)
    if symmetric:
        splits = _symmetric_row_splits(n, n_tasks)
        args = [(sx, a, b) for a, b in splits]
        return dispatch(_sym_task, args, out, _place_sym, n_workers)
    splits = _even_splits(n, n_tasks)
    args = [(sx, sy, a, b) for a, b in splits]
    return dispatch(_cross_task, args, out, _place_cross, n_workers)
