"""Tests of the lifting dataset and its quasi-static friction analysis."""

import numpy as np
import pytest

from skcontact import ContactSets
from skcontact.datasets import _lifting as L
from skcontact.datasets._base import _difficulty
from skcontact.datasets._lifting import lift_capacity, make_lifting

G = L.GRAVITY


def _pinch(x=0.0, z=0.02, force=10.0):
    return [
        ("a", np.array([x, -0.035, z]), np.array([0.0, 1.0, 0.0]), force),
        ("b", np.array([x, 0.035, z]), np.array([0.0, -1.0, 0.0]), force),
    ]


def test_pinch_at_the_centre_of_mass_holds_two_mu_f():
    # Closed form: two opposing contacts of normal force F hold a weight of up to 2 mu F.
    alpha = lift_capacity(_pinch(), [0, 0, 0.02], 1.0, friction=0.5, n_facets=512)
    assert alpha * G == pytest.approx(10.0, rel=0.01)


@pytest.mark.parametrize("d", [0.01, 0.03, 0.08])
def test_pinch_with_lever_arm_matches_the_limit_surface(d):
    # Two contacts share the load and the torque m g d about the pinch axis (y) equally:
    # each carries t = W / 2 and torsion M = W d / 2, so the elliptic limit surface gives
    # W_max = 2 F / sqrt(1 / mu^2 + d^2 / mu_t^2).
    mu, mu_t, f = 0.5, 0.004, 10.0
    alpha = lift_capacity(
        _pinch(x=d), [0, 0, 0.02], 1.0, friction=mu, torsional_friction=mu_t, n_facets=1024
    )
    expected = 2 * f / np.sqrt(1 / mu**2 + d**2 / mu_t**2)
    assert alpha * G == pytest.approx(expected, rel=0.01)


def test_no_contacts_hold_nothing():
    assert lift_capacity([], [0, 0, 0]) == 0.0


def _grasp_at(x, grasp_type, yaw_flip=0):
    # A fixed grasp of the requested approach, moved to the requested position.
    rng = np.random.RandomState(0)
    while True:
        g = L._sample_grasp(rng, grasp_type)
        if (np.cos(g["yaw"]) > 0) == (yaw_flip == 0):
            break
    shift = x - g["grasp_position"]
    g["contacts"] = [(n, p + np.array([shift, 0, 0]), nrm, f) for n, p, nrm, f in g["contacts"]]
    g["grasp_position"] = x
    return g


def test_ring_finger_helps_only_on_the_far_side_of_the_pinch():
    com = np.array([0, 0, L.BOX_SIZE[2] / 2])
    # Hand yaw 0: the ring finger lies at +x of the pinch. Grasping at x > 0 puts it on the
    # far side from the centre of mass (at x = 0), where it levers the box up.
    far = lift_capacity(_grasp_at(0.06, "four")["contacts"], com)
    near = lift_capacity(_grasp_at(-0.06, "four")["contacts"], com)
    pinch = lift_capacity(_grasp_at(0.06, "pinch")["contacts"], com)
    assert far > L.REQUIRED_CAPACITY > near
    # Pressing on the near side cannot hurt (the support force may be zero) but helps little.
    assert pinch - 1e-6 <= near < 0.5 * far


def test_success_region_is_an_interval_around_the_centre():
    com = np.array([0, 0, L.BOX_SIZE[2] / 2])
    xs = np.linspace(0.0, 0.1, 11)
    cap = [lift_capacity(_grasp_at(x, "pinch")["contacts"], com) for x in xs]
    assert np.all(np.diff(cap) < 0)
    assert cap[0] > L.REQUIRED_CAPACITY > cap[-1]


def test_deterministic_under_random_state():
    a = make_lifting(10, random_state=5)
    b = make_lifting(10, random_state=5)
    np.testing.assert_array_equal(a.contacts.points, b.contacts.points)
    np.testing.assert_array_equal(a.target, b.target)
    np.testing.assert_array_equal(a.grasp_position, b.grasp_position)
    c = make_lifting(10, random_state=6)
    assert not np.array_equal(a.grasp_position, c.grasp_position)


def test_shapes_and_frames():
    data = make_lifting(16, random_state=0, return_scenes=True)
    X = data.contacts
    assert isinstance(X, ContactSets) and len(X) == 16 and X.n_features == 6
    assert set(X.metadata) == {"origin", "rotation", "object_origin", "axis"}
    R = X.metadata["rotation"]
    np.testing.assert_allclose(
        np.einsum("nij,nik->njk", R, R), np.tile(np.eye(3), (16, 1, 1)), atol=1e-12
    )
    np.testing.assert_allclose(np.linalg.det(R), 1.0)
    np.testing.assert_allclose(
        X.metadata["object_origin"], np.tile([0, 0, 0.02], (16, 1)), atol=1e-3
    )
    np.testing.assert_array_equal(X.metadata["axis"], np.tile([0.0, 0.0, -1.0], (16, 1)))
    assert (data.grasp_type == "pinch").sum() == 8
    for i in range(16):
        c = X[i]
        # Side contacts have normals +-y; four-finger grasps also have top contacts (+z).
        side = np.abs(c[:, 4]) > 0.9
        top = c[:, 5] > 0.9
        assert np.all(side | top)
        assert top.any() == (data.grasp_type[i] == "four")
        # In the hand frame, the pinch contacts sit at the same place wherever the grasp is.
        local = (c[side, :3] - X.metadata["origin"][i]) @ R[i]
        assert np.all(np.abs(local[:, 0]) < 0.04)
        np.testing.assert_allclose(data.scenes[i]["origin"], X.metadata["object_origin"][i])
    np.testing.assert_array_equal(
        data.target, (data.capacity_ratio >= L.REQUIRED_CAPACITY).astype(int)
    )


@pytest.mark.slow
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_default_dataset_is_balanced(seed):
    data = make_lifting(random_state=seed)
    assert len(data.target) == 60
    assert 0.3 <= data.target.mean() <= 0.7
    for kind in ("pinch", "four"):
        frac = data.target[data.grasp_type == kind].mean()
        assert 0.1 < frac < 0.9


@pytest.mark.slow
def test_object_frame_beats_trivial_rules_and_the_hand_frame():
    X, y = make_lifting(120, random_state=0, return_X_y=True)
    obj = _difficulty(X, y, seeds=(0,), origin_key="object_origin")
    hand = _difficulty(X, y, seeds=(0,), rotation_key="rotation")
    assert obj["summary"] >= obj["count"] + 0.15
    assert obj["summary"] >= obj["majority"] + 0.2
    assert obj["summary"] >= hand["summary"] + 0.1


@pytest.mark.parametrize("kwargs", [{"n_samples": -1}, {"backend": "x"}, {"contact_threshold": 0}])
def test_bad_parameters_raise(kwargs):
    with pytest.raises(ValueError):
        make_lifting(**kwargs)
