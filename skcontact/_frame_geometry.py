"""Geometry behind :mod:`skcontact.frames`: per-set axis frames, means and parameter checks.

Plain functions over packed arrays (``positions``, ``offsets``), used by
:func:`skcontact.frames.interaction_frame` and :class:`skcontact.ContactFrameAligner`.
"""

from __future__ import annotations

import numbers

import numpy as np

from ._geometry import _unit_rows


def _same_value(a, b):
    """Whether two parameter values are equal with the same types, dtypes and layout.

    Conservative: ``True`` only when ``joblib.hash`` of both is necessarily the same (so a
    remembered hash may be reused); anything unusual (NaN, unknown types) gives ``False``.
    """
    if type(a) is not type(b):
        return False
    if a is None or isinstance(a, str | bool | numbers.Number):
        return bool(a == b)
    if isinstance(a, list | tuple):
        return len(a) == len(b) and all(_same_value(u, v) for u, v in zip(a, b, strict=True))
    if isinstance(a, np.ndarray):
        return (
            a.dtype == b.dtype
            and a.dtype != object
            and a.shape == b.shape
            and a.flags.c_contiguous == b.flags.c_contiguous
            and a.flags.f_contiguous == b.flags.f_contiguous
            and bool(np.array_equal(a, b))
        )
    return False


# ---------------------------------------------------------------------------- geometry


def _cross(a, b):
    """Row-wise cross products of two ``(n, 3)`` float64 arrays: ``np.cross(a, b)``.

    The same products and differences as NumPy's implementation (elementwise, so bit for
    bit its result) without its axis handling, which costs several times the arithmetic
    for the few sets of one online prediction.
    """
    out = np.empty((a.shape[0], 3))
    np.multiply(a[:, 1], b[:, 2], out=out[:, 0])
    out[:, 0] -= a[:, 2] * b[:, 1]
    np.multiply(a[:, 2], b[:, 0], out=out[:, 1])
    out[:, 1] -= a[:, 0] * b[:, 2]
    np.multiply(a[:, 0], b[:, 1], out=out[:, 2])
    out[:, 2] -= a[:, 1] * b[:, 0]
    return out


def _norms(v, keepdims=False):
    """``np.linalg.norm(v, axis=1, keepdims=keepdims)`` of a real 2-D array (same calls)."""
    return np.sqrt(np.add.reduce(v * v, axis=1, keepdims=keepdims))


def _reference_directions(axes, reference):
    """Unit in-plane reference direction ``b1`` for each unit axis, shape (n, 3).

    ``reference`` (if given and not nearly parallel to the axis) is projected onto the plane
    normal to the axis; otherwise the world basis vector ``e_k`` with the smallest ``|a[k]|``
    (lowest ``k`` on ties) is projected.
    """
    n = axes.shape[0]
    k = np.argmin(np.abs(axes), axis=1)
    world = np.zeros((n, 3))
    world[np.arange(n), k] = 1.0
    if reference is None:
        r = world
    else:
        r = np.broadcast_to(reference, (n, 3)).astype(np.float64)
        # Fall back to the world rule where the reference is (nearly) parallel to the axis.
        parallel = _norms(_cross(r, axes)) <= 1e-6 * _norms(r)
        r = np.where(parallel[:, None], world, r)
    b1 = r - np.sum(r * axes, axis=1, keepdims=True) * axes
    norm = _norms(b1, keepdims=True)
    return b1 / np.where(norm > 0, norm, 1.0)


