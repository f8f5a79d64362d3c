"""Exact 2-D convex-polygon operations: area, centroid, hull, clipping and signed distance.

Part of the layer-0 :mod:`skcontact._geometry` package (imports nothing else of skcontact).
Polygons are ``(k, 2)`` float arrays; the circle stand-in has :data:`CIRCLE_VERTICES` vertices.
"""

from __future__ import annotations

import numpy as np

#: Number of vertices of the polygon that stands in for a circle in polygon operations. The
#: 64-gon is inscribed, so its radius error is at most ``r * (1 - cos(pi / 64)) ~ 0.0012 r``
#: (0.04 mm for a 3 cm cylinder).
CIRCLE_VERTICES = 64

_EPS = 1e-12


# --------------------------------------------------------------------------- 2-D polygons
def polygon_area(poly):
    """Signed area of a 2-D polygon (positive for counter-clockwise vertices).

    Parameters
    ----------
    poly : array-like of shape (k, 2)
        Polygon vertices in order.

    Returns
    -------
    float
        The signed area (shoelace formula); 0 for fewer than three vertices.

    Examples
    --------
    >>> from skcontact._geometry import polygon_area
    >>> polygon_area([[0, 0], [1, 0], [1, 1], [0, 1]])
    1.0
    """
    p = np.asarray(poly, dtype=np.float64).reshape(-1, 2)
    if p.shape[0] < 3:
        return 0.0
    x, y = p[:, 0], p[:, 1]
    return float(0.5 * (np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y)))


def _polygon_centroid(poly):
    p = np.asarray(poly, dtype=np.float64)
    x, y = p[:, 0], p[:, 1]
    xn, yn = np.roll(x, -1), np.roll(y, -1)
    cross = x * yn - xn * y
    a = cross.sum() / 2.0
    if abs(a) < _EPS:
        return p.mean(axis=0)
    return np.array([((x + xn) * cross).sum(), ((y + yn) * cross).sum()]) / (6.0 * a)


def convex_hull_2d(points, tol=1e-12):
    """Convex hull of 2-D points (Andrew's monotone chain).

    Parameters
    ----------
    points : array-like of shape (n, 2)
        The points.
    tol : float, default=1e-12
        Cross products below this are treated as collinear (collinear points are dropped).

    Returns
    -------
    ndarray of shape (k, 2)
        Hull vertices in counter-clockwise order. Degenerate inputs give fewer than three
        vertices: ``(0, 2)`` for no points, one vertex for coincident points, the two end
        points for collinear points.

    Examples
    --------
    >>> from skcontact._geometry import convex_hull_2d
    >>> convex_hull_2d([[0, 0], [1, 0], [0.5, 0.2], [1, 1], [0, 1]]).shape
    (4, 2)
    """
    p = np.asarray(points, dtype=np.float64).reshape(-1, 2)
    if p.shape[0] == 0:
        return np.empty((0, 2))
    p = np.unique(p, axis=0)
    if p.shape[0] <= 2:
        return p

    def cross(o, a, b):
        return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])

    lower = []
    for q in p:
        while len(lower) >= 2 and cross(lower[-2], lower[-1], q) <= tol:
            lower.pop()
        lower.append(q)
    upper = []
    for q in p[::-1]:
        while len(upper) >= 2 and cross(upper[-2], upper[-1], q) <= tol:
            upper.pop()
        upper.append(q)
    hull = np.array(lower[:-1] + upper[:-1])
    return hull


def clip_convex_polygons(subject, clip):
    """Intersection of two convex polygons (Sutherland–Hodgman clipping).

    Parameters
    ----------
    subject, clip : array-like of shape (k, 2)
        Convex polygons with counter-clockwise vertices.

    Returns
    -------
    ndarray of shape (m, 2)
        The intersection polygon (counter-clockwise); ``(0, 2)`` when the polygons do not
        overlap (touching along an edge or at a vertex gives a degenerate, zero-area result).

    Examples
    --------
    >>> from skcontact._geometry import clip_convex_polygons, polygon_area
    >>> a = [[0, 0], [2, 0], [2, 2], [0, 2]]
    >>> b = [[1, 1], [3, 1], [3, 3], [1, 3]]
    >>> polygon_area(clip_convex_polygons(a, b))
    1.0
    """
    # Plain Python floats: for the small polygons used here this is much faster than NumPy.
    out = [(float(x), float(y)) for x, y in np.asarray(subject, dtype=np.float64).reshape(-1, 2)]
    c = [(float(x), float(y)) for x, y in np.asarray(clip, dtype=np.float64).reshape(-1, 2)]
    for i in range(len(c)):
        if not out:
            break
        ax, ay = c[i]
        bx, by = c[(i + 1) % len(c)]
        ex, ey = bx - ax, by - ay
        inp = out
        out = []
        px, py = inp[-1]
        sp = ex * (py - ay) - ey * (px - ax)
        for cx, cy in inp:
            sc = ex * (cy - ay) - ey * (cx - ax)
            if sc >= 0:
                if sp < 0:
                    f = sp / (sp - sc)
                    out.append((px + (cx - px) * f, py + (cy - py) * f))
                out.append((cx, cy))
            elif sp >= 0:
                f = sp / (sp - sc)
                out.append((px + (cx - px) * f, py + (cy - py) * f))
            px, py, sp = cx, cy, sc
    if not out:
        return np.empty((0, 2))
    return np.array(out)


def signed_distance_to_polygon(point, poly):
    """Signed distance from a 2-D point to the boundary of a convex polygon.

    Parameters
    ----------
    point : array-like of shape (2,)
        The query point.
    poly : array-like of shape (k, 2)
        Convex polygon, counter-clockwise. Degenerate polygons (fewer than three vertices or
        zero area) have no interior.

    Returns
    -------
    float
        Positive inside (distance to the nearest edge), negative outside (minus the distance
        to the polygon); ``-inf`` for an empty polygon.

    Examples
    --------
    >>> from skcontact._geometry import signed_distance_to_polygon
    >>> sq = [[0, 0], [1, 0], [1, 1], [0, 1]]
    >>> signed_distance_to_polygon([0.5, 0.25], sq), signed_distance_to_polygon([2, 0.5], sq)
    (0.25, -1.0)
    """
    q = np.asarray(point, dtype=np.float64)
    p = np.asarray(poly, dtype=np.float64).reshape(-1, 2)
    if p.shape[0] == 0:
        return -np.inf
    if p.shape[0] == 1:
        return -float(np.linalg.norm(q - p[0]))
    # Distance to the boundary segments.
    a = p
    b = np.roll(p, -1, axis=0)
    if p.shape[0] == 2:
        a, b = p[:1], p[1:]
    ab = b - a
    t = np.clip(
        np.einsum("ij,ij->i", q - a, ab) / np.maximum(np.einsum("ij,ij->i", ab, ab), _EPS), 0, 1
    )
    dist = float(np.min(np.linalg.norm(a + t[:, None] * ab - q, axis=1)))
    if p.shape[0] < 3 or abs(polygon_area(p)) < _EPS:
        return -dist
    cross = ab[:, 0] * (q[1] - a[:, 1]) - ab[:, 1] * (q[0] - a[:, 0])
    inside = np.all(cross > 0)
    return dist if inside else -dist


def _circle_polygon(cx, cy, r, k=CIRCLE_VERTICES):
    ang = 2 * np.pi * np.arange(k) / k
    return np.column_stack([cx + r * np.cos(ang), cy + r * np.sin(ang)])


def _rectangle(x0, x1, y0, y1):
    return np.array([[x0, y0], [x1, y0], [x1, y1], [x0, y1]], dtype=np.float64)
