"""Compiled loops of the normalized expected likelihood (NEL) kernel.

The NEL kernel between two sets only needs the *raw sums*

    R(A, B) = sum_{a in A} sum_{b in B} exp(-||z_a - z_b||^2)

over all pairs of whitened contacts ``z = L^{-1} x / 2`` (``Sigma0 = L L^T``), so that
``exp(-||z_a - z_b||^2) = exp(-1/4 (x_a - x_b)^T Sigma0^{-1} (x_a - x_b))``; the kernel is
``R(A, B) / sqrt(R(A, A) R(B, B))``. Dimensions with zero variance in ``Sigma0`` are passed
separately as *exact* coordinates: a pair contributes only if it agrees exactly in them (the
``sigma -> 0`` limit of the Gaussian factor).

The loops are fused: no ``P x P`` matrix of pair values is ever formed. Points are stored
feature-major (``(d, n_points)``), and for one contact of a row set the squared distances to
a contiguous block of column points are accumulated feature by feature into a small buffer,
then exponentiated with a branch-free, vectorisable ``exp`` (Cody-Waite range reduction and a
degree-13 polynomial, relative error below 1e-15) and added to a per-point accumulator; the
accumulator is finally summed per column set. Work is split into column blocks of about
``block_points`` points that write disjoint columns of the result, so blocks run in parallel
threads (joblib, the compiled functions release the GIL), or as tasks of another joblib
backend (e.g. dask) that return their columns.
"""

from __future__ import annotations

import itertools

import numpy as np
from joblib import effective_n_jobs
from numba import njit

from ._fastexp import exp_neg_scalar as _exp_neg_scalar

__all__ = [
    "exp_neg",
    "nel_cross_sums",
    "nel_self_sums",
    "nel_sym_sums",
    "normalize_sums",
]

# Below this many point pairs a Gram computation runs in the calling thread.
_SERIAL_PAIRS = 16_000_000
# Target number of column points per work block (the buffers then stay in L1/L2 cache).
_BLOCK_POINTS = 1024

# Numba fast-math flags: allow contraction into FMA and ignoring the sign of zero, but keep
# reassociation off so that the range reduction of ``exp_neg`` is evaluated as written.
_FASTMATH = {"nsz", "contract", "arcp"}


@njit(fastmath=_FASTMATH, nogil=True, cache=True)
def _exp_neg_array(t, out):
    for i in range(t.size):
        out[i] = _exp_neg_scalar(t[i])


def exp_neg(t):
    """Evaluate the engine's ``exp`` on an array of non-positive values (for testing).

    Parameters
    ----------
    t : array-like of float
        Arguments, ``t <= 0``.

    Returns
    -------
    ndarray
        ``exp(t)``, with values below ``exp(-708)`` flushed to zero.
    """
    t = np.ascontiguousarray(t, dtype=np.float64).ravel()
    out = np.empty_like(t)
    _exp_neg_array(t, out)
    return out


@njit(inline="always", fastmath=_FASTMATH)
def _sq_dist_to_row(Zt, Et, h, ZBt, EBt, a, b, buf):
    # buf[l] = ||Zt[:, h] - ZBt[:, a + l]||^2 (+inf where an exact coordinate differs).
    dc = Zt.shape[0]
    de = Et.shape[0]
    if dc > 0:
        z0 = Zt[0, h]
        row = ZBt[0, a:b]
        for l in range(row.size):
            t = z0 - row[l]
            buf[l] = t * t
        for k in range(1, dc):
            zk = Zt[k, h]
            row = ZBt[k, a:b]
            for l in range(row.size):
                t = zk - row[l]
                buf[l] += t * t
    else:
        buf[:] = 0.0
    for k in range(de):
        ek = Et[k, h]
        row = EBt[k, a:b]
        for l in range(row.size):
            buf[l] += np.inf if row[l] != ek else 0.0


@njit(inline="always", fastmath=_FASTMATH)
def _accumulate_exp(buf, acc):
    for l in range(buf.size):
        acc[l] += _exp_neg_scalar(-buf[l])


@njit(fastmath=_FASTMATH, nogil=True, cache=True)
def _sym_block(Zt, Et, off, s0, s1, out, col0):
    # Raw sums out[i, j - col0] for all i <= j with column sets j in [s0, s1).
    p0 = off[s0]
    p1 = off[s1]
    width = p1 - p0
    buf_all = np.empty(width)
    acc_all = np.empty(width)
    for i in range(s1):
        j0 = max(i, s0)
        a = off[j0]
        if a >= p1 or off[i + 1] == off[i]:
            continue
        buf = buf_all[a - p0 :]
        acc = acc_all[a - p0 :]
        acc[:] = 0.0
        for h in range(off[i], off[i + 1]):
            _sq_dist_to_row(Zt, Et, h, Zt, Et, a, p1, buf)
            _accumulate_exp(buf, acc)
        for j in range(j0, s1):
            seg = acc_all[off[j] - p0 : off[j + 1] - p0]
            s = 0.0
            for l in range(seg.size):
                s += seg[l]
            out[i, j - col0] = s


