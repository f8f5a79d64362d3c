"""Tests of the MuJoCo physics backend (skipped without the ``sim`` extra)."""

import sys

import numpy as np
import pytest

from skcontact._geometry import arch, box, l_block, triangular_prism
from skcontact.datasets import _lifting as L

mujoco = pytest.importorskip("mujoco")

from skcontact.datasets import compare_backends  # noqa: E402
from skcontact.datasets._mujoco import (  # noqa: E402
    import_mujoco,
    simulate_lift,
    simulate_placement,
)
from skcontact.datasets._stacking import make_stacking  # noqa: E402


def test_centred_placement_stays():
    base = box(0.04, 0.04, 0.03)
    top = box(0.04, 0.04, 0.02).transformed(0.4, (0.0, 0.0, 0.03))
    res = simulate_placement(top, [base])
    assert res["stable"] and res["displacement"] < 0.002 and res["rotation"] < 1.0


def test_overhanging_placement_falls():
    base = box(0.04, 0.04, 0.03)
    top = box(0.04, 0.04, 0.02).transformed(0.0, (0.026, 0.0, 0.03))
    res = simulate_placement(top, [base])
    assert not res["stable"] and res["rotation"] > 30


def test_arch_across_gap_stays_and_prism_mesh_works():
    left = box(0.03, 0.03, 0.03).transformed(0.0, (-0.035, 0.0, 0.0))
    right = box(0.03, 0.03, 0.03).transformed(0.0, (0.035, 0.0, 0.0))
    top = arch(0.09, 0.03, 0.04, 0.015, 0.012).transformed(0.0, (0.0, 0.0, 0.03))
    assert simulate_placement(top, [left, right])["stable"]
    assert not simulate_placement(top, [left])["stable"]
    prism = triangular_prism(0.05, 0.03).transformed(1.0, (0.0, 0.0, 0.03))
    assert simulate_placement(prism, [box(0.05, 0.05, 0.03)])["stable"]


def test_l_block_balanced_on_its_column_stays():
    block = l_block(0.08, 0.03, 0.01, 0.02, 0.08)
    com_x = block.center_of_mass()[0]
    base = box(0.04, 0.04, 0.03)
    stays = block.transformed(0.0, (0.02 - com_x - 0.004, 0.0, 0.03))
    falls = block.transformed(0.0, (0.02 - com_x + 0.004, 0.0, 0.03))
    assert simulate_placement(stays, [base])["stable"]
    assert not simulate_placement(falls, [base])["stable"]


def _grasp_at(x, grasp_type):
    rng = np.random.RandomState(0)
    while True:
        g = L._sample_grasp(rng, grasp_type)
        if np.cos(g["yaw"]) > 0:  # ring finger on the +x side of the pinch
            break
    shift = np.array([x - g["grasp_position"], 0.0, 0.0])
    g["contacts"] = [(n, p + shift, nrm, f) for n, p, nrm, f in g["contacts"]]
    g["palm"] = g["palm"] + shift
    g["grasp_position"] = x
    return g


@pytest.mark.parametrize(
    ("x", "grasp_type", "expected"),
    [
        (0.0, "pinch", True),  # at the centre of mass
        (0.09, "pinch", False),  # far from it: the box pivots down
        (0.07, "four", True),  # ring finger on the far side levers the box up
        (-0.07, "four", False),  # ring finger on the same side as the centre of mass
    ],
)
def test_lifts_agree_with_expectations(x, grasp_type, expected):
    g = _grasp_at(x, grasp_type)
    res = simulate_lift(g, scene=L.LIFT_SCENE)
    assert res["success"] is expected
    analytic = L.lift_capacity(g["contacts"], [0, 0, L.BOX_SIZE[2] / 2]) >= L.REQUIRED_CAPACITY
    assert analytic is expected
    if expected:
        assert res["lift"] > 0.11 and res["tilt"] < 15


def test_mujoco_backend_labels_same_scenes():
    a = make_stacking(8, random_state=0)
    m = make_stacking(8, random_state=0, backend="mujoco")
    np.testing.assert_array_equal(a.contacts.points, m.contacts.points)
    np.testing.assert_array_equal(m.analytic_target, a.target)
    assert np.mean(m.target == a.target) >= 0.75
    assert m.sim_displacement.shape == (8,)


@pytest.mark.slow
def test_compare_backends_lifting():
    res = compare_backends("lifting", 8, random_state=1)
    assert res.confusion.sum() == 8
    assert res.agreement >= 0.75
    with pytest.raises(ValueError):
        compare_backends("grasping", 2)


def test_missing_mujoco_gives_a_clear_message(monkeypatch):
    monkeypatch.setitem(sys.modules, "mujoco", None)
    with pytest.raises(ImportError, match=r"skcontact\[sim\]"):
        import_mujoco()
