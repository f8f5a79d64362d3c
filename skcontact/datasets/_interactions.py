"""Scenes of five object-object interaction types, for clustering (paper Section 3.4)."""

from __future__ import annotations

import numpy as np
from sklearn.utils import check_random_state
from sklearn.utils._param_validation import validate_params

from .._geometry import Block, Part, _rectangle, add_noise, box, cylinder
from ._base import (
    _CLOUD_CONSTRAINTS,
    _POSITIVE_INT,
    DEFAULT_CONTACT_THRESHOLD,
    _detect_contacts,
    _finish,
)

__all__ = ["make_interactions"]

INTERACTION_TYPES = ("placing", "inserting", "cutting", "wiping", "pushing")
GRAVITY_AXIS = np.array([0.0, 0.0, -1.0])

_DESCR = """\
Interaction types (Kroemer et al. 2018, Section 3.4, Fig. 14)
=============================================================

Each scene shows a held *primary* object interacting with a *secondary* object that rests on
the table (the table itself is not modelled). Five types, ``n_per_type`` scenes each, with
random sizes, positions and orientations (``target`` ints, names in ``target_names``):

placing (0)
    A block lying flat on top of another block (random offset, yaw): a large patch of
    contacts with normals pointing down.
inserting (1)
    A square peg (1.5-2.5 cm) inserted 1-3 cm deep into a square through-hole of a block,
    with 0.5-1.5 mm clearance: contacts on the peg's four sides, normals horizontal.
cutting (2)
    A knife blade (rounded edge of 0.5-1 mm radius, faces tapering to a 2 mm spine) pressed
    0-1.5 mm into the top of a loaf-like box or a cheese-like cylinder: a line of contacts
    along the edge whose normals fan from straight down to sideways. The blade's cross-section
    is sampled every 1 mm so that the edge's curvature is visible in the model.
wiping (3)
    A flat sponge lying on a board's top face: as for placing (the two differ in motion,
    which contacts cannot show), a large flat patch, here larger and thinner.
pushing (4)
    A block held 5-15 mm above the table pressing one of its vertical faces against a
    vertical side face of a block: a vertical patch of contacts, normals horizontal.

Contacts (``contacts``, d = 6, world frame, metres)
    Primary-object points (sampled every ``point_spacing`` with outward normals, Gaussian noise
    ``noise`` / ``normal_noise``) within ``contact_threshold`` (4 mm) of a secondary-object
    point -- what a point-cloud contact extractor recovers (paper Section 2.1).

Frame metadata (``contacts.metadata``)
    ``origin`` (n, 3): mean of the primary object's points; ``axis`` (n, 3): gravity
    (0, 0, -1) (paper Section 3.4.1).

Other keys
    ``target_names``; ``scenes`` with ``return_scenes=True`` (per sample ``"primary"`` (n, 6),
    ``"secondary"`` (m, 6), ``"origin"``, ``"axis"``, ``"type"``).

Difficulty (5-class, 5-fold stratified CV, mean of 3 datasets): majority 0.20, contact count
only 0.52, count/mean/covariance summary with an RBF SVM 0.91 (5 per type) and 1.00 (20 per
type).

Limits
    Geometry only (interaction types are defined by where and how objects touch, not by
    forces or motion). As in the paper, placing and wiping are nearly indistinguishable from
    contacts, and cutting differs from them only through the spread of its normals.
"""


def _transform_cloud(cloud, yaw, translation):
    c, s = np.cos(yaw), np.sin(yaw)
    rot = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    return np.column_stack([cloud[:, :3] @ rot.T + translation, cloud[:, 3:] @ rot.T])


def _placing(rng, spacing):
    base = box(rng.uniform(0.06, 0.12), rng.uniform(0.05, 0.10), rng.uniform(0.03, 0.06))
    top = box(rng.uniform(0.03, 0.06), rng.uniform(0.03, 0.05), rng.uniform(0.02, 0.05))
    # Keep the top block's centre well inside the base's top face.
    off = rng.uniform(-0.3, 0.3, size=2) * np.array([0.06, 0.05])
    top = top.transformed(rng.uniform(0, 2 * np.pi), (off[0], off[1], base.z_max))
    return top.sample_surface(spacing), base.sample_surface(spacing)


def _hole_block(outer_x, outer_y, height, hole):
    hx, hy = hole / 2, hole / 2
    ox, oy = outer_x / 2, outer_y / 2
    parts = [
        Part(_rectangle(-ox, ox, hy, oy), 0.0, height),
        Part(_rectangle(-ox, ox, -oy, -hy), 0.0, height),
        Part(_rectangle(-ox, -hx, -hy, hy), 0.0, height),
        Part(_rectangle(hx, ox, -hy, hy), 0.0, height),
    ]
    return Block(parts, "hole_block")


