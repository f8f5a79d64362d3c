"""Tests of the Jaco-hand grasp generator (dm-control + MuJoCo): contacts, labels, caching."""

import numpy as np
import pytest

mujoco = pytest.importorskip("mujoco")
pytest.importorskip("dm_control")

from skcontact.datasets import (  # noqa: E402
    HAND_OBJECTS,
    GraspApproach,
    JacoGraspScene,
    _jaco,
    make_hand_grasping,
)


def _sdf(shape, dims, p):
    """Signed distance of object-frame points to a primitive (independent of MuJoCo)."""
    if shape == "box":
        q = np.abs(p) - np.asarray(dims)
        return np.linalg.norm(np.maximum(q, 0), axis=1) + np.minimum(q.max(axis=1), 0)
    if shape == "sphere":
        return np.linalg.norm(p, axis=1) - dims[0]
    if shape == "cylinder":
        r, h = dims
        dq = np.c_[np.linalg.norm(p[:, :2], axis=1) - r, np.abs(p[:, 2]) - h]
        return np.linalg.norm(np.maximum(dq, 0), axis=1) + np.minimum(dq.max(axis=1), 0)
    if shape == "capsule":
        r, h = dims
        z = np.clip(p[:, 2], -h, h)
        return np.linalg.norm(p - np.c_[np.zeros((len(p), 2)), z], axis=1) - r
    raise AssertionError(shape)


def _grad(shape, dims, p, eps=1e-6):
    g = np.zeros_like(p)
    for k in range(3):
        e = np.zeros(3)
        e[k] = eps
        g[:, k] = (_sdf(shape, dims, p + e) - _sdf(shape, dims, p - e)) / (2 * eps)
    return g


@pytest.fixture(scope="module")
def closed_trials():
    out = []
    for name in ("box_medium", "sphere_medium", "cylinder_medium", "capsule_small"):
        scene = JacoGraspScene(name)
        for approach in scene.sample_approaches(3, random_state=1):
            closed = scene.close(approach)
            d = scene._d
            body = scene._object_body
            pose = (d.xpos[body].copy(), d.xmat[body].reshape(3, 3).copy())
            out.append((scene, closed, pose))
    return out


def test_contacts_lie_on_object_surface_with_outward_unit_normals(closed_trials):
    n_checked = 0
    for scene, closed, (pos, rot) in closed_trials:
        if len(closed.contacts) == 0:
            continue
        shape, dims, _ = HAND_OBJECTS[scene.object_name]
        world = closed.palm_position + closed.contacts[:, :3] @ closed.palm_rotation.T
        normals = closed.contacts[:, 3:] @ closed.palm_rotation.T
        local = (world - pos) @ rot
        local_n = normals @ rot
        # on the surface within the contact's half-penetration (soft contacts: ~1 mm)
        assert np.all(np.abs(_sdf(shape, dims, local)) < 1.5e-3), scene.object_name
        np.testing.assert_allclose(np.linalg.norm(closed.contacts[:, 3:], axis=1), 1.0, atol=1e-9)
        # outward: along the surface's outward gradient (not the opposite)
        dots = np.sum(_grad(shape, dims, local) * local_n, axis=1)
        assert np.all(dots > 0.5), (scene.object_name, dots)
        n_checked += len(local)
    assert n_checked >= 10


def test_contacts_are_between_hand_geoms_and_object_geoms(closed_trials):
    for scene, closed, _ in closed_trials:
        m, d = scene._m, scene._d
        mujoco.mj_setState(m, d, closed.state, scene._state_spec)
        m.body_pos[scene._mount], m.body_quat[scene._mount] = closed.mount
        mujoco.mj_forward(m, d)
        assert len(closed.geoms) == len(closed.contacts)
        for hand_name, obj_name in closed.geoms:
            assert hand_name.startswith("jaco_hand/") and obj_name.startswith("object_")
            g1 = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, hand_name)
            g2 = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, obj_name)
            fromto = np.zeros(6)
            dist = mujoco.mj_geomDistance(m, d, g1, g2, 0.05, fromto)
            assert dist < 1e-3, (hand_name, obj_name, dist)


def test_forces_are_positive_normal_forces(closed_trials):
    for _, closed, _ in closed_trials:
        assert closed.forces.shape == (len(closed.contacts),)
        assert np.all(closed.forces >= 0)


