"""Grasp-and-lift dataset for an elongated box, labelled by a quasi-static friction analysis."""

from __future__ import annotations

import numpy as np
from scipy.optimize import linprog
from sklearn.utils import check_random_state
from sklearn.utils._param_validation import validate_params

from .._geometry import add_noise, box, sample_capsule, sample_sphere
from ._base import (
    _BACKEND,
    _CLOUD_CONSTRAINTS,
    _POSITIVE_INT,
    DEFAULT_CONTACT_THRESHOLD,
    _detect_contacts,
    _finish,
)
from ._mujoco import LiftScene, import_mujoco, simulate_lift

__all__ = ["lift_capacity", "make_lifting"]

GRAVITY = 9.81
GRAVITY_AXIS = np.array([0.0, 0.0, -1.0])

#: Physical constants of the simulated set-up (SI units).
BOX_SIZE = (0.25, 0.07, 0.04)
BOX_MASS = 0.5
FRICTION = 0.6
TORSIONAL_FRICTION = 0.004  # metres: torsion limit = TORSIONAL_FRICTION * normal force
GRIP_FORCE = 17.0  # thumb normal force; index and middle each push with half of it
RING_MAX_FORCE = 8.0  # strongest push the ring finger's back can exert on the top face
FINGERTIP_RADIUS = 0.009
RING_RADIUS = 0.008
RING_LENGTH = 0.05
LIFT_HEIGHT = 0.13
LIFT_DURATION = 1.0
#: Peak acceleration of the minimum-jerk lift (13 cm in 1 s): 5.7735 * h / T^2.
LIFT_ACCELERATION = 5.7735 * LIFT_HEIGHT / LIFT_DURATION**2
REQUIRED_CAPACITY = 1.0 + LIFT_ACCELERATION / GRAVITY

#: The scene as the MuJoCo backend simulates it (the backend takes it as an argument).
LIFT_SCENE = LiftScene(
    box_size=BOX_SIZE,
    box_mass=BOX_MASS,
    friction=FRICTION,
    torsional_friction=TORSIONAL_FRICTION,
    fingertip_radius=FINGERTIP_RADIUS,
    ring_radius=RING_RADIUS,
    ring_length=RING_LENGTH,
    ring_max_force=RING_MAX_FORCE,
    lift_height=LIFT_HEIGHT,
    lift_duration=LIFT_DURATION,
)

