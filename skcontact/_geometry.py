"""Exact block geometry, sampled point-cloud models, cloud noise and cloud checks.

Layer 0 of the package: shared by the dataset generators (:mod:`skcontact.datasets`), the
placement search (:mod:`skcontact.placement`) and the point-cloud extractor
(:mod:`skcontact.extraction`), and importing nothing else of skcontact, so that none of them
has to reach into another's private modules (and ``import skcontact`` loads no simulator).

Every block used by the dataset generators is a union of *vertical convex prisms*
(:class:`Part`): a convex polygon in the horizontal plane extruded between two heights. This
covers boxes, L-shaped (stepped) blocks, arches, upright cylinders (a circle, kept exactly for
sampling and mass and as a 64-gon for polygon clipping) and triangular prisms standing on a
triangular face, and it keeps the physics exact and cheap: volumes, centres of mass, the
footprint a block stands on and the top faces it offers are polygons.

The point-cloud models are sampled on regular grids over every face with outward normals;
faces shared between two parts of one block (e.g. the legs and the bar of an arch) are removed,
so the cloud is the block's outer surface only.
"""

from __future__ import annotations

import warnings

import numpy as np

__all__ = [
    "Block",
    "Part",
    "add_noise",
    "arch",
    "box",
    "check_cloud",
    "clip_convex_polygons",
    "convex_hull_2d",
    "cylinder",
    "l_block",
    "polygon_area",
    "sample_capsule",
    "sample_sphere",
    "signed_distance_to_polygon",
    "stability_margin",
    "support_polygon",
    "triangular_prism",
]

#: Number of vertices of the polygon that stands in for a circle in polygon operations. The
#: 64-gon is inscribed, so its radius error is at most ``r * (1 - cos(pi / 64)) ~ 0.0012 r``
#: (0.04 mm for a 3 cm cylinder).
CIRCLE_VERTICES = 64

_EPS = 1e-12

#: Relative tolerance on the length of a normal before it counts as non-unit (and is
#: renormalised with a warning).
_UNIT_TOL = 1e-6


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