def _inserting(rng, spacing):
    side = rng.uniform(0.015, 0.025)
    clearance = rng.uniform(0.0005, 0.0015)
    height = rng.uniform(0.03, 0.05)
    block = _hole_block(
        rng.uniform(0.07, 0.10), rng.uniform(0.07, 0.10), height, side + 2 * clearance
    )
    depth = rng.uniform(0.01, 0.03)
    peg_len = rng.uniform(0.05, 0.08)
    shift = rng.uniform(-0.5, 0.5, size=2) * clearance
    peg = box(side, side, peg_len).transformed(0.0, (shift[0], shift[1], height - depth))
    return peg.sample_surface(spacing), block.sample_surface(spacing)


def _knife(rng, spacing, length):
    """Knife blade along x with its edge on z = 0, plus a handle at one end."""
    r_edge = rng.uniform(0.0005, 0.001)
    blade_h = rng.uniform(0.025, 0.035)
    half_spine = 0.001
    taper_h = 0.015
    # Cross-section outline in (y, z): right flank from the edge up to the spine, then the
    # spine top; the left half mirrors it. Sampled every 1 mm (finer than the model spacing).
    fine = min(spacing, 0.001)
    ang = np.linspace(-np.pi, 0.0, max(5, int(np.ceil(np.pi * r_edge / fine)) + 1))
    arc = np.column_stack([r_edge * np.cos(ang), r_edge + r_edge * np.sin(ang)])
    arc_n = np.column_stack([np.cos(ang), np.sin(ang)])
    z_flank = np.arange(r_edge + fine, blade_h, fine)
    y_flank = np.where(
        z_flank < taper_h,
        r_edge + (half_spine - r_edge) * (z_flank - r_edge) / (taper_h - r_edge),
        half_spine,
    )
    slope = (half_spine - r_edge) / (taper_h - r_edge)
    n_flank = np.where(
        (z_flank < taper_h)[:, None],
        np.array([1.0, -slope]) / np.hypot(1.0, slope),
        np.array([1.0, 0.0]),
    )
    right = np.column_stack([y_flank, z_flank])
    left = right * np.array([-1.0, 1.0])
    left_n = n_flank * np.array([-1.0, 1.0])
    top = np.array([[0.0, blade_h]])
    section = np.concatenate([arc, right, left, top])
    section_n = np.concatenate([arc_n, n_flank, left_n, np.array([[0.0, 1.0]])])
    nx = max(2, round(length / spacing))
    xs = (np.arange(nx) + 0.5) * length / nx - length / 2
    pts = np.column_stack(
        [
            np.repeat(xs, section.shape[0]),
            np.tile(section[:, 0], nx),
            np.tile(section[:, 1], nx),
            np.zeros(nx * section.shape[0]),
            np.tile(section_n[:, 0], nx),
            np.tile(section_n[:, 1], nx),
        ]
    )
    handle = box(0.1, 0.02, 0.025).transformed(0.0, (length / 2 + 0.05, 0.0, blade_h - 0.02))
    return np.concatenate([pts, handle.sample_surface(spacing)])


def _cutting(rng, spacing):
    if rng.uniform() < 0.6:
        target = box(rng.uniform(0.08, 0.14), rng.uniform(0.05, 0.09), rng.uniform(0.04, 0.08))
    else:
        target = cylinder(rng.uniform(0.04, 0.07), rng.uniform(0.03, 0.06))
    knife = _knife(rng, spacing, rng.uniform(0.10, 0.15))
    depth = rng.uniform(0.0, 0.0015)
    off = rng.uniform(-0.015, 0.015, size=2)
    knife = _transform_cloud(
        knife, rng.uniform(0, 2 * np.pi), np.array([off[0], off[1], target.z_max - depth])
    )
    return knife, target.sample_surface(spacing)


def _wiping(rng, spacing):
    board = box(rng.uniform(0.15, 0.25), rng.uniform(0.10, 0.20), rng.uniform(0.015, 0.03))
    sponge = box(rng.uniform(0.08, 0.12), rng.uniform(0.05, 0.08), rng.uniform(0.02, 0.04))
    off = rng.uniform(-0.25, 0.25, size=2) * np.array([0.06, 0.05])
    sponge = sponge.transformed(rng.uniform(0, 2 * np.pi), (off[0], off[1], board.z_max))
    return sponge.sample_surface(spacing), board.sample_surface(spacing)