@njit(fastmath=_FASTMATH, nogil=True, cache=True)
def _cross_block(ZAt, EAt, offA, ZBt, EBt, offB, s0, s1, out, col0):
    # Raw sums out[i, j - col0] for all row sets i and column sets j in [s0, s1).
    p0 = offB[s0]
    p1 = offB[s1]
    width = p1 - p0
    buf = np.empty(width)
    acc = np.empty(width)
    for i in range(offA.size - 1):
        if offA[i + 1] == offA[i] or width == 0:
            continue
        acc[:] = 0.0
        for h in range(offA[i], offA[i + 1]):
            _sq_dist_to_row(ZAt, EAt, h, ZBt, EBt, p0, p1, buf)
            _accumulate_exp(buf, acc)
        for j in range(s0, s1):
            seg = acc[offB[j] - p0 : offB[j + 1] - p0]
            s = 0.0
            for l in range(seg.size):
                s += seg[l]
            out[i, j - col0] = s


@njit(fastmath=_FASTMATH, nogil=True, cache=True)
def _self_sums(Zt, Et, off, out):
    n_max = 0
    for i in range(off.size - 1):
        n_max = max(n_max, off[i + 1] - off[i])
    buf_all = np.empty(n_max)
    acc_all = np.empty(n_max)
    for i in range(off.size - 1):
        a = off[i]
        b = off[i + 1]
        buf = buf_all[: b - a]
        acc = acc_all[: b - a]
        acc[:] = 0.0
        for h in range(a, b):
            _sq_dist_to_row(Zt, Et, h, Zt, Et, a, b, buf)
            _accumulate_exp(buf, acc)
        s = 0.0
        for l in range(acc.size):
            s += acc[l]
        out[i] = s


def _column_blocks(off, block_points):
    """Split sets into consecutive groups of about ``block_points`` contacts."""
    n = off.size - 1
    bounds = [0]
    while bounds[-1] < n:
        start = bounds[-1]
        stop = int(np.searchsorted(off, off[start] + block_points, side="right")) - 1
        bounds.append(min(max(stop, start + 1), n))
    return bounds


def _sym_task(out, Zt, Et, off, s0, s1):
    # Column sets [s0, s1) of the upper triangle: in place, or returned (rows < s1 only).
    if out is not None:
        _sym_block(Zt, Et, off, s0, s1, out, 0)
        return None
    block = np.zeros((s1, s1 - s0))
    _sym_block(Zt, Et, off, s0, s1, block, s0)
    return s0, block


def _cross_task(out, ZAt, EAt, offA, ZBt, EBt, offB, s0, s1):
    if out is not None:
        _cross_block(ZAt, EAt, offA, ZBt, EBt, offB, s0, s1, out, 0)
        return None
    block = np.zeros((offA.size - 1, s1 - s0))
    _cross_block(ZAt, EAt, offA, ZBt, EBt, offB, s0, s1, block, s0)
    return s0, block


def _place_columns(out, result):
    s0, block = result
    out[: block.shape[0], s0 : s0 + block.shape[1]] = block


def _run_blocks(task, args, bounds, out, n_pairs, n_jobs):
    """Run ``task(out, *args, s0, s1)`` over the column blocks, serially or with joblib.

    Column blocks write disjoint columns of ``out``; with a process-based joblib backend
    (e.g. ``parallel_config(backend="dask")``) they return their columns instead (see
    :func:`skcontact.kernels._blocks.dispatch`).
    """
    from ._blocks import dispatch

    tasks = list(itertools.pairwise(bounds))
    n_workers = 1 if n_pairs < _SERIAL_PAIRS else min(effective_n_jobs(n_jobs), len(tasks))
    if n_workers <= 1:
        for s0, s1 in tasks:
            task(out, *args, s0, s1)
        return
    # Largest blocks first (dynamic dispatch keeps the threads busy).
    dispatch(task, [(*args, s0, s1) for s0, s1 in tasks[::-1]], out, _place_columns, n_workers)


def _check_engine_inputs(Zt, Et, off):
    Zt = np.ascontiguousarray(Zt, dtype=np.float64)
    Et = np.ascontiguousarray(Et, dtype=np.float64)
    off = np.ascontiguousarray(off, dtype=np.int64)
    if Zt.ndim != 2 or Et.ndim != 2 or Zt.shape[1] != Et.shape[1] or Zt.shape[1] != off[-1]:
        raise ValueError("Inconsistent whitened point arrays passed to the NEL engine.")
    return Zt, Et, off


