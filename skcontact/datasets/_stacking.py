"""Block-stacking dataset with labels from rigid-body statics (or a MuJoCo simulation)."""

from __future__ import annotations

import numpy as np
from sklearn.utils import check_random_state
from sklearn.utils._param_validation import validate_params

from .._geometry import (
    _polygon_centroid,
    add_noise,
    arch,
    box,
    cylinder,
    l_block,
    stability_margin,
    triangular_prism,
)
from ._base import (
    _BACKEND,
    _CLOUD_CONSTRAINTS,
    _FRACTION,
    _POSITIVE_INT,
    DEFAULT_CONTACT_THRESHOLD,
    _detect_contacts,
    _finish,
)
from ._mujoco import import_mujoco, simulate_placement

__all__ = ["make_stacking"]

SHAPES = ("box", "L", "arch", "cylinder", "prism")
R_LOW, R_HIGH = 0.3, 1.7
SCALE_LOW, SCALE_HIGH = 0.5, 2.0
GRAVITY_AXIS = np.array([0.0, 0.0, -1.0])

_DESCR = """\
Block stacking (Kroemer et al. 2018, Section 3.3)
================================================

Each sample is a scene of toy blocks: a *top* block resting on one *base* block
(``layout == "single"``) or across two base blocks of equal height separated by a gap
(``layout == "gap"``). Block shapes: box, L (a stepped block: tall column + low foot), arch
(two legs and a bar), upright cylinder and triangular prism, each a few centimetres in size
(random dimensions), placed at a random yaw. The top block's centre of mass is offset from the
centre of the support along a random direction by ``r * t*``, where ``t*`` is the offset at
which this placement stops being supported and ``r`` is uniform on (0, 1) or on (1, 2), the
interval chosen so as to keep the classes balanced (scenes that cannot be supported at all,
``t* = 0``, count as unstable): about half of the scenes are stable and many lie close to the
boundary. The scenes depend on the random state only, never on the backend.

Labels (``target``: 1 = stable, 0 = falls), ``backend="analytic"``
    Rigid blocks, enough friction, no other forces: a block resting on horizontal faces is in
    static equilibrium iff the vertical line through its centre of mass meets the convex hull
    of its contact region with the supports. The contact region is computed exactly by
    clipping the top block's bottom faces against the supports' top faces (circles as
    inscribed 64-gons, radius error < 0.12 %), the centre of mass exactly from the parts'
    volumes (uniform density). ``stability_margin`` is the signed distance (metres) from the
    centre of mass's projection to the hull's boundary; ``target = stability_margin > 0``.
    A block that touches no support (e.g. a short block across a wide gap) has margin -inf.
    The labels never look at the sampled contacts.

Labels, ``backend="mujoco"``
    The same scenes are simulated in MuJoCo (bases fixed to the world, the top block a free
    body of wooden density, friction 0.6, elliptic friction cones, ``impratio=10``, time step
    0.5 ms): the top block is released at rest on its supports, and after 1.5 s the scene is
    labelled stable iff the block moved less than 1 cm and turned less than 10 degrees.
    ``analytic_target`` and ``stability_margin`` keep the static analysis for comparison;
    ``sim_displacement`` (m) and ``sim_rotation`` (degrees) hold the simulated change of pose.

Contacts (``contacts``, d = 6, world frame, metres)
    Point-cloud models of all blocks are sampled on a ``point_spacing`` grid with outward
    normals and perturbed by Gaussian noise (``noise`` m on positions, ``normal_noise`` on the
    normals, renormalised). The contacts of a scene are the top block's points that lie within
    ``contact_threshold`` (default 4 mm) of a point of a base block -- what a well-trained
    point-cloud contact extractor (paper Section 2.1) recovers. They include the top block's
    bottom points over the supports and, near the support's edge, a few side points.

Frame metadata (``contacts.metadata``)
    ``origin`` (n, 3): mean of the top block's points; ``axis`` (n, 3): gravity (0, 0, -1).
    These define the paper's interaction frame (first axis along gravity, the other two from
    the contacts' second moments, Section 2.2).

Other keys
    ``target_names`` (["unstable", "stable"]), ``stability_margin``, ``layout``,
    ``top_shape``, ``base_shape``; with ``return_scenes=True`` also ``scenes``: one dict per
    sample with ``"primary"`` (top block cloud, (n, 6)), ``"secondary"`` (base cloud(s),
    (m, 6)), ``"origin"``, ``"axis"`` and the exact ``"primary_block"`` /
    ``"secondary_blocks"`` geometry, ready for a point-cloud contact extractor.

Limits
    Statics only for the analytic labels (no dynamics of the release, no sliding: friction is
    assumed sufficient, which holds on horizontal faces). The bases never move. Dense scenes
    near the boundary are hard by design; real Kinect models are coarser than these clouds.

Difficulty (accuracy of 5-fold stratified CV, mean of 3 datasets; baselines on the contacts in
the paper's interaction frame, see ``skcontact.datasets._base._difficulty``):

    ========  ========  ==========  ===========================================
    n         majority  count only  count/mean/covariance summary, RBF SVM
    ========  ========  ==========  ===========================================
    60        0.50      0.67        0.69
    240       0.50      0.68        0.82
    ========  ========  ==========  ===========================================

The number of contacts is informative (stable blocks tend to touch more of their support) but
far from sufficient; what decides is where the contacts lie relative to the frame origin. A
rule that tests whether the origin projects into the convex hull of the contacts scores 0.92
(n = 300); it errs near the boundary and where the mean of the points differs from the centre
of mass (L, arch). The MuJoCo labels agree with the analytic ones on 59 of 60 scenes
(``compare_backends("stacking", 60, random_state=0)``; the one disagreement has a margin of
0.1 mm).
"""