_DESCR = f"""\
Lifting an elongated box (Kroemer et al. 2018, Section 3.2, Fig. 8)
===================================================================

A spaghetti-like box ({BOX_SIZE[0] * 100:.0f} x {BOX_SIZE[1] * 100:.0f} x {BOX_SIZE[2] * 100:.0f}
cm, {BOX_MASS} kg, uniform) lies on the table along the world x axis, centred at x = y = 0, its
bottom at z = 0. A hand grasps it at a random position along its length (uniform on
[-10, 10] cm), approaching from either end (hand yaw 0 or 180 degrees, +-3 degrees jitter),
and lifts it by {LIFT_HEIGHT * 100:.0f} cm. Half of the grasps (in random order) are three-finger
pinches: the thumb tip on one long side face against the index and middle finger tips on the
other, at a random height; the other half are four-finger grasps that additionally lay the back
of the ring finger across the top face, 3.5-5 cm from the pinch along the box.

Labels (``target``: 1 = lifted, 0 = failed), ``backend="analytic"``
    Quasi-static equilibrium of the lifted box. The thumb presses with {GRIP_FORCE:.0f} N, the
    index and middle fingers with half of that each (fixed normal forces). Each fingertip is a
    soft-finger contact: tangential force f_t and torsion m about the contact normal obey the
    elliptic limit |f_t|^2 / mu^2 + m^2 / mu_t^2 <= f_n^2 with mu = {FRICTION} and torsional
    coefficient mu_t = {TORSIONAL_FRICTION * 1000:.0f} mm (a soft pad's patch torsion). The
    ring finger's back is a unilateral point contact pushing down with any force up to
    {RING_MAX_FORCE:.0f} N (Coulomb friction mu). A linear program (limit surfaces as
    circumscribed polytopes, 256 facets, < 1 % optimistic) finds the largest multiple
    ``capacity_ratio`` of the box's weight these contacts can hold. The lift succeeds iff
    capacity_ratio >= 1 + a/g = {REQUIRED_CAPACITY:.3f}, a = {LIFT_ACCELERATION:.2f} m/s^2 being
    the peak acceleration of the minimum-jerk lift. Gravity's torque about the pinch, m g times
    the lever arm between grasp and centre of mass, must be resisted by the pinch's torsion and
    the couple of the index and middle fingers -- possible only near the centre -- unless the
    ring finger presses on the top on the far side of the pinch from the centre of mass, where
    it levers the box up (paper Section 3.2.2).

Labels, ``backend="mujoco"``
    The same grasps are simulated in MuJoCo: a mocap-driven palm with slide-jointed fingertips
    (spheres, condim 4 with the same mu and mu_t, elliptic cones, impratio 10, time step
    0.5 ms) squeezed by force motors, a position-controlled ring finger whose force is limited
    to {RING_MAX_FORCE:.0f} N; squeeze for 0.3 s, lift by the minimum-jerk profile, hold 0.4 s.
    Success iff the box no longer touches the table and is tilted by less than 30 degrees.

Contacts (``contacts``, d = 6, world frame, metres)
    The box model (primary object) is sampled every ``point_spacing`` with outward normals; the
    hand model (secondary: fingertip spheres pressed 1 mm into the faces, the ring finger's
    capsule, the palm) every 3 mm; Gaussian noise ``noise`` / ``normal_noise`` on both. The
    contacts are the box points within ``contact_threshold`` (4 mm) of a hand point: patches
    on the two side faces (normals +-y) and, for four-finger grasps, a strip on the top
    (normal +z).

Frame metadata (``contacts.metadata``)
    Hand frame: ``origin`` (n, 3) the palm position and ``rotation`` (n, 3, 3) the palm
    orientation, world-from-hand, whose columns are the hand's x (along the box, towards the
    ring finger), y (from thumb to fingers) and z (up) axes, so that contacts in the hand frame
    are ``(p - origin) @ rotation``. Object frame: ``object_origin`` (n, 3) the mean of the box
    model's points (its centre of mass) and ``axis`` (n, 3) gravity (0, 0, -1), the remaining
    axes to be chosen from the contacts (paper Section 2.2).

Other keys
    ``target_names`` (["failed", "lifted"]), ``grasp_type`` ("pinch" / "four"),
    ``grasp_position`` (x of the pinch, metres), ``capacity_ratio``; ``scenes`` with
    ``return_scenes=True`` (per sample ``"primary"`` box cloud, ``"secondary"`` hand cloud,
    ``"origin"`` = object origin, ``"axis"``, ``"hand_origin"``, ``"hand_rotation"``);
    with ``backend="mujoco"`` also ``analytic_target``, ``sim_lift`` (m), ``sim_tilt`` (deg).

Difficulty (5-fold stratified CV, mean of 3 datasets of 60): majority 0.57, contact count only
0.69 (it tells the grasp types apart), count/mean/covariance summary with an RBF SVM 0.95 in the
object frame but 0.67 in the hand frame -- as in the paper, the object-relative frame is what
reveals where the grasp is relative to the centre of mass. The MuJoCo labels agree with the
analytic ones on 56 of 60 grasps (``compare_backends("lifting", 60, random_state=0)``; the four
disagreements have capacity ratios 0.99-1.19, i.e. lie at the boundary).

Limits
    Quasi-static: no finger compliance, fixed fingertip normal forces, no slip dynamics (the
    MuJoCo backend adds these). All grasps share one box, mass and material, as in the paper.
"""


def _rot_z(angle):
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def _sample_grasp(rng, grasp_type):
    """Random grasp: contact locations, palm pose and the contact model's parameters."""
    _, ly, lz = BOX_SIZE
    xg = rng.uniform(-0.10, 0.10)
    yaw = np.pi * rng.randint(2) + np.deg2rad(rng.uniform(-3.0, 3.0))
    rot = _rot_z(yaw)
    hx, hy = rot[:2, 0], rot[:2, 1]
    zp = rng.uniform(0.012, 0.028)
    spread = rng.uniform(0.018, 0.026)
    thumb_shift = rng.normal(scale=0.003)
    centre = np.array([xg, 0.0])

    def on_face(along, side):
        # Point on the line {centre + along*hx + s*hy} at the face y = side * ly / 2.
        base = centre + along * hx
        s = (side * ly / 2 - base[1]) / hy[1]
        return base + s * hy

    # The hand's y axis points from the thumb to the fingers; its sign in world y flips with yaw.
    thumb_side = -np.sign(hy[1])
    contacts = []
    p = on_face(thumb_shift, thumb_side)
    contacts.append(("thumb", np.r_[p, zp], np.array([0.0, -thumb_side, 0.0]), GRIP_FORCE))
    for name, along in (("index", -spread / 2), ("middle", spread / 2)):
        p = on_face(along, -thumb_side)
        contacts.append((name, np.r_[p, zp], np.array([0.0, thumb_side, 0.0]), GRIP_FORCE / 2))
    ring_offset = rng.uniform(0.035, 0.05)
    if grasp_type == "four":
        p = centre + ring_offset * hx
        contacts.append(("ring", np.r_[p, lz], np.array([0.0, 0.0, -1.0]), None))
    palm = np.r_[centre + 0.01 * hx, lz + 0.06]
    return {
        "grasp_type": grasp_type,
        "grasp_position": xg,
        "yaw": yaw,
        "rotation": rot,
        "palm": palm,
        "pinch_height": zp,
        "ring_offset": ring_offset,
        "contacts": contacts,
    }


