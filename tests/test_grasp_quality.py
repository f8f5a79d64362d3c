"""Tests of the epsilon / volume grasp-quality metrics against hand-derived cases and
independent reference computations (polar halfspace intersection, linear programming,
Delaunay simplex volumes)."""

import itertools
import math

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from scipy.optimize import linprog
from scipy.spatial import Delaunay, HalfspaceIntersection

from skcontact.datasets._grasp_quality import (
    GraspQuality,
    grasp_qualities,
    grasp_quality,
    grasp_wrenches,
)

# ----------------------------------------------------------------------------- references


def ref_epsilon_polar(W):
    """Epsilon by duality: 1 / (largest vertex norm of the polar {y: w.y <= 1})."""
    halfspaces = np.hstack([W, -np.ones((len(W), 1))])
    hs = HalfspaceIntersection(halfspaces, np.zeros(W.shape[1]))
    return 1.0 / np.max(np.linalg.norm(hs.intersections, axis=1))


def ref_volume_delaunay(W):
    """Hull volume as the sum of the volumes of a Delaunay triangulation's simplices."""
    tri = Delaunay(W)
    d = W.shape[1]
    total = 0.0
    for simplex in tri.simplices:
        v = W[simplex]
        total += abs(np.linalg.det(v[1:] - v[0])) / math.factorial(d)
    return total


def lp_interior_margin(W):
    """max s such that sum l_j w_j = 0, sum l_j = 1, l_j >= s (> 0 iff origin in rel. interior)."""
    m = len(W)
    # variables: l (m), s; maximise s
    c = np.zeros(m + 1)
    c[-1] = -1.0
    a_eq = np.zeros((W.shape[1] + 1, m + 1))
    a_eq[:-1, :m] = W.T
    a_eq[-1, :m] = 1.0
    b_eq = np.zeros(W.shape[1] + 1)
    b_eq[-1] = 1.0
    a_ub = np.hstack([-np.eye(m), np.ones((m, 1))])  # s - l_j <= 0
    res = linprog(
        c, A_ub=a_ub, b_ub=np.zeros(m), A_eq=a_eq, b_eq=b_eq, bounds=[(None, None)] * (m + 1)
    )
    assert res.status == 0
    return -res.fun


def frictionless_wrenches(points, normals, com, radius):
    """Independent construction of frictionless wrenches: force -n, torque (p - c) x (-n) / r."""
    f = -np.asarray(normals, float)
    return np.hstack([f, np.cross(np.asarray(points, float) - com, f) / radius])


def random_rotation(rng):
    q = rng.normal(size=4)
    q /= np.linalg.norm(q)
    return quaternion_matrix(q)


def quaternion_matrix(q):
    w, x, y, z = q
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


def box_contacts(rng, n, half=(1.0, 0.7, 0.5)):
    """n random contacts on the faces of a box centred at the origin (generic positions)."""
    half = np.asarray(half)
    points = np.empty((n, 3))
    normals = np.zeros((n, 3))
    for i in range(n):
        axis = rng.integers(3)
        sign = rng.choice([-1.0, 1.0])
        p = rng.uniform(-0.9, 0.9, size=3) * half
        p[axis] = sign * half[axis]
        points[i] = p
        normals[i, axis] = sign
    return points, normals