def _pushing(rng, spacing):
    lx, ly = rng.uniform(0.05, 0.10), rng.uniform(0.05, 0.10)
    target = box(lx, ly, rng.uniform(0.04, 0.08))
    px, py, pz = rng.uniform(0.03, 0.06), rng.uniform(0.03, 0.06), rng.uniform(0.03, 0.06)
    lift = rng.uniform(0.005, 0.015)
    lateral = rng.uniform(-0.3, 0.3) * ly
    # Pusher on the +x side of the target, its -x face against the target's +x face.
    pusher = box(px, py, pz).transformed(0.0, (lx / 2 + px / 2, lateral, lift))
    return pusher.sample_surface(spacing), target.sample_surface(spacing)


_GENERATORS = {
    "placing": _placing,
    "inserting": _inserting,
    "cutting": _cutting,
    "wiping": _wiping,
    "pushing": _pushing,
}


@validate_params(
    {
        "n_per_type": [_POSITIVE_INT],
        **_CLOUD_CONSTRAINTS,
    },
    prefer_skip_nested_validation=True,
)
def make_interactions(
    n_per_type=5,
    *,
    random_state=None,
    return_X_y=False,
    return_scenes=False,
    point_spacing=0.005,
    noise=0.0005,
    normal_noise=0.05,
    contact_threshold=DEFAULT_CONTACT_THRESHOLD,
):
    """Generate scenes of placing, inserting, cutting, wiping and pushing.

    Each scene holds a primary object (not touching the table) interacting with a secondary
    object on the table, as point clouds; the contacts are the primary object's points near
    the secondary one. The true interaction type is the ``target``, for evaluating
    clusterings (paper Section 3.4). See the returned ``DESCR`` for the scene models.

    Parameters
    ----------
    n_per_type : int, default=5
        Number of scenes per interaction type (the paper used 5, i.e. 25 scenes).
    random_state : int, RandomState instance or None, default=None
        Seed for the scenes and the sensor noise.
    return_X_y : bool, default=False
        Return ``(contacts, target)`` instead of a Bunch.
    return_scenes : bool, default=False
        Include the raw point clouds (``scenes``).
    point_spacing : float, default=0.005
        Sampling pitch of the point-cloud models, metres.
    noise : float, default=0.0005
        Standard deviation of the position noise, metres.
    normal_noise : float, default=0.05
        Standard deviation of the noise added to unit normals (then renormalised).
    contact_threshold : float, default=0.004
        Distance (metres) under which a primary point counts as a contact.

    Returns
    -------
    data : Bunch
        ``contacts`` (ContactSets, d = 6, world frame, metadata ``origin`` and ``axis``),
        ``target`` (ints 0-4, grouped by type), ``target_names``, ``DESCR``; ``scenes`` with
        ``return_scenes=True``.
    (contacts, target) : tuple
        With ``return_X_y=True``.

    Examples
    --------
    >>> from skcontact.datasets import make_interactions
    >>> data = make_interactions(n_per_type=2, random_state=0)
    >>> data.target.tolist(), str(data.target_names[2])
    ([0, 0, 1, 1, 2, 2, 3, 3, 4, 4], 'cutting')
    """
    n_per_type = int(n_per_type)
    point_spacing = float(point_spacing)
    noise = float(noise)
    normal_noise = float(normal_noise)
    contact_threshold = float(contact_threshold)
    rng = check_random_state(random_state)
    contacts, origins, scenes, target = [], [], [], []
    for label, name in enumerate(INTERACTION_TYPES):
        for _ in range(n_per_type):
            primary, secondary = _GENERATORS[name](rng, point_spacing)
            yaw = rng.uniform(0, 2 * np.pi)
            shift = np.r_[rng.uniform(-0.2, 0.2, size=2), 0.0]
            primary = add_noise(_transform_cloud(primary, yaw, shift), noise, normal_noise, rng)
            secondary = add_noise(_transform_cloud(secondary, yaw, shift), noise, normal_noise, rng)
            contacts.append(_detect_contacts(primary, secondary, contact_threshold))
            origin = primary[:, :3].mean(axis=0)
            origins.append(origin)
            target.append(label)
            if return_scenes:
                scenes.append(
                    {
                        "primary": primary,
                        "secondary": secondary,
                        "origin": origin,
                        "axis": GRAVITY_AXIS.copy(),
                        "type": name,
                    }
                )
    n = len(target)
    extra = {"target_names": np.array(INTERACTION_TYPES)}
    if return_scenes:
        extra["scenes"] = scenes
    metadata = {"origin": np.asarray(origins), "axis": np.tile(GRAVITY_AXIS, (n, 1))}
    return _finish(
        contacts, metadata, np.asarray(target, dtype=np.int64), extra, _DESCR, return_X_y
    )
