"""Vertical convex prisms, blocks built of them, the block constructors and static support.

Part of the layer-0 :mod:`skcontact._geometry` package: :class:`Part` (a convex polygon
extruded between two heights), :class:`Block` (a union of parts with an outer-surface
point-cloud model), the shape constructors (:func:`box`, :func:`l_block`, :func:`arch`,
:func:`cylinder`, :func:`triangular_prism`) and the support polygon / stability margin of a
block resting on others.
"""

from __future__ import annotations

import numpy as np

from ._polygons import (
    _EPS,
    _circle_polygon,
    _polygon_centroid,
    _rectangle,
    clip_convex_polygons,
    convex_hull_2d,
    polygon_area,
    signed_distance_to_polygon,
)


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
        """Exact centre of mass (uniform density).

        Returns
        -------
        com : ndarray of shape (3,)
            The volume-weighted mean of the parts' centroids.
        """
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
        """Convex polygons of the faces the block stands on (parts whose bottom is lowest).

        Parameters
        ----------
        tol : float, default=1e-9
            Height tolerance (metres) for a part's bottom to count as lowest.

        Returns
        -------
        faces : list of ndarray of shape (k, 2)
            Counter-clockwise polygons in the horizontal plane.
        """
        z = self.z_min
        return [p.polygon for p in self.parts if abs(p.z0 - z) <= tol]

    def top_faces(self, tol=1e-9):
        """Convex polygons of the block's highest horizontal faces.

        Parameters
        ----------
        tol : float, default=1e-9
            Height tolerance (metres) for a part's top to count as highest.

        Returns
        -------
        faces : list of ndarray of shape (k, 2)
            Counter-clockwise polygons in the horizontal plane.
        """
        z = self.z_max
        return [p.polygon for p in self.parts if abs(p.z1 - z) <= tol]

    def contains(self, pts):
        """Whether points lie strictly inside the block.

        Parameters
        ----------
        pts : array-like of shape (n, 3)
            Points in metres.

        Returns
        -------
        inside : ndarray of shape (n,) of bool
            True for points strictly inside any part.
        """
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

    Examples
    --------
    >>> from skcontact.placement import box
    >>> b = box(0.04, 0.04, 0.02)
    >>> round(b.volume * 1e6, 3), b.z_max
    (32.0, 0.02)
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

    Examples
    --------
    >>> from skcontact.placement import l_block
    >>> b = l_block(0.1, 0.04, 0.02, 0.03, 0.06)
    >>> b.z_max, bool(b.center_of_mass()[0] < 0)  # the column pulls the centre of mass
    (0.06, True)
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

    Examples
    --------
    >>> from skcontact.placement import arch
    >>> len(arch(0.1, 0.04, 0.05, 0.02, 0.01).bottom_faces())  # two legs
    2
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

    Examples
    --------
    >>> from skcontact.placement import cylinder
    >>> cylinder(0.02, 0.05).z_max
    0.05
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

    Examples
    --------
    >>> from skcontact.placement import triangular_prism
    >>> triangular_prism(0.05, 0.02).z_max
    0.02
    """
    half = side * np.sin(apex_angle / 2)
    depth = side * np.cos(apex_angle / 2)
    tri = np.array([[0.0, depth], [-half, 0.0], [half, 0.0]])
    tri -= tri.mean(axis=0)
    return Block([Part(tri, 0.0, height)], "prism")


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