# Seven frictionless contacts on the cube [-1, 1]^3 that achieve force closure (found by a
# search over positions on a half-unit grid; closure is verified below by barycentric
# coordinates, independently of Qhull).
CUBE7_POINTS = np.array(
    [
        [1.0, 0.5, 0.5],
        [-1.0, -0.5, 0.5],
        [0.5, 1.0, 0.5],
        [-0.5, -1.0, -0.5],
        [0.0, 0.5, 1.0],
        [0.5, 0.0, -1.0],
        [-0.5, 0.0, -1.0],
    ]
)
CUBE7_NORMALS = np.array(
    [
        [1.0, 0.0, 0.0],
        [-1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [0.0, -1.0, 0.0],
        [0.0, 0.0, 1.0],
        [0.0, 0.0, -1.0],
        [0.0, 0.0, -1.0],
    ]
)

unit_vectors = st.tuples(*[st.floats(-1, 1, allow_nan=False)] * 3).filter(
    lambda v: np.linalg.norm(v) > 0.1
)
quaternions = st.tuples(*[st.floats(-1, 1, allow_nan=False)] * 4).filter(
    lambda q: np.linalg.norm(q) > 0.1
)


# ----------------------------------------------------------------------------- hand-derived


@settings(max_examples=30, deadline=None)
@given(axis=unit_vectors, mu=st.floats(0.05, 3.0), radius=st.floats(0.01, 10.0))
def test_two_antipodal_contacts_cannot_resist_torque_about_their_axis(axis, mu, radius):
    a = np.asarray(axis) / np.linalg.norm(axis)
    points = np.array([a, -a]) * radius
    q = grasp_quality(points, np.array([a, -a]), np.zeros(3), radius, mu=mu)
    assert q.epsilon == 0.0
    # the wrenches have no torque about the axis: rank 5 -> no 6-D volume either
    W = grasp_wrenches(points, np.array([a, -a]), np.zeros(3), radius, mu=mu)
    assert np.allclose(W[:, 3:] @ a, 0.0, atol=1e-12)
    assert q.volume == 0.0


@settings(max_examples=30, deadline=None)
@given(seed=st.integers(0, 2**31 - 1))
def test_six_frictionless_contacts_never_close(seed):
    rng = np.random.default_rng(seed)
    points, normals = box_contacts(rng, 6)
    q = grasp_quality(points, normals, np.zeros(3), 1.5, mu=0.0)
    assert q == GraspQuality(0.0, 0.0)


def test_seven_frictionless_contacts_on_a_cube_close():
    W = frictionless_wrenches(CUBE7_POINTS, CUBE7_NORMALS, np.zeros(3), math.sqrt(3))
    # barycentric coordinates of the origin in the 6-simplex of the seven wrenches
    system = np.vstack([W.T, np.ones(7)])
    lam = np.linalg.solve(system, np.r_[np.zeros(6), 1.0])
    assert np.all(lam > 0.01)
    q = grasp_quality(CUBE7_POINTS, CUBE7_NORMALS, np.zeros(3), math.sqrt(3), mu=0.0)
    assert q.epsilon > 0
    assert q.epsilon == pytest.approx(ref_epsilon_polar(W), rel=1e-9)
    # volume of a simplex: |det| / 6!
    assert q.volume == pytest.approx(abs(np.linalg.det(W[1:] - W[0])) / 720, rel=1e-9)
    # any six of them do not close
    for keep in itertools.combinations(range(7), 6):
        keep = list(keep)
        sub = grasp_quality(CUBE7_POINTS[keep], CUBE7_NORMALS[keep], np.zeros(3), 1.7, mu=0.0)
        assert sub.epsilon == 0.0


@pytest.mark.parametrize("k", [3, 4])
@settings(max_examples=25, deadline=None)
@given(quat=quaternions, shift=st.tuples(*[st.floats(-5, 5)] * 3), z=st.floats(-0.3, 0.3))
def test_symmetric_sphere_grasp_is_rigid_motion_invariant(k, quat, shift, z):
    # (antipodal contacts meet the tangent rule's 1e-5 rad threshold at |z| = 1e-5, where
    # rounding may pick a different but equally valid cone phase in the moved frame)
    assume(abs(abs(z) - 1e-5) > 1e-9)
    t = 2 * np.pi * np.arange(k) / k
    normals = np.c_[np.cos(t) * np.sqrt(1 - z * z), np.sin(t) * np.sqrt(1 - z * z), np.full(k, z)]
    radius = 0.04
    points = radius * normals
    com = np.zeros(3)
    q0 = grasp_quality(points, normals, com, radius, mu=1.0)
    assert q0.epsilon > 0 and q0.volume > 0
    R = quaternion_matrix(np.asarray(quat) / np.linalg.norm(quat))
    s = np.asarray(shift)
    q1 = grasp_quality(points @ R.T + s, normals @ R.T, com @ R.T + s, radius, mu=1.0)
    assert abs(q1.epsilon - q0.epsilon) <= 1e-9
    assert abs(q1.volume - q0.volume) <= 1e-9 * max(1.0, q0.volume)


def test_friction_is_needed_for_three_contacts():
    t = 2 * np.pi * np.arange(3) / 3
    n = np.c_[np.cos(t), np.sin(t), np.zeros(3)]
    assert grasp_quality(n, n, np.zeros(3), 1.0, mu=0.0) == GraspQuality(0.0, 0.0)
    assert grasp_quality(n, n, np.zeros(3), 1.0, mu=0.5).epsilon > 0


# ----------------------------------------------------------------------------- references


def _grasps_with_closure(n_grasps, seed):
    rng = np.random.default_rng(seed)
    out = []
    while len(out) < n_grasps:
        k = rng.integers(3, 6)
        points, normals = box_contacts(rng, k)
        com = rng.uniform(-0.2, 0.2, size=3)
        mu = rng.uniform(0.3, 1.2)
        n_edges = int(rng.integers(3, 9))
        q = grasp_quality(points, normals, com, 1.4, mu=mu, n_edges=n_edges)
        if q.epsilon > 0:
            W = grasp_wrenches(points, normals, com, 1.4, mu=mu, n_edges=n_edges)
            out.append((q, W))
    return out


@pytest.mark.parametrize("seed", [0, 1])
def test_epsilon_matches_polar_halfspace_reference(seed):
    rng = np.random.default_rng(seed)
    for q, W in _grasps_with_closure(6, seed):
        assert q.epsilon == pytest.approx(ref_epsilon_polar(W), rel=1e-8)
        # the support function is at least epsilon in every direction
        u = rng.normal(size=(2000, 6))
        u /= np.linalg.norm(u, axis=1, keepdims=True)
        assert np.min(np.max(u @ W.T, axis=1)) >= q.epsilon - 1e-12


@pytest.mark.parametrize("seed", [2, 3])
def test_volume_matches_delaunay_reference(seed):
    for q, W in _grasps_with_closure(3, seed):
        assert q.volume == pytest.approx(ref_volume_delaunay(W), rel=1e-8)


def test_force_closure_agrees_with_linear_program():
    rng = np.random.default_rng(7)
    n_closed = n_open = 0
    for _ in range(40):
        points, normals = box_contacts(rng, int(rng.integers(2, 6)))
        mu = rng.uniform(0.1, 1.0)
        q = grasp_quality(points, normals, np.zeros(3), 1.3, mu=mu, n_edges=6)
        W = grasp_wrenches(points, normals, np.zeros(3), 1.3, mu=mu, n_edges=6)
        full_rank = np.linalg.matrix_rank(W - W.mean(axis=0), tol=1e-9) == 6
        closed = full_rank and lp_interior_margin(W) > 1e-9
        assert (q.epsilon > 0) == closed
        n_closed += closed
        n_open += not closed
    assert n_closed > 5 and n_open > 5  # both cases exercised


@settings(max_examples=30, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), k=st.integers(1, 5), mu=st.floats(0.0, 1.5))
def test_adding_a_contact_never_decreases_the_metrics(seed, k, mu):
    rng = np.random.default_rng(seed)
    points, normals = box_contacts(rng, k + 1)
    com = rng.uniform(-0.1, 0.1, size=3)
    q_less = grasp_quality(points[:k], normals[:k], com, 1.4, mu=mu)
    q_more = grasp_quality(points, normals, com, 1.4, mu=mu)
    assert q_more.epsilon >= q_less.epsilon - 1e-12
    assert q_more.volume >= q_less.volume * (1 - 1e-9) - 1e-15


