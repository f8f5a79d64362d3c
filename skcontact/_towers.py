"""Block towers: partial top-view clouds, dropping blocks, and the statics of whole towers.

The geometry is that of ``skcontact._geometry``: every block is a union of vertical
convex prisms (its ``Part``), so a block lowered straight down
comes to rest on horizontal faces, and every contact between two blocks is a horizontal convex
polygon (the intersection of a bottom face and a top face at the same height).

- :func:`top_surface_cloud` renders what a depth camera looking straight down sees of a scene:
  the highest horizontal face over each pixel, with sensor noise (no sides, no occluded faces).
- :func:`drop_block` lowers a block onto the exact geometry of other blocks.
- :func:`contact_polygons` and :func:`tower_is_stable` decide whether a whole tower stands:
  rigid blocks, sufficient friction, only compressive normal forces through the contact
  polygons; the tower stands iff these forces can balance every block's weight and the
  moments of the weights (a linear feasibility problem). For a tower in which every block rests
  on a single block this is the classical rule "the centre of mass of every sub-stack lies over
  the support polygon of its lowest block"; with several supports per block (an arch across two
  blocks) it accounts for the load sharing exactly.
"""

from __future__ import annotations

import numbers

import numpy as np
from sklearn.utils import check_random_state

from ._geometry import Block, clip_convex_polygons, polygon_area

__all__ = [
    "contact_polygons",
    "drop_block",
    "shrink_convex_polygon",
    "top_surface_cloud",
    "tower_is_stable",
]

_AREA_EPS = 1e-10  # m^2: 0.0001 mm^2, overlaps smaller than this carry no load
_HEIGHT_TOL = 1e-7  # m: faces closer than this in height touch


def _check_blocks(blocks, name):
    if isinstance(blocks, Block):
        blocks = [blocks]
    blocks = list(blocks)
    for i, b in enumerate(blocks):
        if not isinstance(b, Block):
            raise TypeError(f"{name}[{i}] must be a Block, got {type(b).__name__}.")
    return blocks


def _xy_inside(part, xy):
    """Whether 2-D points lie inside the part's cross-section (``(n, 2)`` -> ``(n,)``)."""
    if part.circle is not None:
        cx, cy, r = part.circle
        return (xy[:, 0] - cx) ** 2 + (xy[:, 1] - cy) ** 2 < r * r
    a = part.polygon
    b = np.roll(a, -1, axis=0)
    ab = b - a
    cross = ab[None, :, 0] * (xy[:, None, 1] - a[None, :, 1]) - ab[None, :, 1] * (
        xy[:, None, 0] - a[None, :, 0]
    )
    return np.all(cross > 0, axis=1)


def top_surface_cloud(blocks, *, spacing=0.005, noise=0.001, normal_noise=0.05, random_state=None):
    """Render the visible top surfaces of a scene as a depth camera looking down sees them.

    A regular grid of rays (pitch ``spacing``, at a random sub-pixel offset) is cast straight
    down onto the exact block geometry; each ray that hits a block returns the highest
    horizontal face over it. The result is the partial cloud the paper's robot gets from its
    Kinect for the block-tower task (Section 3.3.3): top faces only, no sides or backs, nothing
    under overhangs, perturbed by Gaussian sensor noise.

    Parameters
    ----------
    blocks : Block or list of Block
        The scene, in world coordinates (z up).
    spacing : float, default=0.005
        Pixel pitch on the horizontal plane, metres.
    noise : float, default=0.001
        Standard deviation of the Gaussian noise added to every coordinate of every point,
        metres.
    normal_noise : float, default=0.05
        Standard deviation of the Gaussian noise added to the (upward) normals before they are
        renormalised.
    random_state : int, RandomState instance or None, default=None
        Seed of the grid offset and the noise.

    Returns
    -------
    ndarray of shape (n_points, 6)
        Positions (metres) and unit normals of the visible top-surface points.

    Examples
    --------
    >>> from skcontact.placement import box, top_surface_cloud
    >>> cloud = top_surface_cloud([box(0.04, 0.04, 0.02)], noise=0.0, random_state=0)
    >>> cloud.shape, bool((cloud[:, 2] == 0.02).all())
    ((64, 6), True)
    """
    blocks = _check_blocks(blocks, "blocks")
    for value, what, zero_ok in (
        (spacing, "spacing", False),
        (noise, "noise", True),
        (normal_noise, "normal_noise", True),
    ):
        if isinstance(value, bool) or not isinstance(value, numbers.Real) or not np.isfinite(value):
            raise ValueError(f"{what} must be a finite number, got {value!r}.")
        if value < 0 or (value == 0 and not zero_ok):
            raise ValueError(f"{what} must be {'non-negative' if zero_ok else 'positive'}.")
    rng = check_random_state(random_state)
    parts = [p for b in blocks for p in b.parts]
    if not parts:
        return np.empty((0, 6))
    corners = np.concatenate([p.polygon for p in parts])
    lo, hi = corners.min(axis=0), corners.max(axis=0)
    start = lo - rng.uniform(0.0, spacing, size=2)
    n = np.floor((hi - start) / spacing).astype(int) + 1
    gx = start[0] + spacing * np.arange(n[0] + 1)
    gy = start[1] + spacing * np.arange(n[1] + 1)
    xy = np.array(np.meshgrid(gx, gy, indexing="ij")).reshape(2, -1).T
    z = np.full(xy.shape[0], -np.inf)
    for p in parts:
        hit = _xy_inside(p, xy) & (p.z1 > z)
        z[hit] = p.z1
    keep = np.isfinite(z)
    pts = np.column_stack([xy[keep], z[keep]])
    normals = np.tile([0.0, 0.0, 1.0], (pts.shape[0], 1))
    if noise > 0:
        pts = pts + rng.normal(scale=noise, size=pts.shape)
    if normal_noise > 0:
        normals = normals + rng.normal(scale=normal_noise, size=normals.shape)
        normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    return np.hstack([pts, normals])