# --------------------------------------------------------------------------- blocks
class Part:
    """A vertical convex prism: a convex polygon extruded from ``z0`` to ``z1``.

    Parameters
    ----------
    polygon : array-like of shape (k, 2)
        Convex polygon (any orientation; stored counter-clockwise). Ignored when ``circle``
        is given.
    z0, z1 : float
        Bottom and top heights, ``z0 < z1``.
    circle : tuple of (cx, cy, r), default=None
        Make the part an exact upright cylinder; ``polygon`` is then the inscribed 64-gon used
        only for clipping.

    Attributes
    ----------
    polygon : ndarray of shape (k, 2)
        Counter-clockwise vertices.
    z0, z1 : float
        Heights.
    circle : tuple or None
        ``(cx, cy, r)`` for a cylinder.
    """

    def __init__(self, polygon, z0, z1, circle=None):
        if not z1 > z0:
            raise ValueError(f"Part needs z1 > z0, got z0={z0}, z1={z1}.")
        self.z0 = float(z0)
        self.z1 = float(z1)
        if circle is not None:
            cx, cy, r = (float(v) for v in circle)
            if not r > 0:
                raise ValueError(f"circle radius must be positive, got {r}.")
            self.circle = (cx, cy, r)
            self.polygon = _circle_polygon(cx, cy, r)
        else:
            self.circle = None
            poly = np.asarray(polygon, dtype=np.float64).reshape(-1, 2)
            if poly.shape[0] < 3 or abs(polygon_area(poly)) < _EPS:
                raise ValueError("Part polygon needs at least three non-collinear vertices.")
            if polygon_area(poly) < 0:
                poly = poly[::-1]
            self.polygon = poly

    @property
    def area(self):
        """Exact cross-section area (``pi r^2`` for a cylinder)."""
        if self.circle is not None:
            return np.pi * self.circle[2] ** 2
        return polygon_area(self.polygon)

    @property
    def volume(self):
        """Exact volume."""
        return self.area * (self.z1 - self.z0)

    @property
    def centroid(self):
        """Exact centroid, shape (3,)."""
        if self.circle is not None:
            xy = np.array(self.circle[:2])
        else:
            xy = _polygon_centroid(self.polygon)
        return np.array([xy[0], xy[1], 0.5 * (self.z0 + self.z1)])

    def contains(self, pts):
        """Whether points lie strictly inside the part (``(n, 3)`` -> ``(n,)`` bool)."""
        pts = np.asarray(pts, dtype=np.float64).reshape(-1, 3)
        inside = (pts[:, 2] > self.z0) & (pts[:, 2] < self.z1)
        if self.circle is not None:
            cx, cy, r = self.circle
            return inside & ((pts[:, 0] - cx) ** 2 + (pts[:, 1] - cy) ** 2 < r * r)
        a = self.polygon
        b = np.roll(a, -1, axis=0)
        ab = b - a
        cross = ab[None, :, 0] * (pts[:, None, 1] - a[None, :, 1]) - ab[None, :, 1] * (
            pts[:, None, 0] - a[None, :, 0]
        )
        return inside & np.all(cross > 0, axis=1)

    def transformed(self, yaw, translation):
        """Return the part rotated by ``yaw`` about the vertical and then translated."""
        c, s = np.cos(yaw), np.sin(yaw)
        rot = np.array([[c, -s], [s, c]])
        t = np.asarray(translation, dtype=np.float64)
        if self.circle is not None:
            cx, cy, r = self.circle
            centre = rot @ np.array([cx, cy]) + t[:2]
            return Part(None, self.z0 + t[2], self.z1 + t[2], circle=(centre[0], centre[1], r))
        return Part(self.polygon @ rot.T + t[:2], self.z0 + t[2], self.z1 + t[2])

    def sample_surface(self, spacing):
        """Grid samples of the part's surface with outward normals, ``(n, 6)``."""
        h = self.z1 - self.z0
        nh = max(1, round(h / spacing))
        zs = self.z0 + (np.arange(nh) + 0.5) * h / nh
        pts = []
        if self.circle is not None:
            cx, cy, r = self.circle
            nc = max(8, round(2 * np.pi * r / spacing))
            ang = (np.arange(nc) + 0.5) * 2 * np.pi / nc
            ca, sa = np.cos(ang), np.sin(ang)
            side = np.column_stack(
                [
                    np.tile(cx + r * ca, nh),
                    np.tile(cy + r * sa, nh),
                    np.repeat(zs, nc),
                    np.tile(ca, nh),
                    np.tile(sa, nh),
                    np.zeros(nc * nh),
                ]
            )
            pts.append(side)
            cap_xy = _disc_grid(cx, cy, r, spacing)
        else:
            poly = self.polygon
            for i in range(len(poly)):
                a, b = poly[i], poly[(i + 1) % len(poly)]
                length = float(np.linalg.norm(b - a))
                ne = max(1, round(length / spacing))
                ts = (np.arange(ne) + 0.5) / ne
                xy = a + ts[:, None] * (b - a)
                normal = np.array([b[1] - a[1], -(b[0] - a[0])]) / length
                side = np.column_stack(
                    [
                        np.tile(xy, (nh, 1)),
                        np.repeat(zs, ne),
                        np.tile(np.r_[normal, 0.0], (ne * nh, 1)),
                    ]
                )
                pts.append(side)
            cap_xy = _polygon_grid(poly, spacing)
        n_cap = cap_xy.shape[0]
        for z, nz in ((self.z1, 1.0), (self.z0, -1.0)):
            pts.append(
                np.column_stack(
                    [cap_xy, np.full(n_cap, z), np.zeros((n_cap, 2)), np.full(n_cap, nz)]
                )
            )
        return np.concatenate(pts)