def _random_shape(rng, kind, *, long=False):
    """Random toy block of the given kind (metres).

    Horizontal dimensions are drawn from a base range and multiplied by a common scale factor,
    log-uniform on [SCALE_LOW, SCALE_HIGH]: toy-block sets mix small cubes and long planks.
    """
    s = np.exp(rng.uniform(np.log(SCALE_LOW), np.log(SCALE_HIGH)))
    if kind == "box":
        lx = rng.uniform(0.05, 0.10) if long else rng.uniform(0.025, 0.07)
        return box(s * lx, s * rng.uniform(0.025, 0.045), rng.uniform(0.015, 0.04))
    if kind == "L":
        lx = s * (rng.uniform(0.06, 0.10) if long else rng.uniform(0.04, 0.08))
        foot = rng.uniform(0.012, 0.022)
        return l_block(
            lx,
            s * rng.uniform(0.025, 0.045),
            foot,
            rng.uniform(0.35, 0.6) * lx,
            foot + rng.uniform(0.015, 0.035),
        )
    if kind == "arch":
        lx = s * rng.uniform(0.06, 0.11)
        return arch(
            lx,
            s * rng.uniform(0.025, 0.045),
            rng.uniform(0.03, 0.05),
            lx * rng.uniform(0.15, 0.25),
            rng.uniform(0.01, 0.016),
        )
    if kind == "cylinder":
        return cylinder(s * rng.uniform(0.012, 0.03), rng.uniform(0.02, 0.05))
    if kind == "prism":
        return triangular_prism(
            s * rng.uniform(0.035, 0.065), rng.uniform(0.02, 0.04), rng.uniform(0.8, 1.3)
        )
    raise ValueError(f"unknown block kind {kind!r}")


def _radius(block):
    pts = np.concatenate([p.polygon for p in block.parts])
    return float(np.max(np.linalg.norm(pts, axis=1)))


def _support_centre(bases):
    """Area-weighted centroid of the highest top faces of the bases."""
    z = max(b.z_max for b in bases)
    cents, areas = [], []
    for b in bases:
        for p in b.parts:
            if abs(p.z1 - z) < 1e-9:
                a = p.area
                cents.append(_polygon_centroid(p.polygon))
                areas.append(a)
    areas = np.asarray(areas)
    return np.asarray(cents).T @ areas / areas.sum(), z


def _place(top_local, centre, z, offset):
    com = top_local.center_of_mass()
    shift = np.r_[centre + offset - com[:2], z - top_local.z_min]
    return top_local.transformed(0.0, shift)


def _critical_offset(top_local, bases, centre, z, u, t_max, n_scan=24, n_bisect=18):
    """Smallest offset along ``u`` at which the placement stops being supported."""

    def margin(t):
        return stability_margin(_place(top_local, centre, z, t * u), bases)

    if margin(0.0) <= 0:
        return 0.0
    ts = np.linspace(0.0, t_max, n_scan + 1)
    lo = 0.0
    hi = t_max
    for t in ts[1:]:
        if margin(t) <= 0:
            hi = t
            break
        lo = t
    for _ in range(n_bisect):
        mid = 0.5 * (lo + hi)
        if margin(mid) > 0:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