def _replay_label(scene, closed):
    """The documented label rule, re-implemented on the raw MuJoCo state."""
    m, d = scene._m, scene._d
    mujoco.mj_setState(m, d, closed.state, scene._state_spec)
    m.body_pos[scene._mount], m.body_quat[scene._mount] = closed.mount
    d.eq_active[:] = 0
    m.opt.gravity[:] = (0, 0, -9.81)
    mujoco.mj_forward(m, d)
    site = scene._site
    body = scene._object_body

    def in_palm():
        return (d.xipos[body] - d.site_xpos[site]) @ d.site_xmat[site].reshape(3, 3)

    ref = in_palm()
    dt = m.opt.timestep
    n_lift, n_shake, n_hold = (round(t / dt) for t in (0.3, 0.6, 0.2))
    wrist = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_ACTUATOR, f"wrist_{a}") for a in "xyz"]
    for k in range(n_lift + n_shake + n_hold):
        if k < n_lift:
            s = (k + 1) / n_lift
            target = [0, 0, 0.1 * (3 * s**2 - 2 * s**3)]
        elif k < n_lift + n_shake:
            w = 2 * np.pi * 2.5 * (k * dt - 0.3)
            target = [0.02 * np.sin(w), 0.02 * np.sin(2 * w), 0.1]
        else:
            target = [0, 0, 0.1]
        d.ctrl[wrist] = target
        mujoco.mj_step(m, d)
    mujoco.mj_forward(m, d)
    touching = any(
        (d.contact[i].geom1 in scene.object_geoms) != (d.contact[i].geom2 in scene.object_geoms)
        and d.contact[i].dist < 1e-3
        for i in range(d.ncon)
    )
    m.opt.gravity[:] = 0
    return bool(np.linalg.norm(in_palm() - ref) < 0.03 and touching)


def test_label_rule_matches_a_replay_of_the_test(closed_trials):
    labels = []
    for scene, closed, _ in closed_trials:
        held = scene.lift(closed)
        assert held == _replay_label(scene, closed)
        labels.append(held)
    # both outcomes occur, so the comparison is not vacuous
    assert 0 < sum(labels) < len(labels)


def test_same_seed_same_trials_and_cache_round_trip(tmp_path):
    kw = dict(n_samples=4, objects=["box_small", "sphere_small"], random_state=3)
    a = make_hand_grasping(**kw, cache=False, return_forces=True)
    b = make_hand_grasping(**kw, data_home=tmp_path, return_forces=True)
    c = make_hand_grasping(**kw, data_home=tmp_path, return_forces=True)  # from the cache
    assert list((tmp_path / "hand_grasping").iterdir())
    for other in (b, c):
        np.testing.assert_array_equal(a.contacts.points, other.contacts.points)
        np.testing.assert_array_equal(a.contacts.counts, other.contacts.counts)
        np.testing.assert_array_equal(a.target, other.target)
        np.testing.assert_array_equal(a.objects, other.objects)
        for fa, fo in zip(a.forces, other.forces, strict=True):
            np.testing.assert_array_equal(fa, fo)
    d = make_hand_grasping(**{**kw, "random_state": 4}, cache=False)
    assert not np.array_equal(d.contacts.metadata["approach"], a.contacts.metadata["approach"])
    X, y = make_hand_grasping(**kw, data_home=tmp_path, return_X_y=True)
    assert len(X) == len(y) == 4 and set(np.unique(y)) <= {0, 1}
    assert "Label rule" in a.DESCR
    assert X.metadata["rotation"].shape == (4, 3, 3)


def test_rebuilt_trial_equals_dataset_row(tmp_path):
    data = make_hand_grasping(n_samples=2, objects=["cylinder_thin"], random_state=5, cache=False)
    scene = JacoGraspScene("cylinder_thin")
    for i in range(2):
        approach = GraspApproach.from_array(data.contacts.metadata["approach"][i])
        closed, held = scene.trial(approach)
        np.testing.assert_array_equal(closed.contacts, data.contacts[i])
        assert int(held) == data.target[i]


def test_bad_arguments():
    with pytest.raises(ValueError, match="'hand' parameter"):
        make_hand_grasping(hand="barrett", n_samples=2)
    with pytest.raises(ValueError, match="Unknown object"):
        make_hand_grasping(n_samples=2, objects=["teapot"])
    with pytest.raises(ValueError, match="n_samples"):
        make_hand_grasping(n_samples=0)
    # the cache is keyed by the seed, so it must be an int (not a RandomState)
    with pytest.raises(TypeError, match="'random_state' parameter"):
        make_hand_grasping(n_samples=2, random_state=np.random.RandomState(0))
    with pytest.raises(ValueError, match="shape \\(8,\\)"):
        GraspApproach.from_array(np.zeros(3))


def test_constants_documented_in_the_label_rule():
    assert _jaco.HELD_TOLERANCE == 0.03 and _jaco.LIFT_HEIGHT == 0.1
    assert set(_jaco.TRAINING_OBJECTS).isdisjoint(_jaco.HELD_OUT_OBJECTS)
    assert set(_jaco.TRAINING_OBJECTS) | set(_jaco.HELD_OUT_OBJECTS) == set(HAND_OBJECTS)