def drop_block(block, supports):
    """Lower a block straight down onto other blocks until it rests on them.

    The block keeps its horizontal position and orientation. Coming from above, each of its
    parts must end up above every part of a support it overlaps horizontally (with positive
    overlap area), so the block stops at the first such face it meets.

    Parameters
    ----------
    block : Block
        The block, in world coordinates at any height.
    supports : list of Block
        The blocks below (fixed), in world coordinates.

    Returns
    -------
    Block or None
        The block moved vertically so that it rests on the supports, or None when nothing
        lies under it (it would fall past all supports).

    Examples
    --------
    >>> from skcontact.placement import box
    >>> from skcontact._towers import drop_block
    >>> base = box(0.04, 0.04, 0.03)
    >>> top = box(0.02, 0.02, 0.01).transformed(0.0, (0.01, 0.0, 0.5))
    >>> round(drop_block(top, [base]).z_min, 6)
    0.03
    """
    supports = _check_blocks(supports, "supports")
    best = -np.inf
    for p in block.parts:
        for s in supports:
            for q in s.parts:
                inter = clip_convex_polygons(p.polygon, q.polygon)
                if inter.shape[0] >= 3 and polygon_area(inter) > _AREA_EPS:
                    best = max(best, q.z1 - p.z0)
    if not np.isfinite(best):
        return None
    return block.transformed(0.0, (0.0, 0.0, best))


def contact_polygons(blocks, fixed=(), *, tol=_HEIGHT_TOL):
    """Contact polygons between resting blocks.

    A contact is the intersection (positive area) of a bottom face of a part of block ``i``
    with a top face of a part of another body ``j`` at the same height (within ``tol``).

    Parameters
    ----------
    blocks : list of Block
        The free blocks, in world coordinates.
    fixed : list of Block, default=()
        Fixed bodies (a board, the table), in world coordinates.
    tol : float, default=1e-7
        Height tolerance in metres.

    Returns
    -------
    list of (int, int, ndarray of shape (k, 2), float)
        ``(upper, lower, polygon, height)`` per contact: ``upper`` indexes ``blocks``,
        ``lower`` indexes ``blocks + fixed`` (so ``lower >= len(blocks)`` is a fixed body),
        ``polygon`` is counter-clockwise.
    """
    blocks = _check_blocks(blocks, "blocks")
    bodies = blocks + _check_blocks(fixed, "fixed")
    out = []
    for i, b in enumerate(blocks):
        for j, s in enumerate(bodies):
            if j == i:
                continue
            for p in b.parts:
                for q in s.parts:
                    if abs(p.z0 - q.z1) > tol:
                        continue
                    inter = clip_convex_polygons(p.polygon, q.polygon)
                    if inter.shape[0] >= 3 and polygon_area(inter) > _AREA_EPS:
                        out.append((i, j, inter, q.z1))
    return out


def shrink_convex_polygon(poly, distance):
    """Inner parallel polygon of a convex polygon: every edge moved inwards by ``distance``.

    Parameters
    ----------
    poly : array-like of shape (k, 2)
        Convex polygon, counter-clockwise.
    distance : float
        Inward offset in metres (0 returns the polygon).

    Returns
    -------
    ndarray of shape (m, 2)
        The shrunk polygon (counter-clockwise), ``(0, 2)`` when nothing is left.

    Examples
    --------
    >>> from skcontact._towers import shrink_convex_polygon
    >>> inner = shrink_convex_polygon([[0, 0], [4, 0], [4, 2], [0, 2]], 0.5)
    >>> sorted(map(tuple, inner.tolist()))
    [(0.5, 0.5), (0.5, 1.5), (3.5, 0.5), (3.5, 1.5)]
    """
    out = np.asarray(poly, dtype=np.float64).reshape(-1, 2)
    if distance <= 0 or out.shape[0] < 3:
        return out
    edges = [(out[i], out[(i + 1) % len(out)]) for i in range(len(out))]
    pts = [tuple(v) for v in out]
    for a, b in edges:
        e = b - a
        length = float(np.hypot(*e))
        if length == 0:
            continue
        inward = np.array([-e[1], e[0]]) / length  # left normal of a CCW edge
        a2 = a + distance * inward

        def side(p, a2=a2, e=e):
            return e[0] * (p[1] - a2[1]) - e[1] * (p[0] - a2[0])

        new = []
        for k in range(len(pts)):
            cur, prev = pts[k], pts[k - 1]
            sc, sp = side(cur), side(prev)
            if sc >= 0:
                if sp < 0:
                    f = sp / (sp - sc)
                    new.append((prev[0] + f * (cur[0] - prev[0]), prev[1] + f * (cur[1] - prev[1])))
                new.append(cur)
            elif sp >= 0:
                f = sp / (sp - sc)
                new.append((prev[0] + f * (cur[0] - prev[0]), prev[1] + f * (cur[1] - prev[1])))
        pts = new
        if not pts:
            return np.empty((0, 2))
    res = np.array(pts)
    if res.shape[0] < 3 or polygon_area(res) <= _AREA_EPS:
        return np.empty((0, 2))
    return res