def _tangent_basis(n):
    helper = np.array([0.0, 0.0, 1.0]) if abs(n[2]) < 0.9 else np.array([1.0, 0.0, 0.0])
    e1 = np.cross(n, helper)
    e1 /= np.linalg.norm(e1)
    return e1, np.cross(n, e1)


def _fibonacci_directions(k):
    i = np.arange(k) + 0.5
    phi = np.arccos(1 - 2 * i / k)
    theta = np.pi * (1 + 5**0.5) * i
    return np.column_stack([np.cos(theta) * np.sin(phi), np.sin(theta) * np.sin(phi), np.cos(phi)])


def lift_capacity(
    contacts,
    com,
    mass=BOX_MASS,
    *,
    friction=FRICTION,
    torsional_friction=TORSIONAL_FRICTION,
    max_support_force=RING_MAX_FORCE,
    n_facets=256,
):
    """Largest multiple of an object's weight that a set of grasp contacts can hold.

    Solves the quasi-static equilibrium of a grasped rigid object as a linear program.
    Contacts with a given normal force are soft fingers (tangential force and torsion bounded
    by the elliptic limit surface ``|f_t|^2 / mu^2 + m^2 / mu_t^2 <= f_n^2``, approximated by
    ``n_facets`` tangent planes); contacts without one are unilateral supports whose normal
    force may take any value in ``[0, max_support_force]`` (Coulomb friction, no torsion).

    Parameters
    ----------
    contacts : list of tuple (name, position, normal, normal_force)
        ``position`` (3,) on the object, ``normal`` (3,) the unit direction in which the
        contact pushes the object, ``normal_force`` in newtons or ``None`` for a support.
    com : array-like of shape (3,)
        Centre of mass.
    mass : float, default=0.5
        Object mass, kg.
    friction : float, default=0.6
        Coulomb friction coefficient.
    torsional_friction : float, default=0.004
        Torsional friction coefficient, metres.
    max_support_force : float, default=8.0
        Upper bound on the normal force of support contacts, newtons.
    n_facets : int, default=256
        Facets of the polytope replacing each limit surface.

    Returns
    -------
    float
        The largest ``alpha`` such that the contacts balance ``alpha`` times the weight (0 if
        not even that is possible, e.g. without contacts).

    Examples
    --------
    >>> import numpy as np
    >>> from skcontact.datasets._lifting import lift_capacity
    >>> pinch = [("a", np.array([0, -0.035, 0.02]), np.array([0, 1.0, 0]), 10.0),
    ...          ("b", np.array([0, 0.035, 0.02]), np.array([0, -1.0, 0]), 10.0)]
    >>> alpha = lift_capacity(pinch, [0, 0, 0.02], 1.0, friction=0.5, n_facets=1024)
    >>> round(alpha * 9.81, 1)  # 2 mu F
    10.0
    """
    com = np.asarray(com, dtype=np.float64)
    if not contacts:
        return 0.0
    dirs3 = _fibonacci_directions(n_facets)
    ang = 2 * np.pi * (np.arange(64) + 0.5) / 64
    dirs2 = np.column_stack([np.cos(ang), np.sin(ang)])
    # Variables: per contact [fn (supports only), t1, t2, m (fingers only)], then alpha.
    cols = []
    a_eq_f, a_eq_t = [], []
    rhs_f = np.zeros(3)
    rhs_t = np.zeros(3)
    a_ub_rows, b_ub = [], []
    bounds = []
    index = 0
    for _, pos, normal, fn in contacts:
        pos = np.asarray(pos, dtype=np.float64)
        n = np.asarray(normal, dtype=np.float64)
        n = n / np.linalg.norm(n)
        e1, e2 = _tangent_basis(n)
        r = pos - com
        local = []
        if fn is None:
            local.append(("fn", n))
        local += [("t", e1), ("t", e2)]
        if fn is not None:
            local.append(("m", n))
        start = index
        for kind, vec in local:
            if kind == "m":
                a_eq_f.append(np.zeros(3))
                a_eq_t.append(vec)
            else:
                a_eq_f.append(vec)
                a_eq_t.append(np.cross(r, vec))
            bounds.append((0.0, max_support_force) if kind == "fn" else (None, None))
            cols.append(kind)
            index += 1
        if fn is not None:
            # Fixed normal force: moves to the right-hand side of the equilibrium.
            rhs_f -= fn * n
            rhs_t -= fn * np.cross(r, n)
            scale = np.array([1 / friction, 1 / friction, 1 / torsional_friction])
            for d in dirs3:
                # d . (t1 / mu, t2 / mu, m / mu_t) <= fn: a tangent plane of the ellipsoid.
                a_ub_rows.append((start, d * scale))
                b_ub.append(fn)
        else:
            for d in dirs2:
                # d . (t1, t2) - mu fn <= 0
                a_ub_rows.append((start, np.r_[-friction, d]))
                b_ub.append(0.0)
    n_var = index + 1
    weight = mass * GRAVITY
    a_eq = np.zeros((6, n_var))
    a_eq[:3, :index] = np.array(a_eq_f).T
    a_eq[3:, :index] = np.array(a_eq_t).T
    a_eq[2, index] = -weight  # gravity alpha * m g along -z; its torque about the COM is zero
    b_eq = np.r_[rhs_f, rhs_t]
    a_ub = np.zeros((len(a_ub_rows), n_var))
    for k, (start, vals) in enumerate(a_ub_rows):
        a_ub[k, start : start + vals.size] = vals
    bounds.append((0.0, None))
    c = np.zeros(n_var)
    c[index] = -1.0
    res = linprog(c, A_ub=a_ub, b_ub=np.asarray(b_ub), A_eq=a_eq, b_eq=b_eq, bounds=bounds)
    if res.status != 0:
        return 0.0
    return float(res.x[index])


