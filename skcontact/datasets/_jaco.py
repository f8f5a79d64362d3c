"""Grasps of a third-party robot hand (the Kinova Jaco three-finger hand of dm-control) in MuJoCo.

The scene is composed with ``dm_control.mjcf``: the hand (``kinova.JacoHand``) on a wrist
driven by three stiff position-controlled slide joints (a dynamic hand, so that friction
carries the object when it moves), and one object, a free body made of primitive geoms (or two, for the compound
shapes). A trial places the open hand on an approach pose, closes the fingers with the
hand's own velocity actuators while the object is held in place by a weld constraint (as a
static auto-grasp), reads the hand-object contacts from ``data.contact``, then releases the
object under gravity and lifts and shakes the hand. The label is whether the object is still
held at the end.

The object catalogue and the mjcf object bodies live in :mod:`._jaco_objects` (its names are
re-exported here), the cached data set generator :func:`make_hand_grasping` in
:mod:`._hand_grasping`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from sklearn.utils import check_random_state

from ._jaco_objects import (
    HAND_OBJECTS,
    HELD_OUT_OBJECTS,
    TRAINING_OBJECTS,
    _add_object,
    _check_object,
    _dm_control,
    _mujoco,
)

__all__ = [
    "HAND_OBJECTS",
    "HELD_OUT_OBJECTS",
    "TRAINING_OBJECTS",
    "ClosedGrasp",
    "GraspApproach",
    "JacoGraspScene",
]

#: Simulation settings (a coarse, still stable step: a trial is at most 460 steps).
TIMESTEP = 0.005
CLOSE_TIME = 1.2  # s of finger closing at most (it stops early when every finger has stalled)
LIFT_TIME = 0.3  # s to raise the wrist by LIFT_HEIGHT
LIFT_HEIGHT = 0.10
SHAKE_TIME = 0.6  # s of shaking: SHAKE_AMPLITUDE m along x and y at SHAKE_FREQUENCY Hz
SHAKE_AMPLITUDE = 0.02
SHAKE_FREQUENCY = 2.5
HOLD_TIME = 0.2
WRIST_KP = 4000.0  # N/m of the wrist's position servos (sag under the hand's weight: 2 mm)
WRIST_DAMPING = 120.0  # N s/m, close to critical damping
CLOSE_SPEED = 3.0  # rad/s commanded to every finger (the actuators saturate at 1 N m)
FRICTION = 0.6  # sliding friction of the object (the hand's geoms use MuJoCo's default 1)
#: Label rule: held iff, at the end, the object's centre moved less than this (metres) in the
#: palm frame since the end of closing, and it still touches the hand.
HELD_TOLERANCE = 0.03


@dataclass(frozen=True)
class GraspApproach:
    """One approach pose of the open hand relative to the object's centre (world frame).

    Parameters
    ----------
    direction : ndarray of shape (3,)
        Unit approach direction (from the hand towards the object).
    roll : float
        Rotation of the hand about the approach direction, radians.
    offset : ndarray of shape (3,)
        Lateral offset of the aim point from the object's centre (orthogonal to
        ``direction``), metres.
    depth : float
        How far past the object's surface along ``direction`` the palm frame's origin (the
        hand's grip site, between the open fingertips) is placed, metres; the hand is then
        backed off until it does not penetrate the object.

    Examples
    --------
    >>> import numpy as np
    >>> from skcontact.datasets import GraspApproach
    >>> GraspApproach(np.array([0.0, 0.0, -1.0]), 0.0, np.zeros(3), 0.02).depth
    0.02
    """

    direction: np.ndarray
    roll: float
    offset: np.ndarray
    depth: float

    def as_array(self):
        """The approach as a flat array.

        Returns
        -------
        ndarray of shape (8,)
            ``[direction (3), roll, offset (3), depth]``.
        """
        return np.r_[self.direction, self.roll, self.offset, self.depth]

    @classmethod
    def from_array(cls, values):
        """Inverse of :meth:`as_array`.

        Parameters
        ----------
        values : array-like of shape (8,)
            ``[direction (3), roll, offset (3), depth]``.

        Returns
        -------
        GraspApproach
            The approach.
        """
        v = np.asarray(values, dtype=np.float64)
        if v.shape != (8,):
            raise ValueError(f"A grasp approach array has shape (8,), got {v.shape}.")
        return cls(v[:3].copy(), float(v[3]), v[4:7].copy(), float(v[7]))


@dataclass
class ClosedGrasp:
    """The state of a trial at the end of finger closing.

    Parameters
    ----------
    contacts : ndarray of shape (n_contacts, 6)
        Contact positions on the object's surface and outward object normals, palm frame.
    forces : ndarray of shape (n_contacts,)
        Normal contact forces, newtons.
    geoms : list of (str, str)
        ``(hand geom, object geom)`` names of every contact.
    center_of_mass : ndarray of shape (3,)
        The object's centre of mass in the palm frame.
    max_radius : float
        Largest distance from the centre of mass to the object's surface (for the epsilon
        quality's torque scale).
    palm_position, palm_rotation : ndarray of shape (3,) and (3, 3)
        The palm frame in the world (rotation: world-from-palm, axes as columns; the third
        axis is the approach direction).
    state : ndarray
        The full physics state (``mjSTATE_INTEGRATION``), to replay the lift.
    approach : GraspApproach
        The approach that was closed.
    mount : tuple of ndarray
        Position and quaternion of the hand on the wrist (model parameters of the trial).
    """

    contacts: np.ndarray
    forces: np.ndarray
    geoms: list
    center_of_mass: np.ndarray
    max_radius: float
    palm_position: np.ndarray
    palm_rotation: np.ndarray
    state: np.ndarray
    approach: GraspApproach
    mount: tuple = None


def _rotation_from_direction(direction, roll):
    """World-from-palm rotation whose third column is ``direction``, rolled by ``roll``."""
    z = direction / np.linalg.norm(direction)
    helper = np.array([1.0, 0.0, 0.0]) if abs(z[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    x = np.cross(helper, z)
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    c, s = np.cos(roll), np.sin(roll)
    return np.column_stack([c * x + s * y, -s * x + c * y, z])


class JacoGraspScene:
    """A MuJoCo scene of the Kinova Jaco hand (dm-control) and one object, for grasp trials.

    The model is composed once per object with ``dm_control.mjcf`` and reused for every
    trial; every trial starts from the same reset state, so a trial is a deterministic
    function of its :class:`GraspApproach`.

    Parameters
    ----------
    object_name : str
        A key of :data:`HAND_OBJECTS`.
    friction : float, default=FRICTION
        Sliding friction coefficient of the object's geoms.

    Attributes
    ----------
    physics : dm_control.mjcf.Physics
        The compiled scene.
    object_geoms : list of int
        Geom ids of the object.
    hand_geoms : list of int
        Geom ids of the hand.
    center_of_mass : ndarray of shape (3,)
        The object's centre of mass (world frame, at rest).
    max_radius : float
        Largest distance from the centre of mass to the object's surface.
    half_extent : float
        Radius scale of the approach offsets (from the geoms' bounding spheres).

    Examples
    --------
    >>> from skcontact.datasets import JacoGraspScene
    >>> scene = JacoGraspScene("box_small")
    >>> approach = scene.sample_approaches(1, random_state=0)[0]
    >>> closed = scene.close(approach)
    >>> closed.contacts.shape[1], isinstance(scene.lift(closed), bool)
    (6, True)
    """

    def __init__(self, object_name, *, friction=FRICTION):
        self.object_name = _check_object(object_name)
        self.friction = float(friction)
        mujoco = _mujoco()
        mjcf, kinova = _dm_control()
        shape, dims, mass = HAND_OBJECTS[object_name]
        self.shape, self.dims, self.mass = shape, dims, mass
        root = mjcf.RootElement(model=f"jaco_{object_name}")
        root.option.timestep = TIMESTEP
        root.option.gravity = [0.0, 0.0, 0.0]
        hand = kinova.JacoHand()
        root.option.integrator = "implicitfast"  # the stiff, damped wrist drive stays stable
        lift = root.worldbody.add("body", name="wrist_base")
        lift.add("inertial", pos=[0, 0, 0], mass=0.5, diaginertia=[1e-3, 1e-3, 1e-3])
        for axis, name in zip(np.eye(3), "xyz", strict=True):
            lift.add("joint", name=f"wrist_{name}", type="slide", axis=axis, damping=WRIST_DAMPING)
            root.actuator.add(
                "position",
                name=f"wrist_{name}",
                joint=f"wrist_{name}",
                kp=WRIST_KP,
                ctrlrange=[-1, 1],
                ctrllimited=True,
            )
        mount = lift.add("site", name="mount")
        mount.attach(hand.mjcf_model)
        body = root.worldbody.add("body", name="object")
        body.add("freejoint", name="object_joint")
        _add_object(body, shape, dims, mass, self.friction)
        root.equality.add("weld", name="hold_object", body1="object")
        self.physics = mjcf.Physics.from_mjcf_model(root)
        self._mujoco = mujoco
        m, d = self.physics.model.ptr, self.physics.data.ptr
        self._m, self._d = m, d
        obj_body = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "object")
        self._object_body = obj_body
        self.object_geoms = [g for g in range(m.ngeom) if m.geom_bodyid[g] == obj_body]
        self.hand_geoms = [g for g in range(m.ngeom) if m.geom_bodyid[g] != obj_body]
        self._site = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, "jaco_hand/gripsite")
        self._finger_qpos = [
            int(m.jnt_qposadr[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, f"jaco_hand/{j}")])
            for j in ("finger_1", "finger_2", "finger_3")
        ]
        self._finger_dofs = [
            int(m.jnt_dofadr[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, f"jaco_hand/{j}")])
            for j in ("finger_1", "finger_2", "finger_3")
        ]
        finger_joint = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, "jaco_hand/finger_1")
        self._open_angle = float(m.jnt_range[finger_joint, 0])
        self._state_spec = mujoco.mjtState.mjSTATE_INTEGRATION
        mujoco.mj_resetData(m, d)
        mujoco.mj_forward(m, d)
        # the attachment frame of the hand: its model pose is set per trial
        self._mount = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "jaco_hand/")
        self._finger_act = [
            mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_ACTUATOR, f"jaco_hand/{j}")
            for j in ("finger_1", "finger_2", "finger_3")
        ]
        self._wrist_act = [
            mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_ACTUATOR, f"wrist_{a}") for a in "xyz"
        ]
        self._mount_pose = (m.body_pos[self._mount].copy(), m.body_quat[self._mount].copy())
        # grip site relative to the hand's frame (identity pose): the palm frame
        self._site_offset = d.site_xpos[self._site].copy()
        self._site_rot = d.site_xmat[self._site].reshape(3, 3).copy()
        self.center_of_mass = d.xipos[obj_body].copy()
        self.max_radius = self._max_radius()
        self.half_extent = self._half_extent()

    # ------------------------------------------------------------------ geometry

    def _surface_distance(self, origin, direction):
        """Distance along ``direction`` from ``origin`` to the object (inf when missed)."""
        best = np.inf
        for g in self.object_geoms:
            d = self._ray_geom(g, origin, direction)
            best = min(best, d)
        return best

    def _ray_geom(self, g, origin, direction):
        mujoco = self._mujoco
        d = self._d
        dist = mujoco.mju_rayGeom(
            d.geom_xpos[g],
            d.geom_xmat[g],
            self._m.geom_size[g],
            np.asarray(origin, dtype=np.float64),
            np.asarray(direction, dtype=np.float64),
            int(self._m.geom_type[g]),
        )
        return np.inf if dist < 0 else float(dist)

    def _max_radius(self):
        """Largest distance from the centre of mass to the surface, by rays on a sphere."""
        rng = np.random.default_rng(0)
        dirs = rng.normal(size=(400, 3))
        dirs /= np.linalg.norm(dirs, axis=1, keepdims=True)
        far = 1.0
        best = 0.0
        for u in dirs:
            origin = self.center_of_mass + far * u
            hit = min(self._ray_geom(g, origin, -u) for g in self.object_geoms)
            if np.isfinite(hit):
                best = max(best, far - hit)
        return float(best)

    # ------------------------------------------------------------------ trials

    def sample_approaches(self, n, random_state=None):
        """Random approach poses around the object.

        Directions are uniform on the sphere, the roll uniform in [0, 2 pi), the lateral
        offset uniform on a disc of radius 0.6 times the object's largest half-extent
        orthogonal to the direction (so some aims miss the centre), the depth uniform in
        [0, 0.05] m.

        Parameters
        ----------
        n : int
            Number of approaches.
        random_state : int, RandomState instance or None, default=None
            Seed.

        Returns
        -------
        list of GraspApproach
            The approaches.
        """
        rng = check_random_state(random_state)
        half = self.half_extent
        out = []
        for _ in range(int(n)):
            u = rng.normal(size=3)
            u /= np.linalg.norm(u)
            roll = rng.uniform(0.0, 2.0 * np.pi)
            r = 0.6 * half * np.sqrt(rng.uniform())
            phi = rng.uniform(0.0, 2.0 * np.pi)
            R = _rotation_from_direction(u, 0.0)
            offset = r * (np.cos(phi) * R[:, 0] + np.sin(phi) * R[:, 1])
            depth = rng.uniform(0.0, 0.05)
            out.append(GraspApproach(-u, float(roll), offset, float(depth)))
        return out

    def _half_extent(self):
        d = self._d
        m = self._m
        return float(
            max(
                np.linalg.norm(d.geom_xpos[g] - self.center_of_mass) + m.geom_rbound[g] * 0.6
                for g in self.object_geoms
            )
        )

    def _reset(self):
        mujoco = self._mujoco
        m, d = self._m, self._d
        # the hand's pose on the wrist is a model parameter: restore it so that no trial
        # depends on the one before
        m.body_pos[self._mount], m.body_quat[self._mount] = self._mount_pose
        mujoco.mj_resetData(m, d)
        for a in self._finger_qpos:
            d.qpos[a] = self._open_angle
        d.eq_active[:] = 1
        m.opt.gravity[:] = 0.0
        mujoco.mj_forward(m, d)  # object poses for the placement rays

    def _place(self, approach):
        """Set the wrist so the palm frame sits on the approach pose, backed off if needed."""
        mujoco = self._mujoco
        m, d = self._m, self._d
        u = np.asarray(approach.direction, dtype=np.float64)
        u = u / np.linalg.norm(u)
        R_palm = _rotation_from_direction(u, approach.roll)
        aim = self.center_of_mass + np.asarray(approach.offset, dtype=np.float64)
        hit = self._surface_distance(aim - u, u)
        surface = aim - u + (hit if np.isfinite(hit) else 1.0) * u
        target = surface + approach.depth * u
        R_wrist = R_palm @ self._site_rot.T
        quat = np.empty(4)
        mujoco.mju_mat2Quat(quat, R_wrist.ravel())
        m.body_quat[self._mount] = quat
        for _ in range(60):  # back off in 2 mm steps until the open hand is clear
            m.body_pos[self._mount] = target - R_wrist @ self._site_offset
            mujoco.mj_forward(m, d)
            if not self._touching(max_dist=0.0):
                break
            target = target - 0.002 * u
        return R_palm

    def _touching(self, max_dist=0.0):
        d = self._d
        obj = set(self.object_geoms)
        for i in range(d.ncon):
            c = d.contact[i]
            if (c.geom1 in obj) != (c.geom2 in obj) and c.dist < max_dist:
                return True
        return False

    def _palm_pose(self):
        d = self._d
        return d.site_xpos[self._site].copy(), d.site_xmat[self._site].reshape(3, 3).copy()

    def _read_contacts(self):
        mujoco = self._mujoco
        m, d = self._m, self._d
        obj = set(self.object_geoms)
        p0, R = self._palm_pose()
        rows, forces, names = [], [], []
        wrench = np.zeros(6)
        for i in range(d.ncon):
            c = d.contact[i]
            g1, g2 = int(c.geom1), int(c.geom2)
            if (g1 in obj) == (g2 in obj):
                continue
            normal = np.array(c.frame[:3])  # from geom1 to geom2
            if g2 in obj:
                normal = -normal  # outward from the object: towards the hand
                hand_g, obj_g = g1, g2
            else:
                hand_g, obj_g = g2, g1
            # contact.pos is midway between the surfaces; move to the object's surface
            point = np.array(c.pos) - 0.5 * float(c.dist) * normal
            mujoco.mj_contactForce(m, d, i, wrench)
            rows.append(np.r_[(point - p0) @ R, normal @ R])
            forces.append(float(wrench[0]))
            names.append(
                (
                    mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_GEOM, hand_g),
                    mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_GEOM, obj_g),
                )
            )
        contacts = np.array(rows, dtype=np.float64).reshape(-1, 6)
        return contacts, np.array(forces, dtype=np.float64), names

    def close(self, approach):
        """Place the open hand on ``approach`` and close the fingers on the welded object.

        Parameters
        ----------
        approach : GraspApproach
            The approach pose.

        Returns
        -------
        ClosedGrasp
            Contacts (palm frame), forces and the state at the end of closing.
        """
        mujoco = self._mujoco
        m, d = self._m, self._d
        self._reset()
        self._place(approach)
        d.ctrl[self._finger_act] = CLOSE_SPEED
        d.ctrl[self._wrist_act] = 0.0
        dofs = self._finger_dofs
        for k in range(round(CLOSE_TIME / TIMESTEP)):
            mujoco.mj_step(m, d)
            # every finger stalled (on the object or at its joint limit): closing is over
            if k >= 40 and k % 5 == 0 and np.all(np.abs(d.qvel[dofs]) < 0.02):
                break
        mujoco.mj_forward(m, d)
        contacts, forces, names = self._read_contacts()
        p0, R = self._palm_pose()
        com = (d.xipos[self._object_body] - p0) @ R
        state = np.empty(mujoco.mj_stateSize(m, self._state_spec))
        mujoco.mj_getState(m, d, state, self._state_spec)
        mount = (m.body_pos[self._mount].copy(), m.body_quat[self._mount].copy())
        return ClosedGrasp(
            contacts, forces, names, com, self.max_radius, p0, R, state, approach, mount
        )

    def lift(self, closed, *, return_trace=False):
        """Release the object under gravity, lift and shake the hand, and tell if it is held.

        Label rule: the object is held iff at the end its centre moved less than
        :data:`HELD_TOLERANCE` (3 cm) in the palm frame since the end of closing and it still
        touches the hand.

        Parameters
        ----------
        closed : ClosedGrasp
            The result of :meth:`close` on this scene.
        return_trace : bool, default=False
            Also return the object's palm-frame displacement at every step.

        Returns
        -------
        held : bool
            The label.
        trace : ndarray of shape (n_steps,)
            Only with ``return_trace``.
        """
        mujoco = self._mujoco
        m, d = self._m, self._d
        mujoco.mj_setState(m, d, closed.state, self._state_spec)
        m.body_pos[self._mount], m.body_quat[self._mount] = closed.mount
        d.ctrl[self._finger_act] = CLOSE_SPEED
        d.eq_active[:] = 0
        m.opt.gravity[:] = (0.0, 0.0, -9.81)
        mujoco.mj_forward(m, d)

        def rel():
            p0, R = self._palm_pose()
            return (d.xipos[self._object_body] - p0) @ R

        ref = rel()
        n_lift = round(LIFT_TIME / TIMESTEP)
        n_shake = round(SHAKE_TIME / TIMESTEP)
        n_hold = round(HOLD_TIME / TIMESTEP)
        trace = []
        for k in range(n_lift + n_shake + n_hold):
            t = k * TIMESTEP
            if k < n_lift:
                s = (k + 1) / n_lift
                pos = np.array([0.0, 0.0, LIFT_HEIGHT * (3 * s**2 - 2 * s**3)])
            elif k < n_lift + n_shake:
                w = 2.0 * np.pi * SHAKE_FREQUENCY * (t - LIFT_TIME)
                pos = np.array(
                    [
                        SHAKE_AMPLITUDE * np.sin(w),
                        SHAKE_AMPLITUDE * np.sin(2 * w),
                        LIFT_HEIGHT,
                    ]
                )
            else:
                pos = np.array([0.0, 0.0, LIFT_HEIGHT])
            d.ctrl[self._wrist_act] = pos
            mujoco.mj_step(m, d)
            if return_trace:
                trace.append(float(np.linalg.norm(rel() - ref)))
        mujoco.mj_forward(m, d)
        moved = float(np.linalg.norm(rel() - ref))
        held = bool(moved < HELD_TOLERANCE and self._touching(max_dist=0.001))
        m.opt.gravity[:] = 0.0
        if return_trace:
            return held, np.array(trace)
        return held

    def trial(self, approach):
        """:meth:`close` then :meth:`lift`.

        Parameters
        ----------
        approach : GraspApproach
            The approach pose.

        Returns
        -------
        closed : ClosedGrasp
            The state at the end of closing.
        held : bool
            The label.
        """
        closed = self.close(approach)
        return closed, self.lift(closed)
