"""Tests for skcontact.io._mujoco: contacts and forces read from a live MuJoCo simulation."""

import sys

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

mujoco = pytest.importorskip("mujoco")

from skcontact.io import contacts_from_mujoco, record_contacts  # noqa: E402

G = 9.81
BOTTOM_HALF = (0.2, 0.2, 0.05)
TOP_HALF = (0.05, 0.04, 0.03)
M_BOTTOM, M_TOP = 3.0, 0.7


def _stack_xml(top_xy=(0.0, 0.0), top_yaw_deg=0.0):
    bz = BOTTOM_HALF[2]
    tz = 2 * bz + TOP_HALF[2] + 0.002  # starts 2 mm above the bottom box, settles onto it
    return f"""
    <mujoco>
      <option timestep="0.002" gravity="0 0 -{G}"/>
      <worldbody>
        <geom name="floor" type="plane" size="2 2 0.1"/>
        <body name="bottom" pos="0 0 {bz}">
          <freejoint/>
          <geom name="bottom_geom" type="box" size="{" ".join(map(str, BOTTOM_HALF))}"
                mass="{M_BOTTOM}"/>
        </body>
        <body name="top" pos="{top_xy[0]} {top_xy[1]} {tz}" euler="0 0 {top_yaw_deg}">
          <freejoint/>
          <geom name="top_geom" type="box" size="{" ".join(map(str, TOP_HALF))}"
                mass="{M_TOP}"/>
        </body>
      </worldbody>
    </mujoco>"""


def _settled(xml, steps=1000):
    model = mujoco.MjModel.from_xml_string(xml)
    data = mujoco.MjData(model)
    for _ in range(steps):
        mujoco.mj_step(model, data)
    mujoco.mj_forward(model, data)
    return model, data


@pytest.fixture(scope="module")
def stack():
    return _settled(_stack_xml())


def test_box_on_box_contacts_lie_on_shared_face_with_downward_normals(stack):
    model, data = stack
    C = contacts_from_mujoco(model, data, "top", "bottom")
    assert C.shape[1] == 6 and C.shape[0] >= 3
    interface_z = 2 * BOTTOM_HALF[2]
    # Positions on the top box's bottom face (the shared face), within its footprint.
    np.testing.assert_allclose(C[:, 2], interface_z, atol=1e-3)
    assert np.all(np.abs(C[:, 0]) <= TOP_HALF[0] + 1e-3)
    assert np.all(np.abs(C[:, 1]) <= TOP_HALF[1] + 1e-3)
    # The contacts span the face: the footprint corners are reached.
    assert np.ptp(C[:, 0]) > TOP_HALF[0] and np.ptp(C[:, 1]) > TOP_HALF[1]
    # Normals out of the top box point down, along gravity.
    np.testing.assert_allclose(C[:, 3:6], np.tile([0.0, 0.0, -1.0], (len(C), 1)), atol=1e-6)
    # body_b=None: the top box touches nothing else, so the same contacts come back.
    np.testing.assert_array_equal(contacts_from_mujoco(model, data, "top"), C)


def test_resting_forces_sum_to_weight_on_both_sides(stack):
    model, data = stack
    C = contacts_from_mujoco(model, data, "top", "bottom", forces=True)
    assert C.shape[1] == 9
    total = C[:, 6:9].sum(axis=0)
    np.testing.assert_allclose(total[2], M_TOP * G, rtol=0.02)
    assert abs(total[0]) < 0.02 * M_TOP * G and abs(total[1]) < 0.02 * M_TOP * G
    # Each force pushes the top box up, against its outward normal.
    assert np.all(np.einsum("ij,ij->i", C[:, 3:6], C[:, 6:9]) <= 1e-9)

    # The bottom box: pushed down by the top box, up by the floor; net force = its weight.
    B = contacts_from_mujoco(model, data, "bottom", forces=True)
    on_top_face = B[:, 2] > BOTTOM_HALF[2]
    np.testing.assert_allclose(
        B[on_top_face, 3:6], [[0.0, 0.0, 1.0]] * on_top_face.sum(), atol=1e-6
    )
    np.testing.assert_allclose(
        B[~on_top_face, 3:6], [[0.0, 0.0, -1.0]] * (~on_top_face).sum(), atol=1e-6
    )
    np.testing.assert_allclose(B[:, 8].sum(), M_BOTTOM * G, rtol=0.02)
    np.testing.assert_allclose(B[~on_top_face, 8].sum(), (M_TOP + M_BOTTOM) * G, rtol=0.02)