def _hand_cloud(grasp, spacing):
    parts = []
    for name, pos, normal, _ in grasp["contacts"]:
        if name == "ring":
            hy = grasp["rotation"][:, 1]
            centre = pos - normal * (RING_RADIUS - 0.001)
            parts.append(
                sample_capsule(
                    centre - hy * RING_LENGTH / 2,
                    centre + hy * RING_LENGTH / 2,
                    RING_RADIUS,
                    spacing,
                )
            )
        else:
            parts.append(
                sample_sphere(pos - normal * (FINGERTIP_RADIUS - 0.001), FINGERTIP_RADIUS, spacing)
            )
    palm = box(0.09, 0.08, 0.02).sample_surface(spacing)
    rot = grasp["rotation"]
    palm_pts = np.column_stack(
        [palm[:, :3] @ rot.T + grasp["palm"] - np.array([0, 0, 0.01]), palm[:, 3:] @ rot.T]
    )
    parts.append(palm_pts)
    return np.concatenate(parts)


@validate_params(
    {
        "n_samples": [_POSITIVE_INT],
        "backend": [_BACKEND],
        **_CLOUD_CONSTRAINTS,
    },
    prefer_skip_nested_validation=True,
)
def make_lifting(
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
):
    """Generate grasps along an elongated box, labelled by whether they lift it.

    Half of the grasps are three-finger pinches, half four-finger grasps that also press the
    back of the ring finger on the top face (paper Fig. 8), at random positions along a
    25 cm box. A grasp succeeds iff its contacts can hold the box's weight (and the lift's
    acceleration) by friction and torsion (``backend="analytic"``), or iff the lift succeeds
    in a MuJoCo simulation (``backend="mujoco"``). The full description of the physics and the
    frame metadata is in the returned ``DESCR``.

    Parameters
    ----------
    n_samples : int, default=60
        Number of grasps (half pinch, half four-finger; the odd one is a pinch).
    backend : {"analytic", "mujoco"}, default="analytic"
        Source of the labels; the grasps are the same for both (MuJoCo needs
        ``pip install skcontact[sim]``).
    random_state : int, RandomState instance or None, default=None
        Seed for the grasps and the sensor noise.
    return_X_y : bool, default=False
        Return ``(contacts, target)`` instead of a Bunch.
    return_scenes : bool, default=False
        Include the raw box and hand point clouds (``scenes``).
    point_spacing : float, default=0.005
        Sampling pitch of the box model, metres (the hand is sampled every 3 mm).
    noise : float, default=0.0005
        Standard deviation of the position noise, metres.
    normal_noise : float, default=0.05
        Standard deviation of the noise added to unit normals (then renormalised).
    contact_threshold : float, default=0.004
        Distance (metres) under which a box point counts as touching the hand.

    Returns
    -------
    data : Bunch
        ``contacts`` (ContactSets, d = 6, world frame; metadata ``origin`` and ``rotation``
        of the hand frame, ``object_origin`` and ``axis`` of the object frame), ``target``
        (1 = lifted), ``target_names``, ``grasp_type``, ``grasp_position``,
        ``capacity_ratio``, ``DESCR``; ``scenes`` with ``return_scenes=True``;
        ``analytic_target``, ``sim_lift``, ``sim_tilt`` with ``backend="mujoco"``.
    (contacts, target) : tuple
        With ``return_X_y=True``.

    See Also
    --------
    make_stacking : Block-stacking dataset.

    Examples
    --------
    >>> from skcontact.datasets import make_lifting
    >>> X, y = make_lifting(n_samples=4, random_state=0, return_X_y=True)
    >>> sorted(X.metadata)
    ['axis', 'object_origin', 'origin', 'rotation']
    """
    n_samples = int(n_samples)
    point_spacing = float(point_spacing)
    noise = float(noise)
    normal_noise = float(normal_noise)
    contact_threshold = float(contact_threshold)
    if backend == "mujoco":
        import_mujoco()
    rng = check_random_state(random_state)
    types = np.array(["pinch"] * ((n_samples + 1) // 2) + ["four"] * (n_samples // 2))
    types = types[rng.permutation(n_samples)]
    box_model = box(*BOX_SIZE).transformed(0.0, (0.0, 0.0, 0.0)).sample_surface(point_spacing)
    com = np.array([0.0, 0.0, BOX_SIZE[2] / 2])
    grasps, contacts, scenes = [], [], []
    obj_origins, hand_origins, rotations = [], [], []
    for t in types:
        g = _sample_grasp(rng, str(t))
        g["capacity"] = lift_capacity(g["contacts"], com)
        primary = add_noise(box_model, noise, normal_noise, rng)
        secondary = add_noise(_hand_cloud(g, 0.003), noise, normal_noise, rng)
        contacts.append(_detect_contacts(primary, secondary, contact_threshold))
        obj_origin = primary[:, :3].mean(axis=0)
        obj_origins.append(obj_origin)
        hand_origins.append(g["palm"])
        rotations.append(g["rotation"])
        grasps.append(g)
        if return_scenes:
            scenes.append(
                {
                    "primary": primary,
                    "secondary": secondary,
                    "origin": obj_origin,
                    "axis": GRAVITY_AXIS.copy(),
                    "hand_origin": g["palm"].copy(),
                    "hand_rotation": g["rotation"].copy(),
                }
            )
    capacity = np.array([g["capacity"] for g in grasps])
    analytic = (capacity >= REQUIRED_CAPACITY).astype(np.int64)
    extra = {
        "target_names": np.array(["failed", "lifted"]),
        "grasp_type": types,
        "grasp_position": np.array([g["grasp_position"] for g in grasps]),
        "capacity_ratio": capacity,
    }
    target = analytic
    if backend == "mujoco":
        sims = [simulate_lift(g, scene=LIFT_SCENE) for g in grasps]
        target = np.array([int(s["success"]) for s in sims], dtype=np.int64)
        extra["analytic_target"] = analytic
        extra["sim_lift"] = np.array([s["lift"] for s in sims])
        extra["sim_tilt"] = np.array([s["tilt"] for s in sims])
    if return_scenes:
        extra["scenes"] = scenes
    metadata = {
        "origin": np.asarray(hand_origins),
        "rotation": np.asarray(rotations),
        "object_origin": np.asarray(obj_origins),
        "axis": np.tile(GRAVITY_AXIS, (n_samples, 1)),
    }
    return _finish(contacts, metadata, target, extra, _DESCR, return_X_y)