def _disc_grid(cx, cy, r, spacing):
    """Cap samples of a disc: concentric rings of roughly ``spacing`` pitch."""
    n_rings = max(1, round(r / spacing))
    out = [np.array([[cx, cy]])]
    for k in range(1, n_rings + 1):
        rk = r * k / (n_rings + 0.5)
        nk = max(6, round(2 * np.pi * rk / spacing))
        ang = (np.arange(nk) + 0.5 * (k % 2)) * 2 * np.pi / nk
        out.append(np.column_stack([cx + rk * np.cos(ang), cy + rk * np.sin(ang)]))
    return np.concatenate(out)


def _polygon_grid(poly, spacing):
    """Cap samples of a convex polygon: a grid aligned with its first edge, clipped to it."""
    a, b = poly[0], poly[1]
    u = (b - a) / np.linalg.norm(b - a)
    v = np.array([-u[1], u[0]])
    local = np.column_stack([(poly - a) @ u, (poly - a) @ v])
    lo, hi = local.min(axis=0), local.max(axis=0)
    ext = hi - lo
    nx = max(1, round(ext[0] / spacing))
    ny = max(1, round(ext[1] / spacing))
    gx = lo[0] + (np.arange(nx) + 0.5) * ext[0] / nx
    gy = lo[1] + (np.arange(ny) + 0.5) * ext[1] / ny
    g = np.array(np.meshgrid(gx, gy, indexing="ij")).reshape(2, -1).T
    la, lb = local, np.roll(local, -1, axis=0)
    e = lb - la
    cross = e[None, :, 0] * (g[:, None, 1] - la[None, :, 1]) - e[None, :, 1] * (
        g[:, None, 0] - la[None, :, 0]
    )
    g = g[np.all(cross >= -1e-12, axis=1)]
    if g.shape[0] == 0:
        g = _polygon_centroid(local)[None, :]
    return a + g[:, :1] * u + g[:, 1:] * v


class Block:
    """A rigid block: a union of :class:`Part` objects of uniform density.

    Parameters
    ----------
    parts : list of Part
        The vertical convex prisms making up the block (they may touch but should not
        overlap).
    name : str, default="block"
        Shape name (``"box"``, ``"L"``, ``"arch"``, ``"cylinder"``, ``"prism"``, ...).

    Attributes
    ----------
    parts : list of Part
        The parts.
    name : str
        The shape name.

    Examples
    --------
    >>> from skcontact._geometry import box
    >>> b = box(0.04, 0.03, 0.02)
    >>> round(b.volume * 1e6, 3), b.center_of_mass().round(4).tolist()
    (24.0, [0.0, 0.0, 0.01])
    """

    def __init__(self, parts, name="block"):
        self.parts = list(parts)
        if not self.parts:
            raise ValueError("A block needs at least one part.")
        self.name = str(name)

    def __repr__(self):
        return f"Block({self.name!r}, {len(self.parts)} parts)"

    @property
    def volume(self):
        """Exact volume."""
        return float(sum(p.volume for p in self.parts))

    def center_of_mass(self):
        """Exact centre of mass (uniform density), shape (3,)."""
        vols = np.array([p.volume for p in self.parts])
        cents = np.array([p.centroid for p in self.parts])
        return vols @ cents / vols.sum()

    @property
    def z_min(self):
        """Lowest height of the block."""
        return min(p.z0 for p in self.parts)

    @property
    def z_max(self):
        """Highest height of the block."""
        return max(p.z1 for p in self.parts)

    def transformed(self, yaw=0.0, translation=(0.0, 0.0, 0.0)):
        """Return the block rotated by ``yaw`` (about the vertical) and translated.

        Parameters
        ----------
        yaw : float, default=0.0
            Rotation about the vertical axis through the local origin, in radians.
        translation : array-like of shape (3,), default=(0, 0, 0)
            Translation applied after the rotation.

        Returns
        -------
        Block
            The moved block.
        """
        return Block([p.transformed(yaw, translation) for p in self.parts], self.name)

    def bottom_faces(self, tol=1e-9):
        """Convex polygons of the faces the block stands on (parts whose bottom is lowest)."""
        z = self.z_min
        return [p.polygon for p in self.parts if abs(p.z0 - z) <= tol]

    def top_faces(self, tol=1e-9):
        """Convex polygons of the block's highest horizontal faces."""
        z = self.z_max
        return [p.polygon for p in self.parts if abs(p.z1 - z) <= tol]

    def contains(self, pts):
        """Whether points lie strictly inside the block (``(n, 3)`` -> ``(n,)`` bool)."""
        pts = np.asarray(pts, dtype=np.float64).reshape(-1, 3)
        out = np.zeros(pts.shape[0], dtype=bool)
        for p in self.parts:
            out |= p.contains(pts)
        return out

    def sample_surface(self, spacing=0.005):
        """Sample the outer surface on regular grids, with outward unit normals.

        Faces (or pieces of faces) shared between two parts are removed: a sample is kept
        only if a step of 0.1 mm along its normal leaves the block.

        Parameters
        ----------
        spacing : float, default=0.005
            Grid pitch in metres.

        Returns
        -------
        ndarray of shape (n, 6)
            Positions (metres) and outward unit normals.
        """
        if not spacing > 0:
            raise ValueError(f"spacing must be positive, got {spacing}.")
        pts = np.concatenate([p.sample_surface(spacing) for p in self.parts])
        step = 1e-4
        probe = pts[:, :3] + step * pts[:, 3:]
        return pts[~self.contains(probe)]