def _draw_layout(rng, gap_fraction):
    scene_yaw = rng.uniform(0, 2 * np.pi)
    if rng.uniform() < gap_fraction:
        kind = "box" if rng.uniform() < 0.7 else "cylinder"
        height = rng.uniform(0.02, 0.045)
        gap = rng.uniform(0.005, 0.06)
        bases = []
        for sign in (-1.0, 1.0):
            if kind == "box":
                b = box(rng.uniform(0.025, 0.05), rng.uniform(0.025, 0.05), height)
                half = b.parts[0].polygon[:, 0].max()
            else:
                b = cylinder(rng.uniform(0.012, 0.025), height)
                half = b.parts[0].circle[2]
            b = b.transformed(rng.normal(scale=0.1), (sign * (gap / 2 + half), 0.0, 0.0))
            bases.append(b.transformed(scene_yaw, (0.0, 0.0, 0.0)))
        top_kind = str(rng.choice(["arch", "box", "L", "arch"]))
        top = _random_shape(rng, top_kind, long=True)
        top_yaw = scene_yaw + rng.normal(scale=0.25) + np.pi * rng.randint(2)
        return "gap", kind, top_kind, bases, top, top_yaw
    base_kind = str(rng.choice(SHAPES))
    top_kind = str(rng.choice(SHAPES))
    bases = [_random_shape(rng, base_kind).transformed(scene_yaw, (0.0, 0.0, 0.0))]
    top = _random_shape(rng, top_kind)
    return "single", base_kind, top_kind, bases, top, rng.uniform(0, 2 * np.pi)


def _sample_scene(rng, gap_fraction, want_stable):
    """Draw one scene: exact world-frame top block and bases plus bookkeeping."""
    for _ in range(20):
        layout, base_kind, top_kind, bases, top, top_yaw = _draw_layout(rng, gap_fraction)
        top_local = top.transformed(top_yaw, (0.0, 0.0, 0.0))
        centre, z = _support_centre(bases)
        angle = rng.uniform(0, 2 * np.pi)
        u = np.array([np.cos(angle), np.sin(angle)])
        t_max = _radius(top_local) + sum(_radius(b) for b in bases) + 0.1
        t_star = _critical_offset(top_local, bases, centre, z, u, t_max)
        # A single base that cannot support the top block even centred (an arch straddling
        # a small base) is redrawn; unsupportable gap scenes (gap too wide) are kept.
        if t_star > 0 or layout == "gap":
            break
    # Offset as a fraction r of the critical offset: r < 1 gives a supported placement.
    r = rng.uniform(R_LOW, 1.0) if want_stable else rng.uniform(1.0, R_HIGH)
    t = r * t_star if t_star > 0 else rng.uniform(0.0, 0.03)
    placed = _place(top_local, centre, z, t * u)
    return {
        "top": placed,
        "bases": bases,
        "layout": layout,
        "top_shape": top_kind,
        "base_shape": base_kind,
        "margin": stability_margin(placed, bases),
    }


def _scene_clouds(scene, spacing, noise, normal_noise, threshold, rng):
    primary = add_noise(scene["top"].sample_surface(spacing), noise, normal_noise, rng)
    secondary = np.concatenate(
        [add_noise(b.sample_surface(spacing), noise, normal_noise, rng) for b in scene["bases"]]
    )
    contacts = _detect_contacts(primary, secondary, threshold)
    return primary, secondary, contacts