@settings(max_examples=20, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), mu1=st.floats(0.05, 1.0), factor=st.floats(1.0, 3.0))
def test_more_friction_never_decreases_the_metrics(seed, mu1, factor):
    # u + mu1 t = (mu1/mu2)(u + mu2 t) + (1 - mu1/mu2) u and u is the mean of the mu2 edges,
    # so the cones (hence the wrench spaces) are nested
    rng = np.random.default_rng(seed)
    points, normals = box_contacts(rng, 4)
    q1 = grasp_quality(points, normals, np.zeros(3), 1.4, mu=mu1)
    q2 = grasp_quality(points, normals, np.zeros(3), 1.4, mu=mu1 * factor)
    assert q2.epsilon >= q1.epsilon - 1e-12
    assert q2.volume >= q1.volume * (1 - 1e-9) - 1e-15


@settings(max_examples=20, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), scale=st.floats(1e-3, 1e3))
def test_metrics_are_scale_invariant(seed, scale):
    # torques are divided by the maximum radius, so scaling the object changes nothing
    rng = np.random.default_rng(seed)
    points, normals = box_contacts(rng, 5)
    com = rng.uniform(-0.1, 0.1, size=3)
    q1 = grasp_quality(points, normals, com, 1.4)
    q2 = grasp_quality(points * scale, normals, com * scale, 1.4 * scale)
    assert q2.epsilon == pytest.approx(q1.epsilon, rel=1e-9, abs=1e-14)
    assert q2.volume == pytest.approx(q1.volume, rel=1e-9, abs=1e-14)


# ----------------------------------------------------------------------------- wrenches