# --------------------------------------------------------------------------- factories
def box(lx, ly, lz):
    """A box centred on the vertical axis, standing on ``z = 0``.

    Parameters
    ----------
    lx, ly, lz : float
        Edge lengths in metres.

    Returns
    -------
    Block
        The box (name ``"box"``).
    """
    return Block([Part(_rectangle(-lx / 2, lx / 2, -ly / 2, ly / 2), 0.0, lz)], "box")


def l_block(lx, ly, foot_height, column_width, column_height):
    """A stepped (side-view L) block: a tall column and a low foot, standing on ``z = 0``.

    The column spans ``x in [-lx/2, -lx/2 + column_width]`` up to ``column_height``; the foot
    fills the rest of the length up to ``foot_height``. The bottom is one flat rectangle but
    the centre of mass is shifted towards the column.

    Parameters
    ----------
    lx, ly : float
        Length and depth of the block.
    foot_height : float
        Height of the low part.
    column_width, column_height : float
        Width (along x) and height of the tall part.

    Returns
    -------
    Block
        The block (name ``"L"``).
    """
    x0 = -lx / 2
    xc = x0 + column_width
    return Block(
        [
            Part(_rectangle(x0, xc, -ly / 2, ly / 2), 0.0, column_height),
            Part(_rectangle(xc, lx / 2, -ly / 2, ly / 2), 0.0, foot_height),
        ],
        "L",
    )


def arch(lx, ly, lz, leg_width, bar_thickness):
    """An arch (bridge) block: two legs and a bar over them, standing on ``z = 0``.

    Parameters
    ----------
    lx, ly, lz : float
        Overall length (along x), depth and height.
    leg_width : float
        Width of each leg along x (the opening is ``lx - 2 * leg_width``).
    bar_thickness : float
        Thickness of the top bar.

    Returns
    -------
    Block
        The arch (name ``"arch"``).
    """
    if not 2 * leg_width < lx:
        raise ValueError("arch legs must leave an opening: 2 * leg_width < lx.")
    hl = lz - bar_thickness
    return Block(
        [
            Part(_rectangle(-lx / 2, -lx / 2 + leg_width, -ly / 2, ly / 2), 0.0, hl),
            Part(_rectangle(lx / 2 - leg_width, lx / 2, -ly / 2, ly / 2), 0.0, hl),
            Part(_rectangle(-lx / 2, lx / 2, -ly / 2, ly / 2), hl, lz),
        ],
        "arch",
    )


def cylinder(radius, height):
    """An upright cylinder standing on ``z = 0``.

    Parameters
    ----------
    radius, height : float
        Dimensions in metres.

    Returns
    -------
    Block
        The cylinder (name ``"cylinder"``).
    """
    return Block([Part(None, 0.0, height, circle=(0.0, 0.0, radius))], "cylinder")


