"""Contacts from a live MuJoCo simulation (``pip install skcontact[sim]``).

Conventions
-----------
MuJoCo stores each contact with a frame whose first row ``contact.frame[:3]`` is the contact
normal pointing from ``geom1`` to ``geom2``. skcontact reports every contact from the point of
view of ``body_a``:

* the **normal points out of body_a** (towards the other body): ``+frame[:3]`` when body_a
  owns ``geom1``, ``-frame[:3]`` when it owns ``geom2``;
* the **force** (optional) is the contact force **exerted on body_a** by the other body, in
  world coordinates: :func:`mujoco.mj_contactForce` gives the force of ``geom1`` on ``geom2``
  in the contact frame; it is rotated to the world frame (``frame.reshape(3, 3).T @ f``) and
  negated when body_a owns ``geom1``. For a body resting on a support the forces point up
  (against the outward normals) and sum to its weight.

Positions are the world-frame contact points ``contact.pos`` (midway between the two surfaces).
"""

from __future__ import annotations

import numbers
from collections.abc import Sequence

import numpy as np

from .._contact_sets import ContactSets
from .._optional import import_optional

__all__ = ["contacts_from_mujoco", "record_contacts"]


def _import_mujoco():
    return import_optional("mujoco", extra="sim", purpose="Reading contacts from MuJoCo")


def _body_id(mujoco, model, body, role):
    if isinstance(body, str):
        idx = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, body)
        if idx < 0:
            names = [model.body(i).name for i in range(model.nbody)]
            shown = ", ".join(repr(nm) for nm in names[:20]) + (" ..." if len(names) > 20 else "")
            raise ValueError(f"{role}: the model has no body named {body!r}; bodies: {shown}.")
        return int(idx)
    if isinstance(body, numbers.Integral) and not isinstance(body, bool):
        if not 0 <= int(body) < model.nbody:
            raise ValueError(
                f"{role}: body id {int(body)} is out of range (the model has {model.nbody} "
                "bodies, ids 0..nbody-1)."
            )
        return int(body)
    raise TypeError(f"{role} must be a body name or id (or a list of them), got {body!r}.")


def _body_mask(mujoco, model, bodies, subtree, role):
    """Boolean mask over model bodies selected by ``bodies`` (one or several names/ids)."""
    if isinstance(bodies, str) or not isinstance(bodies, Sequence | np.ndarray):
        bodies = [bodies]
    if len(bodies) == 0:
        raise ValueError(f"{role} must name at least one body.")
    ids = [_body_id(mujoco, model, b, role) for b in bodies]
    mask = np.zeros(model.nbody, dtype=bool)
    mask[ids] = True
    if subtree:
        parent = np.asarray(model.body_parentid)
        # Bodies are numbered so that parents precede children: one forward pass suffices.
        for b in range(1, model.nbody):
            if mask[parent[b]]:
                mask[b] = True
    return mask, ids


def _contacts(mujoco, model, data, mask_a, mask_b, forces, include_inactive):
    ncon = int(data.ncon)
    width = 9 if forces else 6
    if ncon == 0:
        return np.empty((0, width))
    con = data.contact
    g1 = np.asarray(con.geom1[:ncon])
    g2 = np.asarray(con.geom2[:ncon])
    valid = (g1 >= 0) & (g2 >= 0)  # flex contacts have no geom on one side
    b1 = np.where(valid, np.asarray(model.geom_bodyid)[np.maximum(g1, 0)], -1)
    b2 = np.where(valid, np.asarray(model.geom_bodyid)[np.maximum(g2, 0)], -1)
    in_a1 = valid & mask_a[b1]
    in_a2 = valid & mask_a[b2]
    in_b1 = valid & mask_b[b1]
    in_b2 = valid & mask_b[b2]
    a_is_1 = in_a1 & in_b2 & ~in_a2
    a_is_2 = in_a2 & in_b1 & ~in_a1
    keep = a_is_1 | a_is_2
    if not include_inactive:
        keep &= np.asarray(con.efc_address[:ncon]) >= 0
    idx = np.flatnonzero(keep)
    sign = np.where(a_is_1[idx], 1.0, -1.0)
    frames = np.asarray(con.frame[:ncon])[idx].reshape(-1, 3, 3)
    out = np.empty((idx.size, width))
    out[:, :3] = np.asarray(con.pos[:ncon])[idx]
    out[:, 3:6] = sign[:, None] * frames[:, 0, :]
    if forces:
        wrench = np.zeros(6)
        for row, i in enumerate(idx):
            mujoco.mj_contactForce(model, data, int(i), wrench)
            # Force of geom1 on geom2, contact frame -> world; negate when body_a is geom1.
            out[row, 6:9] = -sign[row] * (frames[row].T @ wrench[:3])
    return out