def test_action_reaction_between_the_two_views(stack):
    model, data = stack
    top = contacts_from_mujoco(model, data, "top", "bottom", forces=True)
    bottom = contacts_from_mujoco(model, data, "bottom", "top", forces=True)
    np.testing.assert_array_equal(top[:, :3], bottom[:, :3])
    np.testing.assert_allclose(top[:, 3:], -bottom[:, 3:], atol=1e-12)


def test_body_ids_names_and_lists_agree(stack):
    model, data = stack
    top_id = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "top")
    np.testing.assert_array_equal(
        contacts_from_mujoco(model, data, top_id, "bottom"),
        contacts_from_mujoco(model, data, ["top"], ["bottom"]),
    )
    # top and bottom as one body: only the floor contacts remain, all pointing down.
    both = contacts_from_mujoco(model, data, ["top", "bottom"], forces=True)
    assert len(both) >= 3
    np.testing.assert_allclose(both[:, 2], 0.0, atol=1e-3)
    np.testing.assert_allclose(both[:, 8].sum(), (M_TOP + M_BOTTOM) * G, rtol=0.02)
    # No contact between the top box and the world body (the floor).
    assert contacts_from_mujoco(model, data, "top", "world").shape == (0, 6)


def test_rotated_offset_top_box_normals_still_along_gravity():
    model, data = _settled(_stack_xml(top_xy=(0.08, -0.05), top_yaw_deg=35.0))
    C = contacts_from_mujoco(model, data, "top", "bottom", forces=True)
    assert len(C) >= 3
    # The off-centre load tilts the bottom box by a few 1e-5 rad on the soft floor contacts.
    np.testing.assert_allclose(C[:, 3:6], [[0.0, 0.0, -1.0]] * len(C), atol=1e-3)
    # Contact points inside the rotated footprint of the top box.
    pos = np.array(data.xpos[model.body("top").id])
    rot = np.array(data.xmat[model.body("top").id]).reshape(3, 3)
    local = (C[:, :3] - pos) @ rot
    assert np.all(np.abs(local[:, 0]) <= TOP_HALF[0] + 1e-3)
    assert np.all(np.abs(local[:, 1]) <= TOP_HALF[1] + 1e-3)
    np.testing.assert_allclose(C[:, 8].sum(), M_TOP * G, rtol=0.02)


def test_no_contacts_gives_empty_array():
    model = mujoco.MjModel.from_xml_string(_stack_xml())
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)  # the top box starts 2 mm above the bottom one
    assert contacts_from_mujoco(model, data, "top", "bottom").shape == (0, 6)
    assert contacts_from_mujoco(model, data, "top", forces=True).shape == (0, 9)