def nel_sym_sums(Zt, Et, off, *, n_jobs=None, block_points=_BLOCK_POINTS):
    """Raw pair sums ``R(X_i, X_j)`` of all sets of one collection (symmetric).

    Parameters
    ----------
    Zt : ndarray of shape (d_continuous, n_points)
        Whitened continuous coordinates, feature-major.
    Et : ndarray of shape (d_exact, n_points)
        Exact-match coordinates, feature-major (``d_exact`` may be 0).
    off : ndarray of shape (n_sets + 1,)
        Set boundaries.
    n_jobs : int, default=None
        Threads (joblib semantics); small problems always run serially.
    block_points : int, default=1024
        Target number of column points per work block.

    Returns
    -------
    ndarray of shape (n_sets, n_sets)
        Symmetric matrix of raw sums (zero rows/columns for empty sets).
    """
    Zt, Et, off = _check_engine_inputs(Zt, Et, off)
    n = off.size - 1
    out = np.zeros((n, n))
    if n == 0 or off[-1] == 0:
        return out
    bounds = _column_blocks(off, block_points)
    n_pairs = int(off[-1]) ** 2 // 2

    _run_blocks(_sym_task, (Zt, Et, off), bounds, out, n_pairs, n_jobs)
    upper = np.triu_indices(n, 1)
    out[upper[1], upper[0]] = out[upper]
    return out


def nel_cross_sums(ZAt, EAt, offA, ZBt, EBt, offB, *, n_jobs=None, block_points=_BLOCK_POINTS):
    """Raw pair sums ``R(A_i, B_j)`` between two collections.

    Parameters
    ----------
    ZAt, EAt : ndarray of shape (d_continuous, n_points_A), (d_exact, n_points_A)
        Whitened and exact coordinates of the row sets.
    offA : ndarray of shape (n_A + 1,)
        Row set boundaries.
    ZBt, EBt : ndarray of shape (d_continuous, n_points_B), (d_exact, n_points_B)
        Whitened and exact coordinates of the column sets.
    offB : ndarray of shape (n_B + 1,)
        Column set boundaries.
    n_jobs : int, default=None
        Threads (joblib semantics); small problems always run serially.
    block_points : int, default=1024
        Target number of column points per work block.

    Returns
    -------
    ndarray of shape (n_A, n_B)
        Raw sums.
    """
    ZAt, EAt, offA = _check_engine_inputs(ZAt, EAt, offA)
    ZBt, EBt, offB = _check_engine_inputs(ZBt, EBt, offB)
    if ZAt.shape[0] != ZBt.shape[0] or EAt.shape[0] != EBt.shape[0]:
        raise ValueError("Row and column sets passed to the NEL engine differ in dimension.")
    nA, nB = offA.size - 1, offB.size - 1
    out = np.zeros((nA, nB))
    if nA == 0 or nB == 0 or offA[-1] == 0 or offB[-1] == 0:
        return out
    bounds = _column_blocks(offB, block_points)
    n_pairs = int(offA[-1]) * int(offB[-1])

    _run_blocks(_cross_task, (ZAt, EAt, offA, ZBt, EBt, offB), bounds, out, n_pairs, n_jobs)
    return out


def nel_self_sums(Zt, Et, off):
    """Raw self sums ``R(X_i, X_i)`` of every set (the diagonal of :func:`nel_sym_sums`).

    Parameters
    ----------
    Zt, Et : ndarray of shape (d_continuous, n_points), (d_exact, n_points)
        Whitened and exact coordinates.
    off : ndarray of shape (n_sets + 1,)
        Set boundaries.

    Returns
    -------
    ndarray of shape (n_sets,)
        Raw self sums (``>= n_i``; 0 for empty sets).
    """
    Zt, Et, off = _check_engine_inputs(Zt, Et, off)
    out = np.zeros(off.size - 1)
    if off[-1] > 0:
        _self_sums(Zt, Et, off, out)
    return out


def normalize_sums(raw, diag_rows, diag_cols):
    """Turn raw sums into NEL kernel values with the empty-set convention.

    ``k = raw / sqrt(diag_rows diag_cols)``, clipped to ``[0, 1]`` (Cauchy-Schwarz), with
    ``k(empty, empty) = 1`` and ``k(empty, non-empty) = 0``.

    Parameters
    ----------
    raw : ndarray of shape (n_rows, n_cols)
        Raw pair sums.
    diag_rows : ndarray of shape (n_rows,)
        Raw self sums of the row sets (0 for empty sets).
    diag_cols : ndarray of shape (n_cols,)
        Raw self sums of the column sets (0 for empty sets).

    Returns
    -------
    ndarray of shape (n_rows, n_cols)
        Kernel values.
    """
    empty_r = diag_rows <= 0.0
    empty_c = diag_cols <= 0.0
    scale_r = 1.0 / np.sqrt(np.where(empty_r, 1.0, diag_rows))
    scale_c = 1.0 / np.sqrt(np.where(empty_c, 1.0, diag_cols))
    K = raw * scale_r[:, None]
    K *= scale_c[None, :]
    np.clip(K, 0.0, 1.0, out=K)
    if empty_r.any() and empty_c.any():
        K[np.ix_(empty_r, empty_c)] = 1.0
    return K