def triangular_prism(side, height, apex_angle=np.pi / 3):
    """A prism with an isosceles triangular cross-section standing on a triangular face.

    The triangle's centroid is on the vertical axis.

    Parameters
    ----------
    side : float
        Length of the two equal sides.
    height : float
        Extrusion height.
    apex_angle : float, default=pi/3
        Angle between the equal sides (pi/3 gives an equilateral triangle).

    Returns
    -------
    Block
        The prism (name ``"prism"``).
    """
    half = side * np.sin(apex_angle / 2)
    depth = side * np.cos(apex_angle / 2)
    tri = np.array([[0.0, depth], [-half, 0.0], [half, 0.0]])
    tri -= tri.mean(axis=0)
    return Block([Part(tri, 0.0, height)], "prism")


# --------------------------------------------------------------------------- other clouds
def sample_sphere(center, radius, spacing):
    """Evenly spread samples (Fibonacci lattice) of a sphere with outward normals.

    Parameters
    ----------
    center : array-like of shape (3,)
        Sphere centre.
    radius : float
        Radius.
    spacing : float
        Approximate distance between neighbouring samples.

    Returns
    -------
    ndarray of shape (n, 6)
        Positions and unit normals.
    """
    n = max(12, round(4 * np.pi * radius**2 / spacing**2))
    k = np.arange(n) + 0.5
    phi = np.arccos(1 - 2 * k / n)
    theta = np.pi * (1 + 5**0.5) * k
    nrm = np.column_stack([np.cos(theta) * np.sin(phi), np.sin(theta) * np.sin(phi), np.cos(phi)])
    return np.column_stack([np.asarray(center) + radius * nrm, nrm])


def sample_capsule(p0, p1, radius, spacing):
    """Samples of a capsule (cylinder with hemispherical ends) with outward normals.

    Parameters
    ----------
    p0, p1 : array-like of shape (3,)
        End points of the axis segment.
    radius : float
        Radius.
    spacing : float
        Approximate distance between neighbouring samples.

    Returns
    -------
    ndarray of shape (n, 6)
        Positions and unit normals.
    """
    p0 = np.asarray(p0, dtype=np.float64)
    p1 = np.asarray(p1, dtype=np.float64)
    axis = p1 - p0
    length = float(np.linalg.norm(axis))
    axis = axis / length
    helper = np.array([1.0, 0, 0]) if abs(axis[0]) < 0.9 else np.array([0, 1.0, 0])
    e1 = np.cross(axis, helper)
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(axis, e1)
    nc = max(8, round(2 * np.pi * radius / spacing))
    nl = max(1, round(length / spacing))
    ang = (np.arange(nc) + 0.5) * 2 * np.pi / nc
    ts = (np.arange(nl) + 0.5) / nl * length
    nrm = np.cos(ang)[:, None] * e1 + np.sin(ang)[:, None] * e2
    side_n = np.tile(nrm, (nl, 1))
    side_p = p0 + np.repeat(ts, nc)[:, None] * axis + radius * side_n
    caps = []
    for end, sign in ((p0, -1.0), (p1, 1.0)):
        s = sample_sphere(end, radius, spacing)
        keep = sign * (s[:, 3:] @ axis) > 0
        caps.append(s[keep])
    return np.concatenate([np.column_stack([side_p, side_n]), *caps])