def _axis_frames(positions, offsets, origins, axes, *, handedness, reference, tol):
    """Frames from an origin and a first axis for packed sets (vectorised).

    Parameters
    ----------
    positions : ndarray of shape (n_total, 3)
    offsets : ndarray of shape (n + 1,)
    origins : ndarray of shape (n, 3)
    axes : ndarray of shape (n, 3), unit rows
    handedness : {"right", "left"}
    reference : None or ndarray of shape (3,)
    tol : float

    Returns
    -------
    ndarray of shape (n, 3, 3)
        Rotations whose columns are ``a_x, a_y, a_z``.
    """
    n = origins.shape[0]
    counts = np.diff(offsets)
    rep = np.repeat(np.arange(n), counts)
    q = positions - origins[rep]
    b1 = _reference_directions(axes, reference)
    b2 = _cross(axes, b1)

    def total(w):
        return np.bincount(rep, weights=w, minlength=n)

    def moments(q):
        c1 = np.sum(q * b1[rep], axis=1)
        c2 = np.sum(q * b2[rep], axis=1)
        return [
            total(c1 * c1),
            total(c1 * c2),
            total(c2 * c2),
            total(c1),
            total(c2),
            total(np.sum(q * q, axis=1)),
        ]

    s11, s12, s22, m1, m2, full = moments(q)
    overflow = ~np.isfinite(np.stack([s11, s12, s22, m1, m2, full])).all(axis=0)
    if np.any(overflow) and np.all(np.isfinite(q)):
        # Squares of coordinates beyond ~1e154 overflow. Every decision below compares
        # quantities of equal degree in q, so scaling a set by a positive constant leaves the
        # frame unchanged: redo those sets with q divided by its largest coordinate (the
        # other sets are divided by 1.0, which is exact).
        peak = np.zeros(n)
        np.maximum.at(peak, rep, np.max(np.abs(q), axis=1))
        scale = np.where(overflow & (peak > 0), peak, 1.0)
        s11, s12, s22, m1, m2, full = moments(q / scale[rep][:, None])
    trace = s11 + s22
    cnt = counts.astype(np.float64)

    # Principal direction of the 2x2 second-moment matrix in the (b1, b2) basis, with the
    # angle to b1 in (-pi/2, pi/2].
    # (+ 0.0 turns a -0.0 into +0.0 so that theta = +pi/2, never -pi/2, when s12 == 0.)
    theta = 0.5 * np.arctan2(2.0 * s12 + 0.0, s11 - s22)
    v1, v2 = np.cos(theta), np.sin(theta)
    gap = np.hypot(s11 - s22, 2.0 * s12)  # = lambda_max - lambda_min (times n)

    degenerate = (trace <= 0.0) | (trace <= tol**2 * full)
    tie = ~degenerate & (gap <= tol * trace)
    spread = np.sqrt(np.maximum(trace * cnt, 0.0))
    mean_norm = np.hypot(m1, m2)
    tie_mean = tie & (mean_norm > tol * spread)
    tie_ref = tie & ~tie_mean
    safe = np.where(mean_norm > 0, mean_norm, 1.0)
    v1 = np.where(tie_mean, m1 / safe, v1)
    v2 = np.where(tie_mean, m2 / safe, v2)
    # Sign rule: the contacts' mean must lie on the positive side of a_y.
    side = v1 * m1 + v2 * m2
    flip = ~degenerate & ~tie & (side < -tol * spread)
    v1 = np.where(flip, -v1, v1)
    v2 = np.where(flip, -v2, v2)
    fallback = degenerate | tie_ref
    v1 = np.where(fallback, 1.0, v1)
    v2 = np.where(fallback, 0.0, v2)

    a_y = v1[:, None] * b1 + v2[:, None] * b2
    norm = _norms(a_y, keepdims=True)
    a_y /= np.where(norm > 0, norm, 1.0)
    a_z = _cross(axes, a_y)
    if handedness == "left":
        a_z = -a_z
    return np.stack([axes, a_y, a_z], axis=2)


def _set_means(positions, offsets):
    n = offsets.size - 1
    counts = np.diff(offsets)
    rep = np.repeat(np.arange(n), counts)
    sums = np.stack([np.bincount(rep, weights=positions[:, k], minlength=n) for k in range(3)], 1)
    means = sums / np.maximum(counts, 1)[:, None]
    bad = ~np.isfinite(means).all(axis=1)
    if np.any(bad) and np.all(np.isfinite(positions)):
        # The sum overflowed (coordinates near the float64 limit): average the coordinates
        # divided by the count instead, which cannot overflow. Only for those sets, so that
        # every other mean stays bitwise what it was.
        w = positions / np.maximum(counts, 1)[rep][:, None]
        stable = np.stack([np.bincount(rep, weights=w[:, k], minlength=n) for k in range(3)], 1)
        means[bad] = stable[bad]
    return means


def _check_vector(value, name, *, unit=False):
    arr = np.asarray(value, dtype=np.float64)
    if arr.shape != (3,) or not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be a finite array of shape (3,), got {value!r}.")
    if unit:
        out, none = _unit_rows(arr[None])
        if none[0]:
            raise ValueError(f"{name} must be a non-zero vector.")
        arr = out[0]
    return arr