def test_record_states_pose_metadata_and_contact_counts():
    model = mujoco.MjModel.from_xml_string(_stack_xml())
    data = mujoco.MjData(model)
    _, settled = _settled(_stack_xml())
    q_rest = np.array(settled.qpos)
    q_above = q_rest.copy()
    q_above[9] += 0.05  # top box's z (second freejoint: qpos[7:10] position)
    q_turned = q_rest.copy()
    quat = Rotation.from_euler("z", 50, degrees=True).as_quat()  # (x, y, z, w)
    q_turned[10:14] = [quat[3], quat[0], quat[1], quat[2]]  # MuJoCo order (w, x, y, z)
    X = record_contacts(model, data, "top", "bottom", states=[q_rest, q_above, q_turned])
    assert len(X) == 3 and X.n_features == 6
    assert X.counts[0] >= 3 and X.counts[1] == 0 and X.counts[2] >= 3
    np.testing.assert_allclose(X.metadata["origin"], np.stack([q_rest, q_above, q_turned])[:, 7:10])
    expected_rot = np.stack(
        [
            Rotation.from_quat(np.r_[q[11:14], q[10]]).as_matrix()
            for q in (q_rest, q_above, q_turned)
        ]
    )
    np.testing.assert_allclose(X.metadata["rotation"], expected_rot, atol=1e-9)
    np.testing.assert_array_equal(X.metadata["qpos"], np.stack([q_rest, q_above, q_turned]))
    np.testing.assert_allclose(X[2][:, 3:6], [[0.0, 0.0, -1.0]] * X.counts[2], atol=1e-6)


def test_record_trajectory_matches_unrecorded_simulation():
    xml = _stack_xml(top_xy=(0.03, 0.0))
    model = mujoco.MjModel.from_xml_string(xml)
    plain = mujoco.MjData(model)
    for _ in range(300):
        mujoco.mj_step(model, plain)
    data = mujoco.MjData(model)
    X = record_contacts(model, data, "top", n_steps=300, every=1, forces=True)
    # Recording (with its extra mj_forward per sample) leaves the trajectory bit-identical.
    np.testing.assert_array_equal(np.array(data.qpos), np.array(plain.qpos))
    np.testing.assert_array_equal(np.array(data.qvel), np.array(plain.qvel))
    assert len(X) == 300 and X.n_features == 9
    np.testing.assert_allclose(X.metadata["time"], 0.002 * np.arange(1, 301), rtol=1e-12)
    assert X.counts[0] == 0 and X.counts[-1] >= 3
    # Last sample equals a direct read of the final state.
    mujoco.mj_forward(model, plain)
    np.testing.assert_array_equal(X[-1], contacts_from_mujoco(model, plain, "top", forces=True))


def test_record_every_and_step_fn():
    model = mujoco.MjModel.from_xml_string(_stack_xml())
    data = mujoco.MjData(model)
    calls = []

    def step(m, d):
        calls.append(d.time)
        mujoco.mj_step(m, d)

    X = record_contacts(model, data, "top", n_steps=10, every=4, step_fn=step)
    assert len(calls) == 10 and len(X) == 2
    np.testing.assert_allclose(X.metadata["time"], [0.008, 0.016])


def test_bad_input_messages():
    model = mujoco.MjModel.from_xml_string(_stack_xml())
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    with pytest.raises(ValueError, match="no body named 'lid'.*'top'"):
        contacts_from_mujoco(model, data, "lid")
    with pytest.raises(ValueError, match="body id 99 is out of range"):
        contacts_from_mujoco(model, data, 99)
    with pytest.raises(TypeError, match="body name or id"):
        contacts_from_mujoco(model, data, 1.5)
    with pytest.raises(ValueError, match="disjoint"):
        contacts_from_mujoco(model, data, "top", ["top", "bottom"])
    with pytest.raises(ValueError, match="exactly one of"):
        record_contacts(model, data, "top")
    with pytest.raises(ValueError, match=r"states must have shape \(n_states, model.nq=14\)"):
        record_contacts(model, data, "top", states=np.zeros((2, 5)))
    with pytest.raises(ValueError, match="state 1 contains NaN"):
        record_contacts(model, data, "top", states=np.vstack([data.qpos, np.full(14, np.nan)]))
    with pytest.raises(ValueError, match="every must be a positive integer"):
        record_contacts(model, data, "top", n_steps=3, every=0)


def test_missing_mujoco_names_the_extra(monkeypatch):
    from skcontact.io import _mujoco

    monkeypatch.setitem(sys.modules, "mujoco", None)
    with pytest.raises(ImportError, match=r"skcontact\[sim\]"):
        _mujoco._import_mujoco()