# --------------------------------------------------------------------------- support
def support_polygon(top, supports, tol=1e-7):
    """Support polygon of a block resting on other blocks.

    The block ``top`` rests with its lowest faces on the highest faces of ``supports``; only
    supports whose top is at the height of ``top``'s bottom (within ``tol``) touch it. The
    contact region is the union of the pairwise intersections of ``top``'s bottom faces with
    those top faces, computed exactly by polygon clipping, and the support polygon is its
    convex hull (with enough friction and rigid bodies, the block is supported iff the
    vertical line through its centre of mass meets this hull).

    Parameters
    ----------
    top : Block
        The resting block, in world coordinates.
    supports : list of Block
        The blocks below it, in world coordinates.
    tol : float, default=1e-7
        Height tolerance (metres) for deciding which faces touch.

    Returns
    -------
    hull : ndarray of shape (k, 2)
        Convex hull of the contact region, counter-clockwise (fewer than three vertices when
        the contact is empty, a point or a line).
    area : float
        Area of the contact region itself (not of the hull).
    """
    z = top.z_min
    bottoms = top.bottom_faces()
    verts = []
    area = 0.0
    for s in supports:
        for part in s.parts:
            if abs(part.z1 - z) > tol:
                continue
            for b in bottoms:
                inter = clip_convex_polygons(b, part.polygon)
                if inter.shape[0]:
                    a = polygon_area(inter)
                    if a > _EPS:
                        area += a
                        verts.append(inter)
    if not verts:
        return np.empty((0, 2)), 0.0
    return convex_hull_2d(np.concatenate(verts)), float(area)


def stability_margin(top, supports):
    """Signed distance of a resting block's centre of mass to its support polygon's edge.

    Parameters
    ----------
    top : Block
        The resting block, in world coordinates (its bottom at the supports' top height).
    supports : list of Block
        The blocks below it.

    Returns
    -------
    float
        Positive (metres) when the centre of mass projects strictly inside the support
        polygon, i.e. the placement is statically stable; negative when it projects outside;
        ``-inf`` when the block touches no support face.

    Examples
    --------
    >>> from skcontact._geometry import box, stability_margin
    >>> base = box(0.04, 0.04, 0.03)
    >>> top = box(0.04, 0.04, 0.02).transformed(0.0, (0.01, 0.0, 0.03))
    >>> round(stability_margin(top, [base]), 4)
    0.01
    """
    hull, _ = support_polygon(top, supports)
    if hull.shape[0] == 0:
        return -np.inf
    return signed_distance_to_polygon(top.center_of_mass()[:2], hull)


# --------------------------------------------------------------------------- clouds
def _unit_rows(v):
    """Rows of ``v`` scaled to unit length without overflow or underflow.

    Returns the unit rows and a mask of the rows without a direction (all zero or not
    finite), which come back unchanged. Rows whose plain norm is finite and non-zero are
    divided by it exactly as a plain ``v / norm(v)`` would; the others (components beyond
    ~1e154 or below ~1e-154) are first scaled by their largest component.
    """
    v = np.asarray(v, dtype=np.float64)
    with np.errstate(over="ignore", under="ignore"):
        norms = np.linalg.norm(v, axis=1, keepdims=True)
    finite = np.isfinite(v).all(axis=1)
    peak = np.max(np.abs(np.where(finite[:, None], v, 0.0)), axis=1, keepdims=True)
    none = ~finite | (peak[:, 0] == 0)
    plain = np.isfinite(norms[:, 0]) & (norms[:, 0] > 0)
    out = v / np.where(plain[:, None], norms, 1.0)
    redo = ~plain & ~none
    if np.any(redo):
        scaled = v[redo] / peak[redo]
        out[redo] = scaled / np.linalg.norm(scaled, axis=1, keepdims=True)
    out[none] = v[none]
    return out, none


def _row_norms(v):
    """Euclidean row norms of ``v``, overflow- and underflow-safe (inf only if not finite)."""
    v = np.asarray(v, dtype=np.float64)
    with np.errstate(over="ignore", under="ignore"):
        norms = np.linalg.norm(v, axis=1)
    redo = ~(np.isfinite(norms) & (norms > 0)) & np.isfinite(v).all(axis=1)
    if np.any(redo):
        peak = np.max(np.abs(v[redo]), axis=1)
        safe = np.where(peak > 0, peak, 1.0)
        norms[redo] = peak * np.linalg.norm(v[redo] / safe[:, None], axis=1)
    return norms


