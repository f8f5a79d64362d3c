"""MuJoCo physics backend of the stacking and lifting datasets (optional ``sim`` extra).

The scenes are written as MJCF strings from the exact block geometry: boxes and cylinders as
MuJoCo primitives, other convex parts (triangular prisms) as convex meshes, and non-convex
blocks (L, arch) as unions of parts in one body. All simulations use elliptic friction cones,
a raised impedance ratio (``impratio=10``, which makes friction stiff enough to hold static
loads without creeping) and a 0.5 ms time step.

The backend knows nothing of the datasets that use it: the lifting scene's dimensions and
constants arrive as a :class:`LiftScene` built by :mod:`._lifting`, so the imports run one way
(the generators import the backend, never the reverse).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._optional import import_optional

__all__ = ["LiftScene", "import_mujoco", "simulate_lift", "simulate_placement"]

TIMESTEP = 0.0005
BLOCK_DENSITY = 600.0  # kg/m^3, wood
BLOCK_FRICTION = 0.6
#: A placement is stable if after the release the top block moved less than this (metres) ...
STABLE_DISPLACEMENT = 0.01
#: ... and turned less than this (degrees).
STABLE_ROTATION = 10.0
#: A lift succeeds if the box is off the table and tilted less than this (degrees).
MAX_LIFT_TILT = 30.0
#: Contact time constant (seconds) of the lifting scene.
CONTACT_TIMECONST = 0.004


@dataclass(frozen=True)
class LiftScene:
    """Dimensions and constants of the grasp-and-lift scene simulated by :func:`simulate_lift`.

    Parameters
    ----------
    box_size : tuple of float
        Edge lengths (x, y, z) of the lifted box, metres.
    box_mass : float
        Mass of the box, kg.
    friction : float
        Sliding friction coefficient of the fingers, the box and the table.
    torsional_friction : float
        Torsional friction coefficient (metres) of the fingers' contacts.
    fingertip_radius : float
        Radius of the spherical fingertips, metres.
    ring_radius : float
        Radius of the capsule that models the ring finger's back, metres.
    ring_length : float
        Length of that capsule, metres.
    ring_max_force : float
        Largest force the ring finger's servo exerts, newtons.
    lift_height : float
        How far the palm rises, metres.
    lift_duration : float
        Duration of the rise (minimum-jerk profile), seconds.
    """

    box_size: tuple
    box_mass: float
    friction: float
    torsional_friction: float
    fingertip_radius: float
    ring_radius: float
    ring_length: float
    ring_max_force: float
    lift_height: float
    lift_duration: float


def import_mujoco():
    """Import and return the ``mujoco`` module, with a helpful error if it is missing.

    Returns
    -------
    module
        The ``mujoco`` package.

    Raises
    ------
    ImportError
        If MuJoCo is not installed; the message names ``pip install skcontact[sim]``.
    """
    return import_optional("mujoco", extra="sim", purpose="The MuJoCo physics backend")


def _fmt(values):
    return " ".join(f"{float(v):.9g}" for v in np.ravel(values))


def _is_rectangle(poly):
    if poly.shape[0] != 4:
        return False
    e = np.roll(poly, -1, axis=0) - poly
    lengths = np.linalg.norm(e, axis=1)
    cos = np.abs(np.einsum("ij,ij->i", e, np.roll(e, -1, axis=0))) / (
        lengths * np.roll(lengths, -1)
    )
    return bool(np.all(cos < 1e-9))


def _part_geoms(part, origin, name, assets, attrs):
    """MJCF geom element(s) for one part, positions relative to ``origin`` (3,)."""
    zc = 0.5 * (part.z0 + part.z1) - origin[2]
    hz = 0.5 * (part.z1 - part.z0)
    if part.circle is not None:
        cx, cy, r = part.circle
        pos = [cx - origin[0], cy - origin[1], zc]
        return f'<geom name="{name}" type="cylinder" size="{_fmt([r, hz])}" pos="{_fmt(pos)}" {attrs}/>'
    poly = part.polygon
    if _is_rectangle(poly):
        centre = poly.mean(axis=0)
        e0 = poly[1] - poly[0]
        e1 = poly[2] - poly[1]
        yaw = np.arctan2(e0[1], e0[0])
        half = [np.linalg.norm(e0) / 2, np.linalg.norm(e1) / 2, hz]
        pos = [centre[0] - origin[0], centre[1] - origin[1], zc]
        quat = [np.cos(yaw / 2), 0.0, 0.0, np.sin(yaw / 2)]
        return (
            f'<geom name="{name}" type="box" size="{_fmt(half)}" pos="{_fmt(pos)}" '
            f'quat="{_fmt(quat)}" {attrs}/>'
        )
    verts = []
    for z in (part.z0, part.z1):
        for x, y in poly:
            verts.append([x - origin[0], y - origin[1], z - origin[2]])
    assets.append(f'<mesh name="{name}_mesh" vertex="{_fmt(verts)}"/>')
    return f'<geom name="{name}" type="mesh" mesh="{name}_mesh" {attrs}/>'


def _stacking_xml(top, bases, friction, density):
    assets, world = [], []
    attrs = f'friction="{friction} 0.005 0.0001" condim="3"'
    for i, b in enumerate(bases):
        for j, p in enumerate(b.parts):
            world.append(_part_geoms(p, np.zeros(3), f"base{i}_{j}", assets, attrs))
    com = top.center_of_mass()
    top_geoms = [
        _part_geoms(p, com, f"top_{j}", assets, f'{attrs} density="{density}"')
        for j, p in enumerate(top.parts)
    ]
    return f"""