@validate_params(
    {
        "n_samples": [_POSITIVE_INT],
        "backend": [_BACKEND],
        "gap_fraction": [_FRACTION],
        **_CLOUD_CONSTRAINTS,
    },
    prefer_skip_nested_validation=True,
)
def make_stacking(
    n_samples=60,
    *,
    backend="analytic",
    random_state=None,
    return_X_y=False,
    return_scenes=False,
    point_spacing=0.005,
    noise=0.0005,
    normal_noise=0.05,
    contact_threshold=DEFAULT_CONTACT_THRESHOLD,
    gap_fraction=0.35,
):
    """Generate block-stacking scenes labelled stable / unstable by physics.

    A top block (box, L, arch, cylinder or triangular prism) rests on one base block or
    across two base blocks separated by a gap, at a random offset and yaw. It is stable iff
    its centre of mass projects strictly inside its support polygon (the convex hull of its
    exact contact region with the supports); with ``backend="mujoco"`` the label is instead
    the outcome of releasing the block in a MuJoCo simulation. The contacts are the top
    block's sampled surface points near the supports. The full description of the physics
    and its limits is in the returned ``DESCR``.

    Parameters
    ----------
    n_samples : int, default=60
        Number of scenes.
    backend : {"analytic", "mujoco"}, default="analytic"
        Source of the labels: exact rigid-body statics, or a MuJoCo simulation of the
        release (needs ``pip install skcontact[sim]``). The scenes are the same for both.
    random_state : int, RandomState instance or None, default=None
        Seed for the scenes and the sensor noise.
    return_X_y : bool, default=False
        Return ``(contacts, target)`` instead of a Bunch.
    return_scenes : bool, default=False
        Include the raw point clouds (``scenes``) in the Bunch.
    point_spacing : float, default=0.005
        Sampling pitch of the point-cloud models, metres.
    noise : float, default=0.0005
        Standard deviation of the Gaussian noise on point positions, metres.
    normal_noise : float, default=0.05
        Standard deviation of the Gaussian noise added to unit normals (then renormalised).
    contact_threshold : float, default=0.004
        Distance (metres) under which a top-block point counts as a contact.
    gap_fraction : float, default=0.35
        Probability that a scene has two bases with a gap instead of one base.

    Returns
    -------
    data : Bunch
        ``contacts`` (ContactSets, d = 6, world frame, metadata ``origin`` and ``axis``),
        ``target`` (int, 1 = stable), ``target_names``, ``stability_margin``, ``layout``,
        ``top_shape``, ``base_shape``, ``DESCR``; ``scenes`` with ``return_scenes=True``;
        ``analytic_target``, ``sim_displacement``, ``sim_rotation`` with
        ``backend="mujoco"``.
    (contacts, target) : tuple
        With ``return_X_y=True``.

    See Also
    --------
    make_lifting : Grasp-and-lift dataset.
    make_interactions : Interaction types for clustering.

    Examples
    --------
    >>> from skcontact.datasets import make_stacking
    >>> data = make_stacking(n_samples=6, random_state=0)
    >>> len(data.contacts), data.contacts.n_features, sorted(data.contacts.metadata)
    (6, 6, ['axis', 'origin'])
    """
    n_samples = int(n_samples)
    point_spacing = float(point_spacing)
    noise = float(noise)
    normal_noise = float(normal_noise)
    contact_threshold = float(contact_threshold)
    gap_fraction = float(gap_fraction)
    if backend == "mujoco":
        import_mujoco()
    rng = check_random_state(random_state)

    contacts, origins, scenes, rows = [], [], [], []
    n_stable = 0
    for i in range(n_samples):
        # Aim each scene at the side of the boundary that keeps the classes balanced (scenes
        # that cannot be supported at all count as unstable).
        scene = _sample_scene(rng, gap_fraction, want_stable=2 * n_stable <= i)
        n_stable += scene["margin"] > 0
        primary, secondary, c = _scene_clouds(
            scene, point_spacing, noise, normal_noise, contact_threshold, rng
        )
        origin = primary[:, :3].mean(axis=0)
        contacts.append(c)
        origins.append(origin)
        rows.append(scene)
        if return_scenes:
            scenes.append(
                {
                    "primary": primary,
                    "secondary": secondary,
                    "origin": origin,
                    "axis": GRAVITY_AXIS.copy(),
                    "primary_block": scene["top"],
                    "secondary_blocks": scene["bases"],
                }
            )
    margin = np.array([s["margin"] for s in rows])
    analytic = (margin > 0).astype(np.int64)
    extra = {
        "target_names": np.array(["unstable", "stable"]),
        "stability_margin": margin,
        "layout": np.array([s["layout"] for s in rows]),
        "top_shape": np.array([s["top_shape"] for s in rows]),
        "base_shape": np.array([s["base_shape"] for s in rows]),
    }
    target = analytic
    if backend == "mujoco":
        sims = [simulate_placement(s["top"], s["bases"]) for s in rows]
        target = np.array([int(r["stable"]) for r in sims], dtype=np.int64)
        extra["analytic_target"] = analytic
        extra["sim_displacement"] = np.array([r["displacement"] for r in sims])
        extra["sim_rotation"] = np.array([r["rotation"] for r in sims])
    if return_scenes:
        extra["scenes"] = scenes
    metadata = {
        "origin": np.asarray(origins),
        "axis": np.tile(GRAVITY_AXIS, (n_samples, 1)),
    }
    return _finish(contacts, metadata, target, extra, _DESCR, return_X_y)
