"""Epsilon and volume grasp-quality metrics of the L1 grasp wrench space (as in GraspIt).

The metrics follow Ferrari and Canny (1992) as implemented by GraspIt (Miller and Allen, 1999):
every point contact with Coulomb friction is replaced by a linearised friction cone of
``n_edges`` unit-normal-component forces, each force ``f`` gives the object wrench
``(f, (p - c) x f / r_max)`` (torques divided by the object's maximum radius so that forces and
torques have comparable magnitudes), the grasp wrench space is the convex hull of the union of
all these wrenches (the L1 GWS: the total normal force is bounded by one), epsilon is the
radius of the largest origin-centred ball inside it and volume is its 6-D volume.
"""

from __future__ import annotations

import numbers
import warnings
from typing import NamedTuple

import numpy as np
from scipy.spatial import ConvexHull, QhullError

from .._contact_sets import check_contact_sets

__all__ = ["GraspQuality", "grasp_qualities", "grasp_quality", "grasp_wrenches"]

# Relative tolerances (see grasp_quality's Notes).
_RANK_RTOL = 1e-10
_INSIDE_RTOL = 1e-12
_TANGENT_RTOL = 1e-9  # smallest usable tangential length, relative to max_radius
_TANGENT_ANGLE = 1e-5  # smallest usable angle between a direction and the normal (radians)


class GraspQuality(NamedTuple):
    """Epsilon and volume quality of a grasp (fields are floats or arrays of floats).

    Parameters
    ----------
    epsilon : float or ndarray
        Distance from the origin to the nearest facet of the grasp wrench space when the
        origin lies strictly inside it (force closure), else ``0.0``.
    volume : float or ndarray
        6-D volume of the grasp wrench space (``0.0`` when it is degenerate).

    Examples
    --------
    >>> from skcontact.datasets import GraspQuality
    >>> q = GraspQuality(epsilon=0.1, volume=0.2)
    >>> q.epsilon >= 0.07 and q.volume >= 0.1
    True
    """

    epsilon: float
    volume: float


def _tangent_directions(points, inward, center_of_mass, max_radius):
    """First tangent direction of every contact, chosen equivariantly (see Notes above)."""
    n = points.shape[0]
    e1 = np.empty_like(points)
    tol = _TANGENT_RTOL * max_radius

    def project(v, u):
        # usable only when v is clearly not along the normal: the direction of a tiny
        # tangential remainder would be rounding noise
        t = v - np.dot(v, u) * u
        norm = np.linalg.norm(t)
        return (t / norm) if norm > max(tol, _TANGENT_ANGLE * np.linalg.norm(v)) else None

    for i in range(n):
        u = inward[i]
        t = project(points[i] - center_of_mass, u)
        if t is None:
            for j in range(n):
                if j != i:
                    t = project(points[j] - points[i], u)
                    if t is not None:
                        break
        if t is None:
            axis = np.zeros(3)
            axis[int(np.argmin(np.abs(u)))] = 1.0
            t = project(axis, u)
        e1[i] = t
    return e1


def _validate(points, normals, center_of_mass, max_radius, mu, n_edges):
    points = np.asarray(points, dtype=np.float64)
    normals = np.asarray(normals, dtype=np.float64)
    if points.ndim == 1 and points.size == 0:
        points = points.reshape(0, 3)
    if normals.ndim == 1 and normals.size == 0:
        normals = normals.reshape(0, 3)
    if points.ndim != 2 or points.shape[1] != 3:
        raise ValueError(f"points must have shape (n_contacts, 3), got {points.shape}.")
    if normals.shape != points.shape:
        raise ValueError(
            f"normals must have the same shape as points {points.shape}, got {normals.shape}."
        )
    if not (np.all(np.isfinite(points)) and np.all(np.isfinite(normals))):
        raise ValueError("points and normals must be finite.")
    com = np.asarray(center_of_mass, dtype=np.float64)
    if com.shape != (3,) or not np.all(np.isfinite(com)):
        raise ValueError(f"center_of_mass must be a finite 3-vector, got shape {com.shape}.")
    if not isinstance(max_radius, numbers.Real) or not np.isfinite(max_radius) or max_radius <= 0:
        raise ValueError(f"max_radius must be a positive finite number, got {max_radius!r}.")
    if not isinstance(mu, numbers.Real) or not np.isfinite(mu) or mu < 0:
        raise ValueError(f"mu must be a non-negative finite number, got {mu!r}.")
    if not isinstance(n_edges, numbers.Integral) or isinstance(n_edges, bool) or n_edges < 3:
        raise ValueError(f"n_edges must be an integer >= 3, got {n_edges!r}.")
    lengths = np.linalg.norm(normals, axis=1)
    if np.any(lengths == 0):
        i = int(np.flatnonzero(lengths == 0)[0])
        raise ValueError(f"Contact {i} has a zero-length normal.")
    if np.any(np.abs(lengths - 1.0) > 1e-6):
        warnings.warn(
            "Contact normals are not unit length; they were renormalised.",
            UserWarning,
            stacklevel=3,
        )
    normals = normals / lengths[:, None]
    return points, normals, com, float(max_radius), float(mu), int(n_edges)


