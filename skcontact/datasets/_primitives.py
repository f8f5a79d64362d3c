"""Convex object primitives of the simulated grasps and their exact distance queries.

The objects are boxes, cylinders, spheres and ellipsoids (codes :data:`BOX`, :data:`CYLINDER`,
:data:`SPHERE`, :data:`ELLIPSOID`). This module holds their compiled signed distance functions
(exact for boxes, cylinders and spheres; ellipsoids exactly outside, a first-order
approximation inside), surface normals and closest points, and the distance from a segment or
a rectangle to an object, found exactly by golden-section search because the signed distance
of a convex set is convex; plus the largest radius of each primitive about its centre of mass.
"""

from __future__ import annotations

import numba as nb
import numpy as np

BOX, CYLINDER, SPHERE, ELLIPSOID = 0, 1, 2, 3
OBJECT_TYPES = ("box", "cylinder", "sphere", "ellipsoid")

_GOLDEN = 0.6180339887498949


def max_radius(kind, params, center_of_mass=None):
    """Largest distance from the centre of mass to the surface of each primitive.

    Parameters
    ----------
    kind : ndarray of int of shape (n,)
        Primitive codes (0 box, 1 cylinder, 2 sphere, 3 ellipsoid).
    params : ndarray of shape (n, 3)
        Box half-extents; cylinder ``(radius, radius, half_height)``; sphere
        ``(radius, radius, radius)``; ellipsoid semi-axes.
    center_of_mass : ndarray of shape (n, 3), default=None
        Centre of mass in the object frame (default: the geometric centre).

    Returns
    -------
    ndarray of shape (n,)
        The maximum radii (exact for boxes, cylinders and spheres; for ellipsoids the maximum
        over a dense surface grid, exact when the centre of mass is the centre).
    """
    kind = np.asarray(kind)
    params = np.asarray(params, dtype=np.float64)
    n = len(kind)
    com = np.zeros((n, 3)) if center_of_mass is None else np.asarray(center_of_mass, float)
    c = np.abs(com)
    out = np.empty(n)
    box = kind == BOX
    out[box] = np.linalg.norm(params[box] + c[box], axis=1)
    cyl = kind == CYLINDER
    out[cyl] = np.hypot(params[cyl, 0] + np.hypot(c[cyl, 0], c[cyl, 1]), params[cyl, 2] + c[cyl, 2])
    sph = kind == SPHERE
    out[sph] = params[sph, 0] + np.linalg.norm(c[sph], axis=1)
    ell = np.flatnonzero(kind == ELLIPSOID)
    if ell.size:
        u, v = np.meshgrid(np.linspace(0, 2 * np.pi, 121), np.linspace(0, np.pi, 61))
        sphere = np.stack([np.cos(u) * np.sin(v), np.sin(u) * np.sin(v), np.cos(v)], -1)
        sphere = sphere.reshape(-1, 3)
        for i in ell:
            surf = sphere * params[i]
            r = np.linalg.norm(surf - com[i], axis=1).max()
            out[i] = max(r, np.max(params[i])) if not np.any(com[i]) else r
    return out


# ---------------------------------------------------------------------- primitives (compiled)
@nb.njit(cache=True)
def _ellipsoid_outside(y0, y1, y2, a0, a1, a2):
    """Closest point of the ellipsoid surface to an outside point (Newton, monotone)."""
    s0, s1, s2 = a0 * a0, a1 * a1, a2 * a2
    t = 0.0
    for _ in range(100):
        r0 = a0 * y0 / (t + s0)
        r1 = a1 * y1 / (t + s1)
        r2 = a2 * y2 / (t + s2)
        f = r0 * r0 + r1 * r1 + r2 * r2 - 1.0
        df = -2.0 * (r0 * r0 / (t + s0) + r1 * r1 / (t + s1) + r2 * r2 / (t + s2))
        if df >= 0.0:
            break
        dt = -f / df
        t += dt
        if dt <= 1e-15 * (t + s0 + s1 + s2):
            break
    return s0 * y0 / (t + s0), s1 * y1 / (t + s1), s2 * y2 / (t + s2)


@nb.njit(cache=True)
def sdf(kind, a, b, c, x, y, z):
    """Signed distance from (x, y, z) to a primitive centred at the origin (outside > 0)."""
    if kind == BOX:
        qx = abs(x) - a
        qy = abs(y) - b
        qz = abs(z) - c
        ox = max(qx, 0.0)
        oy = max(qy, 0.0)
        oz = max(qz, 0.0)
        return np.sqrt(ox * ox + oy * oy + oz * oz) + min(max(qx, max(qy, qz)), 0.0)
    if kind == CYLINDER:
        dr = np.sqrt(x * x + y * y) - a
        dz = abs(z) - c
        ox = max(dr, 0.0)
        oz = max(dz, 0.0)
        return np.sqrt(ox * ox + oz * oz) + min(max(dr, dz), 0.0)
    if kind == SPHERE:
        return np.sqrt(x * x + y * y + z * z) - a
    # ellipsoid
    k0 = np.sqrt((x / a) ** 2 + (y / b) ** 2 + (z / c) ** 2)
    if k0 >= 1.0:
        p0, p1, p2 = _ellipsoid_outside(x, y, z, a, b, c)
        return np.sqrt((x - p0) ** 2 + (y - p1) ** 2 + (z - p2) ** 2)
    k1 = np.sqrt((x / (a * a)) ** 2 + (y / (b * b)) ** 2 + (z / (c * c)) ** 2)
    if k1 == 0.0:
        return -min(a, min(b, c))
    return max(k0 * (k0 - 1.0) / k1, -min(a, min(b, c)))


