"""Surface-normal estimation for point clouds (the unit-normal checks live in ``_geometry``)."""

from __future__ import annotations

import numbers

import numpy as np
from scipy.spatial import cKDTree

from ._geometry import _unit

__all__ = ["estimate_normals"]


def estimate_normals(points, k=10, radius=None, orient="outward"):
    """Estimate unit surface normals of a point cloud by local PCA.

    For each point the covariance of its neighbourhood (the point itself included) is
    computed, and the normal is the eigenvector with the smallest eigenvalue. Neighbourhoods
    come from a :class:`scipy.spatial.cKDTree`: the ``k`` nearest points, or all points within
    ``radius``.

    Parameters
    ----------
    points : array-like of shape (n_points, 3)
        The point cloud.
    k : int, default=10
        Neighbourhood size (including the point) when ``radius`` is None; at least 3. Clipped
        to ``n_points``.
    radius : float, default=None
        If given, use all points within this distance instead of the ``k`` nearest; every
        neighbourhood must then hold at least 3 points.
    orient : "outward" or array-like of shape (3,), default="outward"
        Sign rule: ``"outward"`` points each normal away from the cloud's centroid
        (``u . (p - c) >= 0``, right for convex, closed shapes); an array is a viewpoint the
        normals point towards (``u . (v - p) >= 0``). Where that product is exactly zero, the
        sign making the normal's largest-magnitude component positive is used.

    Returns
    -------
    normals : ndarray of shape (n_points, 3)
        Unit normals. On flat or sharply curved neighbourhoods the estimate is exact up to
        sampling; on degenerate (collinear) neighbourhoods the smallest eigenvector is not
        unique and one of them is returned deterministically.

    Raises
    ------
    ValueError
        If there are fewer than 3 points, ``k < 3``, or a radius neighbourhood holds fewer
        than 3 points (the message names the point).

    Examples
    --------
    >>> import numpy as np
    >>> from skcontact.extraction import estimate_normals
    >>> g = np.linspace(-1, 1, 5)
    >>> plane = np.column_stack([np.repeat(g, 5), np.tile(g, 5), np.zeros(25)])
    >>> n = estimate_normals(plane, k=8, orient=[0, 0, 10])
    >>> np.allclose(n, [0, 0, 1])
    True
    """
    pts = np.asarray(points, dtype=np.float64)
    if pts.ndim != 2 or pts.shape[1] != 3:
        raise ValueError(f"points must have shape (n_points, 3), got {pts.shape}.")
    if not np.all(np.isfinite(pts)):
        raise ValueError("points contains NaN or infinite values.")
    n = pts.shape[0]
    if n < 3:
        raise ValueError(f"Normal estimation needs at least 3 points, got {n}.")
    tree = cKDTree(pts)
    if radius is None:
        if not isinstance(k, numbers.Integral) or isinstance(k, bool) or k < 3:
            raise ValueError(f"k must be an integer >= 3, got {k!r}.")
        kk = min(int(k), n)
        _, idx = tree.query(pts, k=kk)
        nb = pts[idx]  # (n, kk, 3)
        centred = nb - nb.mean(axis=1, keepdims=True)
        cov = np.einsum("nki,nkj->nij", centred, centred) / kk
    else:
        if not isinstance(radius, numbers.Real) or not radius > 0:
            raise ValueError(f"radius must be a positive number, got {radius!r}.")
        lists = tree.query_ball_point(pts, r=float(radius))
        counts = np.array([len(x) for x in lists], dtype=np.int64)
        if np.any(counts < 3):
            i = int(np.flatnonzero(counts < 3)[0])
            raise ValueError(
                f"Point {i} has only {counts[i]} point(s) within radius={radius} (itself "
                "included); at least 3 are needed. Increase radius or use k."
            )
        owner = np.repeat(np.arange(n), counts)
        nb = pts[np.concatenate([np.asarray(x, dtype=np.int64) for x in lists])]
        cnt = counts.astype(np.float64)[:, None]
        mean = np.stack([np.bincount(owner, nb[:, j], minlength=n) for j in range(3)], 1) / cnt
        centred = nb - mean[owner]
        outer = (centred[:, :, None] * centred[:, None, :]).reshape(-1, 9)
        cov = np.stack([np.bincount(owner, outer[:, j], minlength=n) for j in range(9)], 1)
        cov = cov.reshape(n, 3, 3) / cnt[:, :, None]
    _, vecs = np.linalg.eigh(cov)
    normals = vecs[:, :, 0]
    if isinstance(orient, str):
        if orient != "outward":
            raise ValueError(f"orient must be 'outward' or a viewpoint (3,), got {orient!r}.")
        toward = pts - pts.mean(axis=0)
    else:
        view = np.asarray(orient, dtype=np.float64)
        if view.shape != (3,) or not np.all(np.isfinite(view)):
            raise ValueError(
                f"orient viewpoint must be a finite array of shape (3,), got {orient!r}."
            )
        toward = view - pts
    side = np.sum(normals * toward, axis=1)
    largest = normals[np.arange(n), np.argmax(np.abs(normals), axis=1)]
    sign = np.where(side != 0, np.sign(side), np.sign(largest))
    return _unit(normals * sign[:, None])