def grasp_wrenches(points, normals, center_of_mass, max_radius, mu=1.0, n_edges=8):
    """Boundary wrenches of the linearised friction cones of a set of point contacts.

    Parameters
    ----------
    points : array-like of shape (n_contacts, 3)
        Contact positions on the object surface.
    normals : array-like of shape (n_contacts, 3)
        Outward unit surface normals of the object at the contacts (the applied force points
        along the inward normal, ``-normals``). Non-unit normals are renormalised with a
        warning.
    center_of_mass : array-like of shape (3,)
        Object centre of mass, the reference point of the torques.
    max_radius : float
        The object's maximum radius (largest distance of a surface point from the centre of
        mass); torques are divided by it.
    mu : float, default=1.0
        Coulomb friction coefficient. ``mu=0`` gives one (normal) wrench per contact.
    n_edges : int, default=8
        Number of edges of each linearised friction cone.

    Returns
    -------
    wrenches : ndarray of shape (n_contacts * n_edges, 6) or (n_contacts, 6)
        Force (3) and scaled torque (3) of every cone edge, contact after contact
        (``n_contacts`` rows when ``mu == 0``).

    Examples
    --------
    >>> from skcontact.datasets._grasp_quality import grasp_wrenches
    >>> grasp_wrenches([[1.0, 0, 0]], [[1.0, 0, 0]], [0, 0, 0], 1.0, mu=0.5, n_edges=4).shape
    (4, 6)
    """
    points, normals, com, max_radius, mu, n_edges = _validate(
        points, normals, center_of_mass, max_radius, mu, n_edges
    )
    return _wrenches(points, normals, com, max_radius, mu, n_edges)


def _wrenches(points, normals, com, max_radius, mu, n_edges):
    n = points.shape[0]
    if n == 0:
        return np.empty((0, 6))
    inward = -normals
    if mu == 0.0:
        forces = inward[:, None, :]
    else:
        e1 = _tangent_directions(points, inward, com, max_radius)
        e2 = np.cross(inward, e1)
        angles = 2.0 * np.pi * np.arange(n_edges) / n_edges
        cos, sin = np.cos(angles), np.sin(angles)
        forces = inward[:, None, :] + mu * (
            cos[None, :, None] * e1[:, None, :] + sin[None, :, None] * e2[:, None, :]
        )
    torques = np.cross((points - com)[:, None, :], forces) / max_radius
    return np.concatenate([forces, torques], axis=2).reshape(-1, 6)