@nb.njit(cache=True)
def _surface_normal(kind, a, b, c, x, y, z):
    """Outward unit normal at a surface point (gradient of the implicit function)."""
    if kind == BOX:
        qx = abs(x) - a
        qy = abs(y) - b
        qz = abs(z) - c
        if qx >= qy and qx >= qz:
            return np.sign(x) if x != 0 else 1.0, 0.0, 0.0
        if qy >= qz:
            return 0.0, np.sign(y) if y != 0 else 1.0, 0.0
        return 0.0, 0.0, np.sign(z) if z != 0 else 1.0
    if kind == CYLINDER:
        rho = np.sqrt(x * x + y * y)
        if abs(z) - c >= rho - a or rho == 0.0:
            return 0.0, 0.0, np.sign(z) if z != 0 else 1.0
        return x / rho, y / rho, 0.0
    if kind == SPHERE:
        r = np.sqrt(x * x + y * y + z * z)
        if r == 0.0:
            return 0.0, 0.0, 1.0
        return x / r, y / r, z / r
    gx = x / (a * a)
    gy = y / (b * b)
    gz = z / (c * c)
    g = np.sqrt(gx * gx + gy * gy + gz * gz)
    if g == 0.0:
        return 0.0, 0.0, 1.0
    return gx / g, gy / g, gz / g


@nb.njit(cache=True)
def closest_point(kind, a, b, c, x, y, z):
    """Closest surface point and outward unit normal there, for a query point.

    For a point outside the object the normal is the direction from the surface point to the
    query (the contact normal between the object and a body at the query point); for points
    on or inside the surface it is the surface's own normal.
    """
    if kind == BOX:
        px = min(max(x, -a), a)
        py = min(max(y, -b), b)
        pz = min(max(z, -c), c)
        if px == x and py == y and pz == z:  # inside: nearest face
            qx = a - abs(x)
            qy = b - abs(y)
            qz = c - abs(z)
            sx = 1.0 if x >= 0 else -1.0
            sy = 1.0 if y >= 0 else -1.0
            sz = 1.0 if z >= 0 else -1.0
            if qx <= qy and qx <= qz:
                return sx * a, y, z, sx, 0.0, 0.0
            if qy <= qz:
                return x, sy * b, z, 0.0, sy, 0.0
            return x, y, sz * c, 0.0, 0.0, sz
    elif kind == CYLINDER:
        rho = np.sqrt(x * x + y * y)
        pz = min(max(z, -c), c)
        if rho > a:
            px = x * a / rho
            py = y * a / rho
        elif abs(z) > c:
            px = x
            py = y
        else:  # inside
            sz = 1.0 if z >= 0 else -1.0
            if c - abs(z) <= a - rho or rho == 0.0:
                return x, y, sz * c, 0.0, 0.0, sz
            return x * a / rho, y * a / rho, z, x / rho, y / rho, 0.0
    elif kind == SPHERE:
        r = np.sqrt(x * x + y * y + z * z)
        if r == 0.0:
            return 0.0, 0.0, a, 0.0, 0.0, 1.0
        px = x * a / r
        py = y * a / r
        pz = z * a / r
        if r < a:
            return px, py, pz, x / r, y / r, z / r
    else:
        k0 = np.sqrt((x / a) ** 2 + (y / b) ** 2 + (z / c) ** 2)
        if k0 >= 1.0:
            px, py, pz = _ellipsoid_outside(x, y, z, a, b, c)
        elif k0 == 0.0:
            m = min(a, min(b, c))
            if m == a:
                return a, 0.0, 0.0, 1.0, 0.0, 0.0
            if m == b:
                return 0.0, b, 0.0, 0.0, 1.0, 0.0
            return 0.0, 0.0, c, 0.0, 0.0, 1.0
        else:  # inside: radial projection (approximate), with the surface normal there
            px = x / k0
            py = y / k0
            pz = z / k0
            nx, ny, nz = _surface_normal(kind, a, b, c, px, py, pz)
            return px, py, pz, nx, ny, nz
    dx = x - px
    dy = y - py
    dz = z - pz
    d = np.sqrt(dx * dx + dy * dy + dz * dz)
    if d > 1e-12:
        return px, py, pz, dx / d, dy / d, dz / d
    nx, ny, nz = _surface_normal(kind, a, b, c, px, py, pz)
    return px, py, pz, nx, ny, nz


