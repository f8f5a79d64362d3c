"""Point clouds: sphere/capsule sampling, cloud noise, unit-normal helpers and cloud checks.

Part of the layer-0 :mod:`skcontact._geometry` package (imports nothing else of skcontact).
A cloud is an ``(n_points, 6)`` array of positions and unit normals.
"""

from __future__ import annotations

import warnings

import numpy as np

#: Relative tolerance on the length of a normal before it counts as non-unit (and is
#: renormalised with a warning).
_UNIT_TOL = 1e-6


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