def _hull_metrics(wrenches):
    """Epsilon and volume of conv(wrenches) in 6-D, 0 for degenerate hulls."""
    if wrenches.shape[0] < 7:
        return 0.0, 0.0
    scale = float(np.max(np.linalg.norm(wrenches, axis=1)))
    if scale == 0.0:
        return 0.0, 0.0
    sv = np.linalg.svd(wrenches - wrenches.mean(axis=0), compute_uv=False)
    if sv[-1] <= _RANK_RTOL * sv[0]:
        return 0.0, 0.0
    hull = None
    # "Q0" (no pre-merging) is several times faster in 6-D; it is accepted only when Qhull
    # reports no precision problem and every wrench lies inside every facet's halfspace,
    # otherwise scipy's default options (pre-merging) and then joggled input are used.
    for options in ("Q0 Qt", None, "QJ"):
        try:
            hull = ConvexHull(wrenches, qhull_options=options)
        except (QhullError, ValueError):
            hull = None
            continue
        if options != "Q0 Qt":
            break
        eq = hull.equations
        if np.all(wrenches @ eq[:, :-1].T + eq[:, -1] <= 1e-9 * scale) and hull.volume > 0:
            break
        hull = None
    if hull is None:
        return 0.0, 0.0
    distances = -hull.equations[:, -1]  # unit facet normals: distance of the origin inside
    depth = float(distances.min())
    epsilon = depth if depth > _INSIDE_RTOL * scale else 0.0
    return epsilon, float(hull.volume)


def grasp_quality(points, normals, center_of_mass, max_radius, mu=1.0, n_edges=8):
    """Epsilon and volume quality of a grasp, computed as GraspIt does (L1 wrench space).

    Each contact ``i`` at ``p_i`` with outward object normal ``n_i`` applies a force inside the
    linearised friction cone spanned by the ``n_edges`` edges

    ``f_ik = u_i + mu (cos t_k e1_i + sin t_k e2_i)``,  ``t_k = 2 pi k / n_edges``,

    where ``u_i = -n_i`` is the inward normal and ``(e1_i, e2_i)`` a tangent basis; the edges are
    not renormalised (their normal component is one). Each edge gives the wrench
    ``w_ik = (f_ik, (p_i - c) x f_ik / r_max)``. The grasp wrench space is the convex hull of
    all ``w_ik`` in 6-D (scipy's Qhull); epsilon is the distance from the origin to the nearest
    hull facet when the origin lies strictly inside the hull and ``0`` otherwise, volume is
    the hull's volume.

    Parameters
    ----------
    points : array-like of shape (n_contacts, 3)
        Contact positions on the object surface (any frame, the same as the other inputs).
    normals : array-like of shape (n_contacts, 3)
        Outward unit surface normals of the object at the contacts. Convention: object
        surface normals point out of the object; the contact force pushes along the inward
        normal ``-normals``. Non-unit normals are renormalised with a warning.
    center_of_mass : array-like of shape (3,)
        The object's centre of mass.
    max_radius : float
        The object's maximum radius (GraspIt's ``getMaxRadius``: the largest distance from
        the centre of mass to the object surface); torques are divided by it.
    mu : float, default=1.0
        Coulomb friction coefficient (``mu=0``: frictionless contacts, one wrench each).
    n_edges : int, default=8
        Number of edges of every linearised friction cone (GraspIt's default is 8).

    Returns
    -------
    quality : GraspQuality
        Named tuple ``(epsilon, volume)`` of floats.

    See Also
    --------
    grasp_qualities : The same for many grasps.

    Notes
    -----
    *Tangent basis.* The phase of the cone's edges is arbitrary (GraspIt takes it from the
    mesh); it changes the metrics only at the ``O((pi / n_edges)^2)`` level. Here ``e1_i`` is
    the unit projection onto the tangent plane of the lever arm ``p_i - c``; when that is
    degenerate (within 1e-5 rad of the normal, or shorter than ``1e-9 * max_radius``: normal
    through the centre of mass, e.g. on a sphere) the projection of ``p_j - p_i`` for the
    first other contact ``j`` (in the given order) with a non-degenerate projection; failing
    that, of the coordinate axis least aligned with the normal. ``e2_i = u_i x e1_i``. Except in that last case, the metrics are therefore
    exactly invariant under a rigid motion of the whole grasp (points, normals and centre of
    mass moved together).

    *Degenerate wrench spaces.* With fewer than seven wrenches, or when the wrenches' affine
    hull has rank below six (smallest singular value of the centred wrench matrix
    ``<= 1e-10`` times the largest: coplanar contacts that cannot resist some torque,
    frictionless grasps with six or fewer contacts, no contact at all), the hull has no 6-D
    interior and both metrics are ``0``. Qhull is called with scipy's defaults; if it still
    fails it is retried with joggled input (``"QJ"``), and a second failure gives ``0, 0``.
    The origin counts as strictly inside when its distance to every facet exceeds ``1e-12``
    times the largest wrench norm, so a grasp with the origin on the hull boundary gets
    epsilon ``0``.

    References
    ----------
    Ferrari, C. and Canny, J. (1992). Planning optimal grasps. ICRA.
    Miller, A. T. and Allen, P. K. (1999). Examples of 3D grasp quality computations. ICRA.

    Examples
    --------
    >>> import numpy as np
    >>> from skcontact.datasets import grasp_quality
    >>> # Three fingers at 120 degrees around the equator of a unit sphere.
    >>> t = 2 * np.pi * np.arange(3) / 3
    >>> p = np.c_[np.cos(t), np.sin(t), np.zeros(3)]
    >>> q = grasp_quality(p, p, np.zeros(3), 1.0, mu=1.0)
    >>> bool(q.epsilon > 0), bool(q.volume > 0)
    (True, True)
    >>> grasp_quality(p[:2] * [[1], [-1]], p[:2] * [[1], [-1]], np.zeros(3), 1.0).epsilon
    0.0
    """
    points, normals, com, max_radius, mu, n_edges = _validate(
        points, normals, center_of_mass, max_radius, mu, n_edges
    )
    wrenches = _wrenches(points, normals, com, max_radius, mu, n_edges)
    epsilon, volume = _hull_metrics(wrenches)
    return GraspQuality(epsilon, volume)