@settings(max_examples=30, deadline=None)
@given(
    seed=st.integers(0, 2**31 - 1),
    mu=st.one_of(st.just(0.0), st.floats(1e-3, 2.0)),
    n_edges=st.integers(3, 12),
)
def test_wrench_structure(seed, mu, n_edges):
    rng = np.random.default_rng(seed)
    points, normals = box_contacts(rng, 3)
    com = rng.uniform(-0.1, 0.1, size=3)
    W = grasp_wrenches(points, normals, com, 2.0, mu=mu, n_edges=n_edges)
    per = 1 if mu == 0 else n_edges
    assert W.shape == (3 * per, 6)
    for i in range(3):
        f = W[i * per : (i + 1) * per, :3]
        u = -normals[i]
        # unit normal component (not renormalised), tangential part of length mu
        assert np.allclose(f @ u, 1.0)
        tang = f - np.outer(f @ u, u)
        assert np.allclose(np.linalg.norm(tang, axis=1), mu)
        if mu > 0:
            # evenly spaced edges: consecutive tangential parts differ by 2 pi / n_edges
            cosines = np.sum(tang * np.roll(tang, -1, axis=0), axis=1) / mu**2
            assert np.allclose(cosines, np.cos(2 * np.pi / n_edges))
        torque = np.cross(points[i] - com, f) / 2.0
        assert np.allclose(W[i * per : (i + 1) * per, 3:], torque)


# ----------------------------------------------------------------------------- corner cases


def test_empty_and_tiny_grasps_give_zero():
    assert grasp_quality(np.empty((0, 3)), np.empty((0, 3)), np.zeros(3), 1.0) == (0.0, 0.0)
    assert grasp_quality([[1.0, 0, 0]], [[1.0, 0, 0]], np.zeros(3), 1.0) == (0.0, 0.0)
    # identical contacts repeated: still one cone, no closure
    p = np.repeat([[1.0, 0.0, 0.0]], 5, axis=0)
    assert grasp_quality(p, p, np.zeros(3), 1.0) == (0.0, 0.0)


def test_coplanar_frictionless_contacts_are_degenerate():
    t = 2 * np.pi * np.arange(8) / 8
    n = np.c_[np.cos(t), np.sin(t), np.zeros(8)]
    assert grasp_quality(n, n, np.zeros(3), 1.0, mu=0.0) == (0.0, 0.0)


def test_non_unit_normals_are_renormalised_with_a_warning():
    t = 2 * np.pi * np.arange(3) / 3
    n = np.c_[np.cos(t), np.sin(t), np.zeros(3)]
    with pytest.warns(UserWarning, match="renormalised"):
        q = grasp_quality(n, 3.0 * n, np.zeros(3), 1.0)
    assert q == grasp_quality(n, n, np.zeros(3), 1.0)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"points": np.zeros((2, 2))}, "points must have shape"),
        ({"normals": np.ones((3, 3))}, "same shape"),
        ({"normals": np.zeros((2, 3))}, "zero-length normal"),
        ({"points": np.full((2, 3), np.nan)}, "finite"),
        ({"center_of_mass": np.zeros(2)}, "center_of_mass"),
        ({"max_radius": 0.0}, "max_radius"),
        ({"mu": -1.0}, "mu"),
        ({"n_edges": 2}, "n_edges"),
        ({"n_edges": 4.5}, "n_edges"),
    ],
)
def test_invalid_input(kwargs, match):
    args = {
        "points": np.eye(3)[:2],
        "normals": np.eye(3)[:2],
        "center_of_mass": np.zeros(3),
        "max_radius": 1.0,
    }
    args.update(kwargs)
    with pytest.raises(ValueError, match=match):
        grasp_quality(**args)


def test_grasp_qualities_matches_single_calls_and_names_bad_grasp():
    rng = np.random.default_rng(3)
    sets, coms = [], []
    for _ in range(5):
        points, normals = box_contacts(rng, int(rng.integers(0, 5)))
        sets.append(np.hstack([points, normals]))
        coms.append(rng.uniform(-0.1, 0.1, 3))
    q = grasp_qualities(sets, np.array(coms), np.full(5, 1.4), mu=0.8)
    for i in range(5):
        qi = grasp_quality(sets[i][:, :3], sets[i][:, 3:], coms[i], 1.4, mu=0.8)
        assert (q.epsilon[i], q.volume[i]) == qi
    bad = [s.copy() for s in sets]
    bad.append(np.array([[1.0, 0, 0, 0, 0, 0]]))
    with pytest.raises(ValueError, match="Grasp 5"):
        grasp_qualities(bad, np.zeros(3), 1.0)
    with pytest.raises(ValueError, match="center_of_mass"):
        grasp_qualities(sets, np.zeros((2, 3)), 1.0)
