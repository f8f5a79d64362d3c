"""Tests of the block geometry and the stacking dataset."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial import ConvexHull

from skcontact import ContactSets
from skcontact._geometry import (
    arch,
    box,
    clip_convex_polygons,
    convex_hull_2d,
    cylinder,
    l_block,
    polygon_area,
    signed_distance_to_polygon,
    stability_margin,
    support_polygon,
    triangular_prism,
)
from skcontact.datasets._base import _difficulty
from skcontact.datasets._stacking import make_stacking

SHAPES = {
    "box": lambda: box(0.05, 0.03, 0.02),
    "L": lambda: l_block(0.06, 0.03, 0.015, 0.025, 0.045),
    "arch": lambda: arch(0.08, 0.03, 0.04, 0.015, 0.012),
    "cylinder": lambda: cylinder(0.02, 0.03),
    "prism": lambda: triangular_prism(0.05, 0.03, 1.0),
}


# ----------------------------------------------------------------------------- geometry
def _monte_carlo_volume_com(block, n=400_000, seed=0):
    rng = np.random.default_rng(seed)
    pts = np.concatenate([p.polygon for p in block.parts])
    lo = np.r_[pts.min(axis=0), block.z_min]
    hi = np.r_[pts.max(axis=0), block.z_max]
    x = rng.uniform(lo, hi, size=(n, 3))
    inside = np.zeros(n, dtype=bool)
    for part in block.parts:
        if part.circle is not None:
            cx, cy, r = part.circle
            ok = (x[:, 0] - cx) ** 2 + (x[:, 1] - cy) ** 2 <= r * r
        else:
            # Independent point-in-convex-polygon test through scipy's hull equations.
            eq = ConvexHull(part.polygon).equations
            ok = np.all(x[:, :2] @ eq[:, :2].T + eq[:, 2] <= 0, axis=1)
        inside |= ok & (x[:, 2] >= part.z0) & (x[:, 2] <= part.z1)
    volume = np.prod(hi - lo) * inside.mean()
    return volume, x[inside].mean(axis=0)


@pytest.mark.parametrize("name", sorted(SHAPES))
def test_volume_and_centre_of_mass_match_monte_carlo(name):
    block = SHAPES[name]().transformed(0.7, (0.01, -0.02, 0.005))
    vol, com = _monte_carlo_volume_com(block)
    assert block.volume == pytest.approx(vol, rel=0.01)
    np.testing.assert_allclose(block.center_of_mass(), com, atol=4e-4)


@pytest.mark.parametrize("name", sorted(SHAPES))
def test_surface_samples_lie_on_the_outer_surface(name):
    block = SHAPES[name]().transformed(-0.4, (0.0, 0.01, 0.0))
    cloud = block.sample_surface(0.004)
    np.testing.assert_allclose(np.linalg.norm(cloud[:, 3:], axis=1), 1.0)
    step = 5e-4
    outside = cloud[:, :3] + step * cloud[:, 3:]
    inside = cloud[:, :3] - step * cloud[:, 3:]
    # Outward normals: a step along the normal leaves the block, a step against it enters.
    assert not block.contains(outside).any()
    assert block.contains(inside).mean() > 0.97  # edge samples may step out sideways
    # No samples on internal faces: the arch has no points where the legs meet the bar.
    if name == "arch":
        leg_top = block.parts[0].z1
        on_joint = np.isclose(cloud[:, 2], leg_top) & (np.abs(cloud[:, 5]) > 0.5)
        joint_xy = cloud[on_joint, :2]
        assert not any(
            block.parts[k].contains(np.c_[joint_xy, np.full(len(joint_xy), leg_top - 1e-4)]).any()
            for k in (0, 1)
        )


def test_surface_sampling_density_scales_with_area():
    b = box(0.04, 0.04, 0.04)
    n1, n2 = len(b.sample_surface(0.004)), len(b.sample_surface(0.002))
    assert n2 / n1 == pytest.approx(4.0, rel=0.1)


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 10_000))
def test_convex_hull_matches_scipy(seed):
    pts = np.random.default_rng(seed).normal(size=(30, 2))
    hull = convex_hull_2d(pts)
    ref = ConvexHull(pts)
    assert polygon_area(hull) == pytest.approx(ref.volume, rel=1e-9)
    assert len(hull) == len(ref.vertices)


@settings(max_examples=20, deadline=None)
@given(st.integers(0, 10_000))
def test_clipping_area_matches_grid_count(seed):
    rng = np.random.default_rng(seed)
    a = convex_hull_2d(rng.uniform(-1, 1, size=(8, 2)))
    b = convex_hull_2d(rng.uniform(-1, 1, size=(8, 2)) + rng.uniform(-0.5, 0.5, 2))
    inter = clip_convex_polygons(a, b)
    g = np.stack(np.meshgrid(*[np.linspace(-2, 2, 601)] * 2), -1).reshape(-1, 2)

    def inside(poly):
        eq = ConvexHull(poly).equations
        return np.all(g @ eq[:, :2].T + eq[:, 2] <= 0, axis=1)

    ref = (inside(a) & inside(b)).mean() * 16.0
    assert polygon_area(inter) == pytest.approx(ref, abs=0.02)


@settings(max_examples=60, deadline=None)
@given(st.floats(-2, 3), st.floats(-2, 3))
def test_signed_distance_matches_brute_force(x, y):
    square = np.array([[0, 0], [1, 0], [1, 1], [0, 1]], dtype=float)
    t = np.linspace(0, 1, 2001)
    boundary = np.concatenate(
        [np.c_[t, 0 * t], np.c_[1 + 0 * t, t], np.c_[t, 1 + 0 * t], np.c_[0 * t, t]]
    )
    d = np.min(np.linalg.norm(boundary - [x, y], axis=1))
    inside = 0 < x < 1 and 0 < y < 1
    assert signed_distance_to_polygon([x, y], square) == pytest.approx(
        d if inside else -d, abs=1e-3
    )


def test_signed_distance_degenerate_polygons():
    assert signed_distance_to_polygon([0, 0], np.empty((0, 2))) == -np.inf
    assert signed_distance_to_polygon([0, 1], [[0, 0], [2, 0]]) == pytest.approx(-1.0)


# ----------------------------------------------------------------------------- stability cases
def test_block_centred_on_block_is_stable():
    base = box(0.04, 0.04, 0.03)
    top = box(0.04, 0.04, 0.02).transformed(0.3, (0.0, 0.0, 0.03))
    assert stability_margin(top, [base]) > 0.015


def test_centre_of_mass_beyond_the_edge_is_unstable():
    base = box(0.04, 0.04, 0.03)
    top = box(0.04, 0.04, 0.02).transformed(0.0, (0.025, 0.0, 0.03))
    # COM at x = 0.025 while the support ends at x = 0.02.
    assert stability_margin(top, [base]) == pytest.approx(-0.005)
    _, area = support_polygon(top, [base])
    assert area == pytest.approx(0.015 * 0.04)


def test_l_block_stability_follows_the_true_centre_of_mass():
    # Column over the base: the footprint's centre overhangs the edge but the COM does not.
    block = l_block(0.08, 0.03, 0.01, 0.02, 0.08)
    com_x = block.center_of_mass()[0]
    assert com_x < -0.01
    base = box(0.04, 0.04, 0.03)
    placed = block.transformed(0.0, (0.02 - com_x - 0.003, 0.0, 0.03))
    assert placed.center_of_mass()[0] == pytest.approx(0.017)
    assert stability_margin(placed, [base]) == pytest.approx(0.003)


def test_arch_across_a_gap_is_stable():
    left = box(0.03, 0.03, 0.03).transformed(0.0, (-0.035, 0.0, 0.0))
    right = box(0.03, 0.03, 0.03).transformed(0.0, (0.035, 0.0, 0.0))
    top = arch(0.09, 0.03, 0.04, 0.015, 0.012).transformed(0.0, (0.0, 0.0, 0.03))
    # The legs rest on the two bases (no contact over the 4 cm gap), the COM is between.
    assert stability_margin(top, [left, right]) > 0.01
    assert stability_margin(top, [left]) < 0


def test_small_block_across_a_wide_gap_has_no_support():
    left = box(0.03, 0.03, 0.03).transformed(0.0, (-0.04, 0.0, 0.0))
    right = box(0.03, 0.03, 0.03).transformed(0.0, (0.04, 0.0, 0.0))
    top = box(0.04, 0.03, 0.02).transformed(0.0, (0.0, 0.0, 0.03))
    hull, area = support_polygon(top, [left, right])
    assert area == 0.0 and len(hull) == 0
    assert stability_margin(top, [left, right]) == -np.inf


def test_block_resting_on_a_lower_face_touches_nothing():
    base = box(0.04, 0.04, 0.03)
    top = box(0.02, 0.02, 0.02).transformed(0.0, (0.0, 0.0, 0.035))  # floating 5 mm above
    assert stability_margin(top, [base]) == -np.inf


# ----------------------------------------------------------------------------- dataset
@pytest.mark.slow
def test_deterministic_under_random_state():
    a = make_stacking(20, random_state=3)
    b = make_stacking(20, random_state=3)
    c = make_stacking(20, random_state=4)
    np.testing.assert_array_equal(a.contacts.points, b.contacts.points)
    np.testing.assert_array_equal(a.target, b.target)
    np.testing.assert_array_equal(a.contacts.metadata["origin"], b.contacts.metadata["origin"])
    assert a.contacts.points.shape != c.contacts.points.shape or not np.array_equal(
        a.contacts.points, c.contacts.points
    )


def test_shapes_frames_and_scenes():
    data = make_stacking(12, random_state=0, return_scenes=True)
    X = data.contacts
    assert isinstance(X, ContactSets) and len(X) == 12 and X.n_features == 6
    assert data.target.shape == (12,) and set(np.unique(data.target)) <= {0, 1}
    np.testing.assert_array_equal(X.metadata["axis"], np.tile([0.0, 0.0, -1.0], (12, 1)))
    assert len(data.scenes) == 12
    for i, scene in enumerate(data.scenes):
        assert scene["primary"].shape[1] == 6 and scene["secondary"].shape[1] == 6
        np.testing.assert_allclose(X.metadata["origin"][i], scene["primary"][:, :3].mean(axis=0))
        # Every contact is a point of the top block, near a base point with facing normals.
        c = X[i]
        if len(c):
            assert np.all(np.isin(c[:, 0], scene["primary"][:, 0]))
            d = np.linalg.norm(c[:, None, :3] - scene["secondary"][None, :, :3], axis=2)
            assert np.all(d.min(axis=1) <= 0.004)
        # The labels come from the exact geometry, not from the sampled contacts.
        m = stability_margin(scene["primary_block"], scene["secondary_blocks"])
        assert m == pytest.approx(data.stability_margin[i])
    np.testing.assert_array_equal(data.target, (data.stability_margin > 0).astype(int))
    assert {"layout", "top_shape", "base_shape", "DESCR", "target_names"} <= set(data)


def test_contacts_of_a_stable_scene_face_down():
    data = make_stacking(30, random_state=1)
    normals = data.contacts.points[:, 3:]
    assert np.mean(normals[:, 2] < -0.8) > 0.95


def test_return_X_y():
    X, y = make_stacking(5, random_state=0, return_X_y=True)
    assert isinstance(X, ContactSets) and y.shape == (5,)


@pytest.mark.slow
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_default_dataset_is_balanced(seed):
    data = make_stacking(random_state=seed)
    assert len(data.target) == 60
    assert 0.3 <= data.target.mean() <= 0.7
    assert set(data.layout) == {"single", "gap"}
    assert len(set(data.top_shape)) == 5


def test_not_solvable_by_a_trivial_rule():
    X, y = make_stacking(240, random_state=0, return_X_y=True)
    acc = _difficulty(X, y, seeds=(0,))
    assert acc["majority"] <= 0.55
    assert acc["summary"] >= acc["count"] + 0.08
    assert acc["summary"] >= acc["majority"] + 0.2


@pytest.mark.parametrize(
    "kwargs",
    [
        {"n_samples": 0},
        {"backend": "bullet"},
        {"noise": -1.0},
        {"point_spacing": 0.0},
        {"gap_fraction": 1.5},
    ],
)
def test_bad_parameters_raise(kwargs):
    with pytest.raises(ValueError):
        make_stacking(**kwargs)


@pytest.mark.slow
def test_import_skcontact_loads_no_dataset_and_backend_imports_no_generator():
    import ast
    import subprocess
    import sys
    from pathlib import Path

    import skcontact.datasets._mujoco as backend

    code = (
        "import sys, skcontact; "
        "print([m for m in sys.modules if m.startswith('skcontact.datasets') or m == 'mujoco'])"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"
    # The MuJoCo backend receives the scenes' constants as arguments: it imports no generator.
    tree = ast.parse(Path(backend.__file__).read_text(encoding="utf-8"))
    imported = {
        node.module for node in ast.walk(tree) if isinstance(node, ast.ImportFrom) and node.module
    }
    assert not imported & {"_lifting", "_stacking", "_grasping", "_interactions", "_compare"}