def _check_unit_directions(u, what, *, sample=None):
    """Raise on zero directions, warn on non-unit ones (checks only, returns nothing)."""
    norms = _row_norms(u)
    where = "" if sample is None else f"sample {sample}: "
    zero = norms == 0
    if np.any(zero):
        raise ValueError(
            f"{where}{what} {int(np.flatnonzero(zero)[0])} has a zero normal vector; normals must "
            "be unit vectors."
        )
    if np.any(np.abs(norms - 1.0) > _UNIT_TOL):
        row = int(np.flatnonzero(np.abs(norms - 1.0) > _UNIT_TOL)[0])
        warnings.warn(
            f"{where}{what} {row} has a normal of length {norms[row]:.6g}; normals are "
            "renormalised to unit length.",
            UserWarning,
            stacklevel=3,
        )


def _unit(u):
    """Rows of ``u`` scaled to unit length, overflow-safe (zero rows stay zero)."""
    return _unit_rows(u)[0]


def add_noise(cloud, noise, normal_noise, rng):
    """Perturb a point cloud's positions and normals with Gaussian noise.

    Parameters
    ----------
    cloud : ndarray of shape (n_points, 6)
        Positions (metres) and unit normals.
    noise : float
        Standard deviation (metres) of the noise added to each position coordinate; 0 for none.
    normal_noise : float
        Standard deviation of the noise added to each normal coordinate before the normal is
        renormalised; 0 for none.
    rng : numpy.random.Generator
        Source of the noise.

    Returns
    -------
    ndarray of shape (n_points, 6)
        A perturbed copy of ``cloud``.

    Examples
    --------
    >>> import numpy as np
    >>> from skcontact._geometry import add_noise, box
    >>> cloud = box(0.04, 0.04, 0.02).sample_surface(0.01)
    >>> noisy = add_noise(cloud, 0.001, 0.05, np.random.default_rng(0))
    >>> noisy.shape == cloud.shape, bool(np.allclose(np.linalg.norm(noisy[:, 3:], axis=1), 1))
    (True, True)
    """
    out = cloud.copy()
    if noise > 0:
        out[:, :3] += rng.normal(scale=noise, size=(cloud.shape[0], 3))
    if normal_noise > 0:
        n = out[:, 3:] + rng.normal(scale=normal_noise, size=(cloud.shape[0], 3))
        out[:, 3:] = n / np.linalg.norm(n, axis=1, keepdims=True)
    return out


def check_cloud(arr, i, what):
    """Validate a point cloud of positions and normals and return it with unit normals.

    Parameters
    ----------
    arr : array-like of shape (n_points, 6)
        Positions and normals; an empty 1-D array stands for an empty cloud.
    i : int
        Index of the scene (or sample) the cloud belongs to, named in error messages.
    what : str
        Which cloud this is (``"primary"``, ``"block"``, ...), named in error messages.

    Returns
    -------
    ndarray of shape (n_points, 6)
        A float64 copy whose normals have unit length (non-unit normals are renormalised
        with a ``UserWarning``).

    Raises
    ------
    ValueError
        If the shape is not ``(n_points, 6)``, a value is NaN or infinite, or a normal is zero.

    Examples
    --------
    >>> from skcontact._geometry import check_cloud
    >>> check_cloud([[0.0, 0.0, 0.0, 0.0, 0.0, 1.0]], 0, "primary").shape
    (1, 6)
    """
    arr = np.asarray(arr, dtype=np.float64)
    if arr.ndim == 1 and arr.size == 0:
        arr = arr.reshape(0, 6)
    if arr.ndim != 2 or arr.shape[1] != 6:
        raise ValueError(
            f"Scene {i}: the {what} cloud must have shape (n_points, 6) (position, normal), "
            f"got {arr.shape}. Estimate missing normals with estimate_normals."
        )
    if not np.all(np.isfinite(arr)):
        row = int(np.flatnonzero(~np.isfinite(arr).all(axis=1))[0])
        raise ValueError(f"Scene {i}: {what} point {row} contains NaN or infinite values.")
    if arr.shape[0]:
        _check_unit_directions(arr[:, 3:], f"{what} point", sample=i)
    return np.hstack([arr[:, :3], _unit(arr[:, 3:])])