@nb.njit(cache=True)
def _seg_sdf(kind, a, b, c, p, q, s):
    return sdf(
        kind, a, b, c, p[0] + s * (q[0] - p[0]), p[1] + s * (q[1] - p[1]), p[2] + s * (q[2] - p[2])
    )


@nb.njit(cache=True)
def segment_distance(kind, a, b, c, p, q):
    """Minimum signed distance over the segment p-q and its parameter (golden section)."""
    lo = 0.0
    hi = 1.0
    x1 = hi - _GOLDEN * (hi - lo)
    x2 = lo + _GOLDEN * (hi - lo)
    f1 = _seg_sdf(kind, a, b, c, p, q, x1)
    f2 = _seg_sdf(kind, a, b, c, p, q, x2)
    for _ in range(34):
        if f1 <= f2:
            hi = x2
            x2 = x1
            f2 = f1
            x1 = hi - _GOLDEN * (hi - lo)
            f1 = _seg_sdf(kind, a, b, c, p, q, x1)
        else:
            lo = x1
            x1 = x2
            f1 = f2
            x2 = lo + _GOLDEN * (hi - lo)
            f2 = _seg_sdf(kind, a, b, c, p, q, x2)
    s = 0.5 * (lo + hi)
    best = _seg_sdf(kind, a, b, c, p, q, s)
    e0 = _seg_sdf(kind, a, b, c, p, q, 0.0)
    e1 = _seg_sdf(kind, a, b, c, p, q, 1.0)
    if e0 < best:
        best = e0
        s = 0.0
    if e1 < best:
        best = e1
        s = 1.0
    return best, s


@nb.njit(cache=True)
def _plate_point(o, ex, ey, u, v):
    return (
        o[0] + u * ex[0] + v * ey[0],
        o[1] + u * ex[1] + v * ey[1],
        o[2] + u * ex[2] + v * ey[2],
    )


@nb.njit(cache=True)
def _plate_line(kind, a, b, c, o, ex, ey, u, vlo, vhi):
    """min over v in [vlo, vhi] of sdf at plate point (u, v)."""
    lo = vlo
    hi = vhi
    x1 = hi - _GOLDEN * (hi - lo)
    x2 = lo + _GOLDEN * (hi - lo)
    p = _plate_point(o, ex, ey, u, x1)
    f1 = sdf(kind, a, b, c, p[0], p[1], p[2])
    p = _plate_point(o, ex, ey, u, x2)
    f2 = sdf(kind, a, b, c, p[0], p[1], p[2])
    for _ in range(26):
        if f1 <= f2:
            hi = x2
            x2 = x1
            f2 = f1
            x1 = hi - _GOLDEN * (hi - lo)
            p = _plate_point(o, ex, ey, u, x1)
            f1 = sdf(kind, a, b, c, p[0], p[1], p[2])
        else:
            lo = x1
            x1 = x2
            f1 = f2
            x2 = lo + _GOLDEN * (hi - lo)
            p = _plate_point(o, ex, ey, u, x2)
            f2 = sdf(kind, a, b, c, p[0], p[1], p[2])
    v = 0.5 * (lo + hi)
    p = _plate_point(o, ex, ey, u, v)
    best = sdf(kind, a, b, c, p[0], p[1], p[2])
    for w in (vlo, vhi):
        p = _plate_point(o, ex, ey, u, w)
        f = sdf(kind, a, b, c, p[0], p[1], p[2])
        if f < best:
            best = f
            v = w
    return best, v


@nb.njit(cache=True)
def plate_distance(kind, a, b, c, o, ex, ey, ulo, uhi, vlo, vhi):
    """Minimum signed distance over a rectangle o + u ex + v ey and its (u, v) (nested golden)."""
    lo = ulo
    hi = uhi
    x1 = hi - _GOLDEN * (hi - lo)
    x2 = lo + _GOLDEN * (hi - lo)
    f1 = _plate_line(kind, a, b, c, o, ex, ey, x1, vlo, vhi)[0]
    f2 = _plate_line(kind, a, b, c, o, ex, ey, x2, vlo, vhi)[0]
    for _ in range(26):
        if f1 <= f2:
            hi = x2
            x2 = x1
            f2 = f1
            x1 = hi - _GOLDEN * (hi - lo)
            f1 = _plate_line(kind, a, b, c, o, ex, ey, x1, vlo, vhi)[0]
        else:
            lo = x1
            x1 = x2
            f1 = f2
            x2 = lo + _GOLDEN * (hi - lo)
            f2 = _plate_line(kind, a, b, c, o, ex, ey, x2, vlo, vhi)[0]
    u = 0.5 * (lo + hi)
    best, v = _plate_line(kind, a, b, c, o, ex, ey, u, vlo, vhi)
    for w in (ulo, uhi):
        f, vv = _plate_line(kind, a, b, c, o, ex, ey, w, vlo, vhi)
        if f < best:
            best = f
            u = w
            v = vv
    return best, u, v