def contacts_from_mujoco(
    model, data, body_a, body_b=None, *, forces=False, subtree=False, include_inactive=False
):
    """Contacts between two bodies (or one body and everything else) in a MuJoCo state.

    Reads ``data.contact[:data.ncon]`` after :func:`mujoco.mj_forward` or
    :func:`mujoco.mj_step`; a contact belongs to a body through its geoms
    (``model.geom_bodyid``). See :mod:`skcontact.io._mujoco` for the sign conventions:
    normals point out of ``body_a``, forces are those exerted on ``body_a``, all in world
    coordinates.

    Parameters
    ----------
    model : mujoco.MjModel
        The model.
    data : mujoco.MjData
        The simulation state, with contacts computed (``mj_forward`` or ``mj_step`` ran).
    body_a : str, int or sequence of str/int
        The body (name or id) whose contacts are wanted, or several bodies treated as one
        (e.g. the links of a hand).
    body_b : str, int, sequence of str/int or None, default=None
        The other body (or bodies). ``None``: every body not in ``body_a``, including the
        world body (e.g. a floor plane).
    forces : bool, default=False
        Append the contact force on ``body_a`` (world frame, newtons) from
        :func:`mujoco.mj_contactForce`; the output then has 9 columns. Torsional and rolling
        friction torques (condim 4 and 6) are not included.
    subtree : bool, default=False
        Include the geoms of all descendants of the listed bodies.
    include_inactive : bool, default=False
        Also report contacts that are in the contact list but have no constraint rows
        (``efc_address < 0``, e.g. within a geom margin but not touching).

    Returns
    -------
    ndarray of shape (n_contacts, 6) or (n_contacts, 9)
        Columns ``x, y, z`` (world position), ``nx, ny, nz`` (unit normal out of body_a)
        and, with ``forces=True``, ``fx, fy, fz`` (force on body_a). Contacts between two
        geoms of body_a itself are skipped. ``(0, 6)`` (or ``(0, 9)``) when there are none.

    Raises
    ------
    ValueError
        If a body name or id does not exist in the model.

    See Also
    --------
    record_contacts : Records a ContactSets over many states or a trajectory.

    Examples
    --------
    >>> import mujoco
    >>> from skcontact.io import contacts_from_mujoco
    >>> model = mujoco.MjModel.from_xml_string('''
    ... <mujoco><worldbody><geom type="plane" size="1 1 .1"/>
    ...   <body name="box" pos="0 0 .0499"><freejoint/><geom type="box" size=".05 .05 .05"/>
    ... </body></worldbody></mujoco>''')
    >>> data = mujoco.MjData(model)
    >>> mujoco.mj_forward(model, data)
    >>> C = contacts_from_mujoco(model, data, "box")
    >>> C.shape, C[:, 5].round(6).tolist()
    ((4, 6), [-1.0, -1.0, -1.0, -1.0])
    """
    mujoco = _import_mujoco()
    mask_a, _ = _body_mask(mujoco, model, body_a, subtree, "body_a")
    if body_b is None:
        mask_b = ~mask_a
    else:
        mask_b, _ = _body_mask(mujoco, model, body_b, subtree, "body_b")
        if np.any(mask_a & mask_b):
            raise ValueError("body_a and body_b share bodies; they must be disjoint.")
    return _contacts(mujoco, model, data, mask_a, mask_b, forces, include_inactive)