def tower_is_stable(blocks, fixed=(), *, margin=0.0, return_details=False):
    """Whether a tower of resting rigid blocks stands (static equilibrium).

    Rigid blocks of uniform density, friction sufficient to prevent sliding, and only
    compressive (pushing) forces at the contacts. Every contact is a horizontal polygon
    (:func:`contact_polygons`), so its forces are vertical and their resultant can be placed
    anywhere in the polygon: it is represented by non-negative forces at the polygon's
    vertices. The tower stands iff such forces exist that balance, for every free block, its
    weight and the two horizontal moment components of its weight (3 linear equations per
    block); this is checked as a linear feasibility problem (:func:`scipy.optimize.linprog`).

    With ``margin > 0`` every contact polygon is first shrunk inwards by ``margin``
    (:func:`shrink_convex_polygon`), i.e. the centres of mass must lie at least about
    ``margin`` inside the support regions: a robustness allowance for real blocks.

    Parameters
    ----------
    blocks : list of Block
        The free blocks, in world coordinates, each resting on others or on ``fixed``.
    fixed : list of Block, default=()
        Fixed bodies (board, table).
    margin : float, default=0.0
        Inward shrink of every contact polygon, metres.
    return_details : bool, default=False
        Also return a dict with the contacts and the LP status.

    Returns
    -------
    stable : bool
        True iff the tower is in static equilibrium (an empty tower is stable).
    details : dict
        Only with ``return_details=True``: ``contacts`` (from :func:`contact_polygons`),
        ``unsupported`` (indices of blocks without any contact) and ``status`` (the LP's).

    Examples
    --------
    >>> from skcontact.placement import box, tower_is_stable
    >>> board = box(0.2, 0.2, 0.01).transformed(0.0, (0.0, 0.0, -0.01))
    >>> a = box(0.04, 0.04, 0.03)
    >>> tower_is_stable([a, box(0.04, 0.04, 0.02).transformed(0.0, (0.015, 0, 0.03))], [board])
    True
    >>> tower_is_stable([a, box(0.04, 0.04, 0.02).transformed(0.0, (0.025, 0, 0.03))], [board])
    False
    """
    from scipy.optimize import linprog

    blocks = _check_blocks(blocks, "blocks")
    fixed = _check_blocks(fixed, "fixed")
    margin = float(margin)
    if not np.isfinite(margin) or margin < 0:
        raise ValueError(f"margin must be a non-negative number, got {margin!r}.")
    contacts = contact_polygons(blocks, fixed)
    details = {"contacts": contacts, "unsupported": [], "status": None}
    n = len(blocks)
    if n == 0:
        return (True, details) if return_details else True
    shrunk = [(i, j, shrink_convex_polygon(poly, margin)) for i, j, poly, _ in contacts]
    shrunk = [(i, j, poly) for i, j, poly in shrunk if poly.shape[0] >= 3]
    supported = {i for i, _, _ in shrunk}
    details["unsupported"] = [i for i in range(n) if i not in supported]
    if details["unsupported"]:
        return (False, details) if return_details else False
    masses = np.array([b.volume for b in blocks])
    coms = np.array([b.center_of_mass()[:2] for b in blocks])
    # Condition the problem: masses relative to the total, lengths in units of the tower's
    # extent around its centre of mass.
    total = masses.sum()
    centre = masses @ coms / total
    scale = max(float(np.abs(coms - centre).max()), 1e-3)
    for _, _, poly in shrunk:
        scale = max(scale, float(np.abs(poly - centre).max()))
    cols = []
    for i, j, poly in shrunk:
        for v in (poly - centre) / scale:
            col = np.zeros(3 * n)
            col[3 * i : 3 * i + 3] = (1.0, v[0], v[1])
            if j < n:
                col[3 * j : 3 * j + 3] -= (1.0, v[0], v[1])
            cols.append(col)
    A = np.array(cols).T
    w = masses / total
    b = np.column_stack(
        [w, w * (coms[:, 0] - centre[0]) / scale, w * (coms[:, 1] - centre[1]) / scale]
    )
    res = linprog(np.zeros(A.shape[1]), A_eq=A, b_eq=b.ravel(), bounds=(0, None), method="highs")
    details["status"] = int(res.status)
    stable = bool(res.status == 0)
    return (stable, details) if return_details else stable