def grasp_qualities(contacts, center_of_mass, max_radius, mu=1.0, n_edges=8):
    """Epsilon and volume quality of many grasps.

    Parameters
    ----------
    contacts : ContactSets, list of array-like of shape (n_i, 6) or padded array
        One set per grasp; the columns are the contact position (3) and the outward unit
        surface normal (3), in the frame of ``center_of_mass``.
    center_of_mass : array-like of shape (n_grasps, 3) or (3,)
        Centre of mass of the grasped object for each grasp (or one for all).
    max_radius : array-like of shape (n_grasps,) or float
        Maximum radius of the grasped object for each grasp (or one for all).
    mu : float, default=1.0
        Coulomb friction coefficient.
    n_edges : int, default=8
        Number of edges of every linearised friction cone.

    Returns
    -------
    quality : GraspQuality
        Named tuple of two ``(n_grasps,)`` float arrays ``epsilon`` and ``volume``.

    See Also
    --------
    grasp_quality : One grasp, with the definition of the metrics.

    Examples
    --------
    >>> import numpy as np
    >>> from skcontact.datasets import grasp_qualities
    >>> t = 2 * np.pi * np.arange(3) / 3
    >>> p = np.c_[np.cos(t), np.sin(t), np.zeros(3)]
    >>> q = grasp_qualities([np.hstack([p, p]), np.hstack([p, p])[:1]], np.zeros(3), 1.0)
    >>> (q.epsilon > 0).tolist()
    [True, False]
    """
    sets = check_contact_sets(contacts, n_features=6, name="contacts")
    n = len(sets)
    com = np.asarray(center_of_mass, dtype=np.float64)
    if com.shape == (3,):
        com = np.broadcast_to(com, (n, 3))
    if com.shape != (n, 3):
        raise ValueError(f"center_of_mass must have shape ({n}, 3) or (3,), got {com.shape}.")
    radius = np.asarray(max_radius, dtype=np.float64)
    if radius.ndim == 0:
        radius = np.full(n, float(radius))
    if radius.shape != (n,):
        raise ValueError(f"max_radius must have shape ({n},) or be a scalar, got {radius.shape}.")
    epsilon = np.zeros(n)
    volume = np.zeros(n)
    for i in range(n):
        c = sets.points[sets.offsets[i] : sets.offsets[i + 1]]
        try:
            q = grasp_quality(c[:, :3], c[:, 3:], com[i], float(radius[i]), mu, n_edges)
        except ValueError as exc:
            raise ValueError(f"Grasp {i}: {exc}") from exc
        epsilon[i], volume[i] = q
    return GraspQuality(epsilon, volume)