def record_contacts(
    model,
    data,
    body_a,
    body_b=None,
    *,
    states=None,
    n_steps=None,
    every=1,
    step_fn=None,
    forces=False,
    subtree=False,
    include_inactive=False,
):
    """Record the contacts of a body over a list of states or along a simulated trajectory.

    Two modes (give exactly one of ``states`` and ``n_steps``):

    * **states**: for each configuration ``q``, set ``data.qpos = q`` and ``data.qvel = 0``,
      run :func:`mujoco.mj_forward` and read the contacts (one sample per state);
    * **trajectory**: run ``n_steps`` simulation steps from the current ``data`` (each one
      ``step_fn(model, data)``, default :func:`mujoco.mj_step`); after every ``every``-th
      step run :func:`mujoco.mj_forward` (which leaves the trajectory unchanged: it does not
      touch positions, velocities or the solver warm start) and read the contacts of the new
      state.

    ``data`` is modified in place and left at the last state.

    Parameters
    ----------
    model : mujoco.MjModel
        The model.
    data : mujoco.MjData
        The simulation data (modified).
    body_a, body_b
        The bodies, as in :func:`contacts_from_mujoco`.
    states : array-like of shape (n_states, model.nq), default=None
        Configurations to evaluate (one ``(model.nq,)`` vector is one state).
    n_steps : int, default=None
        Number of simulation steps of the trajectory.
    every : int, default=1
        Record one sample every ``every`` steps (trajectory mode).
    step_fn : callable, default=None
        ``step_fn(model, data)`` advancing the simulation by one step (apply controls here);
        default :func:`mujoco.mj_step`.
    forces, subtree, include_inactive : bool, default=False
        As in :func:`contacts_from_mujoco`.

    Returns
    -------
    ContactSets
        One set per recorded state, ``n_features`` 6 (or 9 with forces), with metadata
        ``"origin"`` ``(n, 3)`` (world position of the first body of ``body_a``,
        ``data.xpos``), ``"rotation"`` ``(n, 3, 3)`` (its orientation ``data.xmat``; columns
        are the body axes in world coordinates, the convention of
        :class:`~skcontact.ContactFrameAligner`), ``"time"`` ``(n,)`` (``data.time``) and
        ``"qpos"`` ``(n, model.nq)``.

    See Also
    --------
    contacts_from_mujoco : The contacts of one state.

    Examples
    --------
    >>> import mujoco
    >>> from skcontact.io import record_contacts
    >>> model = mujoco.MjModel.from_xml_string('''
    ... <mujoco><worldbody><geom type="plane" size="1 1 .1"/>
    ...   <body name="box" pos="0 0 .2"><freejoint/><geom type="box" size=".05 .05 .05"/>
    ... </body></worldbody></mujoco>''')
    >>> data = mujoco.MjData(model)
    >>> X = record_contacts(model, data, "box", n_steps=300, every=50)
    >>> X.counts.tolist()  # falling, then resting on its face
    [0, 4, 4, 4, 4, 4]
    >>> X.metadata["time"].round(3).tolist()
    [0.1, 0.2, 0.3, 0.4, 0.5, 0.6]
    """
    mujoco = _import_mujoco()
    if (states is None) == (n_steps is None):
        raise ValueError("Give exactly one of states (configurations) and n_steps (trajectory).")
    mask_a, ids_a = _body_mask(mujoco, model, body_a, subtree, "body_a")
    if body_b is None:
        mask_b = ~mask_a
    else:
        mask_b, _ = _body_mask(mujoco, model, body_b, subtree, "body_b")
        if np.any(mask_a & mask_b):
            raise ValueError("body_a and body_b share bodies; they must be disjoint.")
    pose_body = ids_a[0]
    sets, origins, rotations, times, qpos = [], [], [], [], []

    def record():
        sets.append(_contacts(mujoco, model, data, mask_a, mask_b, forces, include_inactive))
        origins.append(np.array(data.xpos[pose_body], dtype=np.float64))
        rotations.append(np.array(data.xmat[pose_body], dtype=np.float64).reshape(3, 3))
        times.append(float(data.time))
        qpos.append(np.array(data.qpos, dtype=np.float64))

    if states is not None:
        states = np.asarray(states, dtype=np.float64)
        if states.ndim == 1 and states.size == model.nq:
            states = states[None, :]  # a single configuration
        if states.ndim != 2 or states.shape[1] != model.nq:
            raise ValueError(
                f"states must have shape (n_states, model.nq={model.nq}), got {states.shape}."
            )
        bad = ~np.isfinite(states).all(axis=1)
        if bad.any():
            raise ValueError(f"state {int(np.flatnonzero(bad)[0])} contains NaN or inf.")
        for q in states:
            data.qpos[:] = q
            data.qvel[:] = 0.0
            mujoco.mj_forward(model, data)
            record()
    else:
        if not isinstance(n_steps, numbers.Integral) or n_steps < 0:
            raise ValueError(f"n_steps must be a non-negative integer, got {n_steps!r}.")
        if not isinstance(every, numbers.Integral) or every < 1:
            raise ValueError(f"every must be a positive integer, got {every!r}.")
        step = mujoco.mj_step if step_fn is None else step_fn
        for k in range(1, int(n_steps) + 1):
            step(model, data)
            if k % every == 0:
                mujoco.mj_forward(model, data)
                record()

    width = 9 if forces else 6
    n = len(sets)
    metadata = {
        "origin": np.array(origins).reshape(n, 3),
        "rotation": np.array(rotations).reshape(n, 3, 3),
        "time": np.array(times, dtype=np.float64),
        "qpos": np.array(qpos).reshape(n, model.nq),
    }
    counts = np.array([s.shape[0] for s in sets], dtype=np.int64)
    offsets = np.concatenate([[0], np.cumsum(counts)]).astype(np.int64)
    points = np.concatenate(sets) if sets else np.empty((0, width))
    return ContactSets(points.reshape(-1, width), offsets, metadata=metadata)