<mujoco model="stacking">
  <option timestep="{TIMESTEP}" cone="elliptic" impratio="10" gravity="0 0 -9.81"/>
  <asset>{"".join(assets)}</asset>
  <worldbody>
    <geom name="table" type="plane" size="1 1 0.01" {attrs}/>
    {"".join(world)}
    <body name="top" pos="{_fmt(com)}">
      <freejoint name="top_free"/>
      {"".join(top_geoms)}
    </body>
  </worldbody>
</mujoco>"""


def _rotation_angle_deg(quat):
    w = min(1.0, abs(float(quat[0])) / max(np.linalg.norm(quat), 1e-12))
    return float(np.degrees(2 * np.arccos(w)))


def simulate_placement(
    top,
    bases,
    *,
    duration=1.5,
    friction=BLOCK_FRICTION,
    density=BLOCK_DENSITY,
    max_displacement=STABLE_DISPLACEMENT,
    max_rotation=STABLE_ROTATION,
):
    """Release a block resting on fixed supports in MuJoCo and report whether it stays.

    Parameters
    ----------
    top : Block
        The released block, in world coordinates (its bottom at the supports' height).
    bases : list of Block
        The supports, fixed to the world (a table plane lies at ``z = 0``).
    duration : float, default=1.5
        Simulated time in seconds.
    friction : float, default=0.6
        Sliding friction coefficient of all surfaces.
    density : float, default=600.0
        Density of the released block, kg/m^3.
    max_displacement : float, default=0.01
        Largest centre-of-mass displacement (metres) still counted as stable.
    max_rotation : float, default=10.0
        Largest rotation (degrees) still counted as stable.

    Returns
    -------
    dict
        ``stable`` (bool), ``displacement`` (metres), ``rotation`` (degrees).

    Examples
    --------
    >>> from skcontact._geometry import box
    >>> from skcontact.datasets._mujoco import simulate_placement
    >>> base = box(0.04, 0.04, 0.03)
    >>> top = box(0.04, 0.04, 0.02).transformed(0.0, (0.0, 0.0, 0.03))
    >>> simulate_placement(top, [base], duration=0.5)["stable"]  # doctest: +SKIP
    True
    """
    mujoco = import_mujoco()
    model = mujoco.MjModel.from_xml_string(_stacking_xml(top, bases, friction, density))
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    start = data.qpos[:3].copy()
    for _ in range(round(duration / TIMESTEP)):
        mujoco.mj_step(model, data)
    displacement = float(np.linalg.norm(data.qpos[:3] - start))
    rotation = _rotation_angle_deg(data.qpos[3:7])
    return {
        "stable": bool(displacement < max_displacement and rotation < max_rotation),
        "displacement": displacement,
        "rotation": rotation,
    }


def _lift_xml(grasp, scene):
    rot = grasp["rotation"]
    palm = grasp["palm"]
    yaw = grasp["yaw"]
    quat = [np.cos(yaw / 2), 0.0, 0.0, np.sin(yaw / 2)]
    # Stiff contacts (time constant 4 ms, critically damped): about 1 mm of indentation
    # under the grip force.
    fr = (
        f'friction="{scene.friction} {scene.torsional_friction} 0.0001" condim="4" '
        f'solref="{CONTACT_TIMECONST} 1"'
    )
    bodies, actuators = [], []
    for name, pos, normal, _ in grasp["contacts"]:
        axis_local = rot.T @ normal
        if name == "ring":
            centre = pos - normal * scene.ring_radius
            local = rot.T @ (centre - palm)
            half = scene.ring_length / 2
            bodies.append(
                f'<body name="{name}" pos="{_fmt(local)}" gravcomp="1">'
                f'<joint name="{name}_j" type="slide" axis="0 0 1" damping="20" '
                f'limited="true" range="-0.02 0.02"/>'
                f'<geom type="capsule" fromto="0 {-half} 0 0 {half} 0" size="{scene.ring_radius}" '
                f'mass="0.1" {fr}/></body>'
            )
            actuators.append(
                f'<position joint="{name}_j" kp="3000" forcelimited="true" '
                f'forcerange="{-scene.ring_max_force} {scene.ring_max_force}"/>'
            )
        else:
            centre = pos - normal * scene.fingertip_radius
            local = rot.T @ (centre - palm)
            bodies.append(
                f'<body name="{name}" pos="{_fmt(local)}" gravcomp="1">'
                f'<joint name="{name}_j" type="slide" axis="{_fmt(axis_local)}" damping="5" '
                f'limited="true" range="-0.01 0.01"/>'
                f'<geom type="sphere" size="{scene.fingertip_radius}" mass="0.1" {fr}/></body>'
            )
            actuators.append(f'<motor name="{name}_m" joint="{name}_j" gear="1"/>')
    lx, ly, lz = scene.box_size
    return f"""
<mujoco model="lifting">
  <option timestep="{TIMESTEP}" cone="elliptic" impratio="10" gravity="0 0 -9.81"/>
  <worldbody>
    <geom name="table" type="plane" size="1 1 0.01" friction="{scene.friction} 0.005 0.0001"
          solref="{CONTACT_TIMECONST} 1"/>
    <body name="box" pos="0 0 {lz / 2}">
      <freejoint/>
      <geom name="box" type="box" size="{lx / 2} {ly / 2} {lz / 2}" mass="{scene.box_mass}" {fr}/>
    </body>
    <body name="palm_target" mocap="true" pos="{_fmt(palm)}" quat="{_fmt(quat)}"/>
    <body name="palm" pos="{_fmt(palm)}" quat="{_fmt(quat)}" gravcomp="1">
      <freejoint/>
      <inertial pos="0 0 0" mass="2" diaginertia="0.05 0.05 0.05"/>
      {"".join(bodies)}
    </body>
  </worldbody>
  <equality><weld body1="palm" body2="palm_target" solref="0.005 1"/></equality>
  <actuator>{"".join(actuators)}</actuator>
</mujoco>"""


def simulate_lift(grasp, *, scene, squeeze_time=0.3, hold_time=0.4, max_tilt=MAX_LIFT_TILT):
    """Simulate one grasp-and-lift of the box of :func:`make_lifting` in MuJoCo.

    The palm is a heavy free body welded to a mocap target (a mocap body itself has no
    velocity, so friction against its children would not act); the thumb, index and middle fingertips are spheres on slide
    joints pushed towards the box by force motors (ramping to their grip forces during
    ``squeeze_time``); the ring finger's back (four-finger grasps) is a capsule held at its
    place by a stiff position servo whose force is limited. The palm then rises 13 cm along a
    minimum-jerk profile in 1 s and holds for ``hold_time``.

    Parameters
    ----------
    grasp : dict
        A grasp as drawn by :func:`make_lifting` (internal format: ``contacts``, ``palm``,
        ``rotation``, ``yaw``).
    scene : LiftScene
        The box, the fingers and the lift (``skcontact.datasets._lifting.LIFT_SCENE`` for
        :func:`make_lifting`'s scene).
    squeeze_time : float, default=0.3
        Duration of the squeeze before lifting, seconds.
    hold_time : float, default=0.4
        Duration of the hold after lifting, seconds.
    max_tilt : float, default=30.0
        Largest tilt of the box (degrees between its vertical axis and the world's) still
        counted as a success.

    Returns
    -------
    dict
        ``success`` (bool), ``lift`` (rise of the box's centre, metres), ``tilt`` (degrees),
        ``touching_table`` (bool).
    """
    mujoco = import_mujoco()
    model = mujoco.MjModel.from_xml_string(_lift_xml(grasp, scene))
    data = mujoco.MjData(model)
    forces = np.array([f if f is not None else 0.0 for _, _, _, f in grasp["contacts"]])
    motor = np.array([f is not None for _, _, _, f in grasp["contacts"]])
    palm0 = np.asarray(grasp["palm"], dtype=np.float64).copy()
    mujoco.mj_forward(model, data)
    z0 = float(data.qpos[2])
    n_squeeze = round(squeeze_time / TIMESTEP)
    n_lift = round(scene.lift_duration / TIMESTEP)
    n_hold = round(hold_time / TIMESTEP)
    for k in range(n_squeeze + n_lift + n_hold):
        t = k * TIMESTEP
        ramp = min(1.0, t / (0.7 * squeeze_time))
        data.ctrl[:] = np.where(motor, ramp * forces, 0.0)
        s = min(max((t - squeeze_time) / scene.lift_duration, 0.0), 1.0)
        data.mocap_pos[0] = palm0 + np.array(
            [0.0, 0.0, scene.lift_height * (10 * s**3 - 15 * s**4 + 6 * s**5)]
        )
        mujoco.mj_step(model, data)
    box_geom = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, "box")
    table = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, "table")
    touching = any(
        {int(data.contact[i].geom1), int(data.contact[i].geom2)} == {box_geom, table}
        for i in range(data.ncon)
    )
    q = data.qpos[3:7]
    rz = 1 - 2 * (q[1] ** 2 + q[2] ** 2)  # world z component of the box's z axis
    tilt = float(np.degrees(np.arccos(np.clip(rz, -1.0, 1.0))))
    lift = float(data.qpos[2] - z0)
    return {
        "success": bool(not touching and tilt < max_tilt),
        "lift": lift,
        "tilt": tilt,
        "touching_table": bool(touching),
    }
