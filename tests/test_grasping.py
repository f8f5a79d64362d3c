"""Tests of the simulated blind-grasping data set and of its geometry kernels.

The geometry is checked against independent NumPy references (closed-form distances, dense
sampling, optimality conditions); the data set against the definitions it documents (frames,
label rule, contact placement) and against trivial-rule baselines.
"""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from sklearn.dummy import DummyClassifier
from sklearn.model_selection import StratifiedKFold, cross_val_score
from sklearn.pipeline import make_pipeline
from sklearn.preprocessing import StandardScaler
from sklearn.svm import SVC
from sklearn.tree import DecisionTreeClassifier

from skcontact import ContactSets
from skcontact.datasets._grasp_quality import grasp_quality
from skcontact.datasets._grasping import DESCR_ACCURACIES, _summary_features, make_grasping
from skcontact.datasets._hand import (
    BARRETT_LIKE,
    OBJECT_TYPES,
    REFLEX_LIKE,
    closest_point,
    finger_links,
    max_radius,
    plate_distance,
    sdf,
    segment_distance,
)

N = 300


@pytest.fixture(scope="module")
def data():
    return make_grasping(N, random_state=0)


@pytest.fixture(scope="module")
def tactile():
    return make_grasping(N, sensor="tactile", random_state=1)


# ----------------------------------------------------------------------------- references


def ref_sdf(kind, params, x):
    """Independent signed distances (ellipsoid: sign only, see ref_ellipsoid_distance)."""
    x = np.atleast_2d(x)
    a = np.asarray(params)
    if kind == 0:  # box: distance to the clamped point outside, to the nearest face inside
        clamped = np.clip(x, -a, a)
        outside = np.linalg.norm(x - clamped, axis=1)
        inside = -np.min(a - np.abs(x), axis=1)
        return np.where(np.any(np.abs(x) > a, axis=1), outside, inside)
    if kind == 1:
        rho = np.hypot(x[:, 0], x[:, 1])
        dr, dz = rho - a[0], np.abs(x[:, 2]) - a[2]
        outside = np.hypot(np.maximum(dr, 0), np.maximum(dz, 0))
        return np.where((dr > 0) | (dz > 0), outside, np.maximum(dr, dz))
    if kind == 2:
        return np.linalg.norm(x, axis=1) - a[0]
    return ref_ellipsoid_distance(a, x)


def ellipsoid_surface(a, n_u=400, n_v=200):
    u, v = np.meshgrid(np.linspace(0, 2 * np.pi, n_u), np.linspace(0, np.pi, n_v))
    pts = np.stack([np.cos(u) * np.sin(v), np.sin(u) * np.sin(v), np.cos(v)], -1).reshape(-1, 3)
    return pts * a


def ref_ellipsoid_distance(a, x):
    """Distance to a dense surface sample (positive outside, negative inside)."""
    surf = ellipsoid_surface(a)
    d = np.min(np.linalg.norm(x[:, None, :] - surf[None], axis=2), axis=1)
    inside = np.sum((x / a) ** 2, axis=1) < 1
    return np.where(inside, -d, d)


def implicit(kind, params, p):
    """1 on the surface of each primitive."""
    a = np.asarray(params)
    if kind == 0:
        return np.max(np.abs(p) / a, axis=-1)
    if kind == 1:
        return np.maximum(np.hypot(p[..., 0], p[..., 1]) / a[0], np.abs(p[..., 2]) / a[2])
    if kind == 2:
        return np.linalg.norm(p, axis=-1) / a[0]
    return np.sqrt(np.sum((p / a) ** 2, axis=-1))


def point_segment_distance(p, a, b):
    ab = b - a
    t = np.clip(np.dot(p - a, ab) / np.dot(ab, ab), 0, 1)
    return np.linalg.norm(p - (a + t * ab))


def params_for(kind, raw):
    raw = np.asarray(raw, float)
    if kind == 1:
        return np.array([raw[0], raw[0], raw[2]])
    if kind == 2:
        return np.full(3, raw[0])
    return raw


kinds = st.integers(0, 3)
sizes = st.tuples(*[st.floats(0.015, 0.075)] * 3)
points3 = st.tuples(*[st.floats(-0.15, 0.15)] * 3)


# ----------------------------------------------------------------------------- geometry


@settings(max_examples=60, deadline=None)
@given(kind=st.integers(0, 2), raw=sizes, p=points3)
def test_sdf_matches_closed_forms(kind, raw, p):
    params = params_for(kind, raw)
    got = sdf(kind, *params, *p)
    assert got == pytest.approx(ref_sdf(kind, params, np.array(p))[0], abs=1e-12)


@settings(max_examples=15, deadline=None)
@given(raw=sizes, direction=points3, factor=st.floats(1.02, 3.0))
def test_ellipsoid_distance_and_closest_point(raw, direction, factor):
    a = np.asarray(raw)
    v = np.asarray(direction)
    if np.linalg.norm(v) < 1e-3:
        return
    y = v / np.sqrt(np.sum((v / a) ** 2)) * factor  # outside: implicit value = factor
    d = sdf(3, *a, *y)
    x = np.array(closest_point(3, *a, *y)[:3])
    # on the surface, and y - x along the surface normal (optimality of the closest point)
    assert np.sum((x / a) ** 2) == pytest.approx(1.0, abs=1e-9)
    grad = x / a**2
    r = y - x
    assert np.linalg.norm(np.cross(r, grad)) <= 1e-8 * np.linalg.norm(r) * np.linalg.norm(grad)
    assert d == pytest.approx(np.linalg.norm(r), rel=1e-9)
    # no sampled surface point is closer (up to the sampling resolution)
    ref = ref_ellipsoid_distance(a, y[None])[0]
    assert d <= ref + 1e-12
    assert d >= ref - 1e-3
    # points inside have negative distance
    assert sdf(3, *a, *(0.5 * y / factor)) < 0


@settings(max_examples=40, deadline=None)
@given(kind=kinds, raw=sizes, p=points3)
def test_closest_point_lies_on_surface_with_outward_normal(kind, raw, p):
    params = params_for(kind, raw)
    p = np.asarray(p)
    out = closest_point(kind, *params, *p)
    x, n = np.array(out[:3]), np.array(out[3:])
    assert implicit(kind, params, x) == pytest.approx(1.0, abs=1e-9)
    assert np.linalg.norm(n) == pytest.approx(1.0, abs=1e-12)
    assert np.dot(n, x) > 0  # outward: the centre is inside the convex object
    d = sdf(kind, *params, *p)
    if d > 1e-9:
        assert np.linalg.norm(p - x) == pytest.approx(d, rel=1e-9, abs=1e-12)
        assert np.allclose(n, (p - x) / np.linalg.norm(p - x))


@settings(max_examples=30, deadline=None)
@given(kind=kinds, raw=sizes, p=points3, q=points3)
def test_segment_distance_against_dense_sampling(kind, raw, p, q):
    params = params_for(kind, raw)
    p, q = np.asarray(p), np.asarray(q)
    d, s = segment_distance(kind, *params, p, q)
    samples = p + np.linspace(0, 1, 1001)[:, None] * (q - p)
    dense = np.array([sdf(kind, *params, *x) for x in samples])
    # Golden section brackets the minimiser to 0.618**34 < 8e-8 of the segment, and a signed
    # distance is 1-Lipschitz, so d exceeds the true minimum by at most that times |q - p|
    # (reached at a kink, e.g. a segment through a sphere's centre).
    assert d <= dense.min() + 4e-8 * np.linalg.norm(q - p) + 1e-12
    assert d == pytest.approx(sdf(kind, *params, *(p + s * (q - p))), abs=1e-12)
    # sampling error of a 1001-point grid on a convex function is below the grid step
    assert d >= dense.min() - np.linalg.norm(q - p) / 1000


@settings(max_examples=15, deadline=None)
@given(kind=kinds, raw=sizes, o=points3, seed=st.integers(0, 1000))
def test_plate_distance_against_grid(kind, raw, o, seed):
    params = params_for(kind, raw)
    rng = np.random.default_rng(seed)
    R = np.linalg.qr(rng.normal(size=(3, 3)))[0]
    ex, ey = R[:, 0].copy(), R[:, 1].copy()
    o = np.asarray(o)
    d, u, v = plate_distance(kind, *params, o, ex, ey, -0.04, 0.04, -0.03, 0.03)
    uu, vv = np.meshgrid(np.linspace(-0.04, 0.04, 81), np.linspace(-0.03, 0.03, 61))
    grid = o + uu.reshape(-1, 1) * ex + vv.reshape(-1, 1) * ey
    dense = np.array([sdf(kind, *params, *x) for x in grid])
    # golden-section tolerance: 0.618^26 of the 8 cm side (about 3e-7 m)
    assert d <= dense.min() + 1e-6
    assert d >= dense.min() - 1.5e-3
    assert abs(u) <= 0.04 and abs(v) <= 0.03


def test_max_radius_against_sampling():
    kind = np.array([0, 1, 2, 3, 3])
    params = np.array([[0.01, 0.02, 0.03], [0.02, 0.02, 0.05], [0.03] * 3, [0.02, 0.04, 0.03]] * 1)
    params = np.vstack([params, [0.05, 0.02, 0.01]])
    com = np.array(
        [[0.002, -0.001, 0.003], [0.001, 0.0, -0.004], [0.0, 0.001, 0.0], [0] * 3, [0] * 3]
    )
    got = max_radius(kind, params, com)
    rng = np.random.default_rng(0)
    for i in range(5):
        a = params[i]
        if kind[i] == 0:  # the farthest point of a box is a corner
            surf = np.array(np.meshgrid(*[[-1, 1]] * 3)).reshape(3, -1).T * a
        elif kind[i] == 1:  # ... of a cylinder, a point on a rim
            t = np.linspace(0, 2 * np.pi, 100001)
            rim = np.c_[a[0] * np.cos(t), a[0] * np.sin(t), np.full_like(t, a[2])]
            surf = np.vstack([rim, rim * [1, 1, -1]])
        else:  # smooth surfaces: a dense random sample
            v = rng.normal(size=(200000, 3))
            surf = v / np.sqrt(np.sum((v / a) ** 2, axis=1, keepdims=True))
        ref = np.max(np.linalg.norm(surf - com[i], axis=1))
        assert got[i] >= ref - 1e-12
        assert got[i] == pytest.approx(ref, rel=2e-3)


# ----------------------------------------------------------------------------- data set


@pytest.mark.slow
def test_deterministic_under_random_state(data):
    again = make_grasping(N, random_state=0)
    assert np.array_equal(again.contacts.points, data.contacts.points)
    assert np.array_equal(again.contacts.offsets, data.contacts.offsets)
    assert np.array_equal(again.target, data.target)
    assert np.array_equal(again.epsilon, data.epsilon)
    other = make_grasping(N, random_state=1)
    assert not np.array_equal(other.target, data.target) or not np.array_equal(
        other.contacts.counts, data.contacts.counts
    )


def test_bunch_shapes(data):
    n = N
    assert isinstance(data.contacts, ContactSets)
    assert len(data.contacts) == n and data.contacts.n_features == 6
    assert data.target.shape == (n,) and set(np.unique(data.target)) <= {0, 1}
    for key, shape in [
        ("epsilon", (n,)),
        ("volume", (n,)),
        ("object_size", (n, 3)),
        ("object_params", (n, 3)),
        ("max_radius", (n,)),
        ("center_of_mass", (n, 3)),
        ("rotation", (n, 3, 3)),
        ("origin", (n, 3)),
        ("spread", (n,)),
        ("joint_angles", (n, 3, 2)),
    ]:
        assert data[key].shape == shape, key
    assert data.contacts.metadata["rotation"].shape == (n, 3, 3)
    assert data.contacts.metadata["origin"].shape == (n, 3)
    assert data.contact_links.shape == (data.contacts.points.shape[0],)
    assert set(data.object_type) <= set(OBJECT_TYPES)
    R = data.rotation
    assert np.allclose(R @ R.transpose(0, 2, 1), np.eye(3), atol=1e-12)
    assert np.allclose(np.linalg.det(R), 1.0)
    assert "epsilon" in data.DESCR and "Dang and Allen" in data.DESCR
    assert np.all((data.object_size >= 0.03 - 1e-12) & (data.object_size <= 0.15 + 1e-12))


def test_contacts_are_in_the_palm_frame(data):
    world, palm = data.contacts_object, data.contacts
    for i in range(N):
        R, o = data.rotation[i], data.origin[i]
        for pw, pp in zip(world[i], palm[i]):
            assert np.allclose(pp[:3], R.T @ (pw[:3] - o), atol=1e-12)
            assert np.allclose(pp[3:], R.T @ pw[3:], atol=1e-12)


def test_contacts_lie_on_the_object_and_on_the_touching_link(data):
    world = data.contacts_object
    code = {t: i for i, t in enumerate(OBJECT_TYPES)}
    hand = BARRETT_LIKE
    for i in range(N):
        kind = code[data.object_type[i]]
        params = data.object_params[i]
        sets = world[i]
        if not len(sets):
            continue
        assert np.allclose(implicit(kind, params, sets[:, :3]), 1.0, atol=1e-9)
        n = sets[:, 3:]
        assert np.allclose(np.linalg.norm(n, axis=1), 1.0)
        assert np.all(np.sum(n * sets[:, :3], axis=1) > 0)  # outward
        if kind == 2:
            assert np.allclose(n, sets[:, :3] / params[0], atol=1e-9)
        joints, knuckles, tips, _ = finger_links(
            hand, data.rotation[i], data.origin[i], data.spread[i], data.joint_angles[i]
        )
        links = data.contact_links[world.offsets[i] : world.offsets[i + 1]]
        for p, link in zip(sets[:, :3], links):
            if link == 0:  # palm: on the padded palm plate (pad + patch tolerance)
                local = data.rotation[i].T @ (p - data.origin[i])
                half = np.array(hand.palm_half)
                nearest = np.r_[np.clip(local[:2], -half, half), 0.0]
                gap = np.linalg.norm(local - nearest) - hand.palm_pad
                assert local[2] > 0
                assert -1e-6 <= gap <= 1.5e-4, (i, gap)
            else:
                f, distal = (link - 1) // 2, (link - 1) % 2
                a, b = (knuckles[f], tips[f]) if distal else (joints[f], knuckles[f])
                gap = point_segment_distance(p, a, b) - hand.link_radius
                assert -1e-6 <= gap <= hand.link_radius * 0.05, (i, link, gap)


def test_fingers_do_not_penetrate_the_object(data):
    code = {t: i for i, t in enumerate(OBJECT_TYPES)}
    s = np.linspace(0, 1, 201)[:, None]
    for i in range(0, N, 3):
        kind = code[data.object_type[i]]
        joints, knuckles, tips, _ = finger_links(
            BARRETT_LIKE, data.rotation[i], data.origin[i], data.spread[i], data.joint_angles[i]
        )
        for f in range(3):
            pts = np.vstack(
                [
                    joints[f] + s * (knuckles[f] - joints[f]),
                    knuckles[f] + s * (tips[f] - knuckles[f]),
                ]
            )
            d = ref_sdf(kind, data.object_params[i], pts) if kind != 3 else None
            if d is None:
                d = np.array([sdf(3, *data.object_params[i], *x) for x in pts])
            assert d.min() >= BARRETT_LIKE.link_radius - 1e-5, (i, f, d.min())


def test_labels_follow_the_quality_rule(data):
    assert np.array_equal(data.target, (data.epsilon >= 0.07) & (data.volume >= 0.1))
    world, palm = data.contacts_object, data.contacts
    for i in range(0, N, 4):
        c = world[i]
        if not len(c):
            assert data.epsilon[i] == 0 and data.volume[i] == 0
            continue
        q = grasp_quality(c[:, :3], c[:, 3:], data.center_of_mass[i], data.max_radius[i])
        assert (q.epsilon, q.volume) == (data.epsilon[i], data.volume[i])
        # the same grasp seen from the palm frame (a rigid motion) has the same quality
        R, o = data.rotation[i], data.origin[i]
        com_palm = R.T @ (data.center_of_mass[i] - o)
        qp = grasp_quality(palm[i][:, :3], palm[i][:, 3:], com_palm, data.max_radius[i])
        assert qp.epsilon == pytest.approx(q.epsilon, abs=1e-9)
        assert qp.volume == pytest.approx(q.volume, rel=1e-9, abs=1e-12)


def test_class_balance_and_contact_counts(data):
    assert 0.3 <= data.target.mean() <= 0.7
    counts = data.contacts.counts
    assert np.mean((counts >= 2) & (counts <= 10)) >= 0.9
    assert counts.max() <= 16
    # both classes occur at the most common contact counts: the count alone is not the label
    for k in (3, 4):
        assert 0.1 < data.target[counts == k].mean() < 0.9


@pytest.mark.slow
def test_default_size_balance_and_quoted_accuracies():
    d = make_grasping(random_state=0)
    assert len(d.contacts) == 2000
    assert 0.3 <= d.target.mean() <= 0.7
    counts = d.contacts.counts
    assert np.mean((counts >= 2) & (counts <= 10)) >= 0.9
    got = _cv_accuracies(d.contacts, d.target)
    assert np.allclose(got, DESCR_ACCURACIES["contacts"], atol=0.015)
    majority, count_tree, svm = got
    assert svm >= count_tree + 0.1 and count_tree >= majority + 0.05


@pytest.mark.slow
def test_default_size_tactile_quoted_accuracies():
    d = make_grasping(sensor="tactile", random_state=0)
    assert 0.3 <= d.target.mean() <= 0.7
    T = d.tactile
    on = T[:, :, 6] >= 15
    sensed = ContactSets.from_list([T[i][on[i], :6] for i in range(len(T))], n_features=6)
    got = _cv_accuracies(sensed, d.target)
    assert np.allclose(got, DESCR_ACCURACIES["tactile_sensed"], atol=0.015)


@pytest.mark.slow
def test_tactile_variant(tactile):
    T = tactile.tactile
    assert T.shape == (N, 30, 7)
    assert len(tactile.taxel_names) == 30
    assert np.allclose(np.linalg.norm(T[:, :, 3:6], axis=2), 1.0)
    # 8 mm pitch along every finger link (5 proximal + 4 distal taxels)
    for f in range(3):
        prox = T[:, 9 * f : 9 * f + 5, :3]
        dist = T[:, 9 * f + 5 : 9 * f + 9, :3]
        assert np.allclose(np.linalg.norm(np.diff(prox, axis=1), axis=2), 0.008)
        assert np.allclose(np.linalg.norm(np.diff(dist, axis=1), axis=2), 0.008)
    # palm segments: on the palm, normal orthogonal to the palm plane
    assert np.allclose(T[:, 27:, 3:6], [0.0, 0.0, -1.0])
    assert np.allclose(T[:, 27:, 2], REFLEX_LIKE.palm_pad)
    # thresholding at 15 yields contacts in most grasps that touch the object
    sensed = T[:, :, 6] >= 15
    touching = tactile.contacts.counts > 0
    assert np.mean(sensed[touching].any(axis=1)) >= 0.6
    assert 0.3 <= tactile.target.mean() <= 0.7
    # every sensed finger taxel is within the sensing range (4 mm) of the object surface;
    # a sensed palm segment has the object within that range of some point of the segment
    code = {t: i for i, t in enumerate(OBJECT_TYPES)}
    for i in range(N):
        kind = code[tactile.object_type[i]]
        R, o = tactile.rotation[i], tactile.origin[i]
        for j in np.flatnonzero(sensed[i]):
            if j < 27:
                p = R @ T[i, j, :3] + o
                assert sdf(kind, *tactile.object_params[i], *p) <= 0.004 + 1e-9
            else:
                x0, x1, y0, y1 = REFLEX_LIKE.palm_segments[j - 27]
                uu, vv = np.meshgrid(np.linspace(x0, x1, 31), np.linspace(y0, y1, 71))
                local = np.c_[uu.ravel(), vv.ravel(), np.zeros(uu.size)]
                d = [sdf(kind, *tactile.object_params[i], *(R @ q + o)) for q in local]
                assert min(d) <= REFLEX_LIKE.palm_pad + 0.004 + 1e-4


def test_tactile_runs_through_the_extractor(tactile):
    from skcontact import extraction

    X, y = make_grasping(60, sensor="tactile", random_state=1, return_X_y=True)
    Xt = extraction.TactileContactExtractor(threshold=15).fit_transform(X)
    assert len(Xt) == 60 and Xt.n_features == 6
    assert np.array_equal(Xt.counts, (X[:, :, 6] >= 15).sum(axis=1))
    assert y.shape == (60,)


def test_object_frame_contacts_align_to_the_palm_frame(data):
    from skcontact import frames

    aligned = frames.ContactFrameAligner(frame="full").fit_transform(data.contacts_object)
    assert np.allclose(aligned.points, data.contacts.points, atol=1e-12)
    assert np.all((data.standoff >= 0) & (data.standoff <= 0.05))


def test_return_X_y():
    X, y = make_grasping(12, random_state=3, return_X_y=True)
    assert isinstance(X, ContactSets) and len(X) == 12 and y.shape == (12,)
    d = make_grasping(12, random_state=3)
    assert np.array_equal(X.points, d.contacts.points) and np.array_equal(y, d.target)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"n_samples": 0}, "n_samples"),
        ({"sensor": "camera"}, "sensor"),
        ({"mu": -1.0}, "mu"),
        ({"object_types": ("cone",)}, "object_types"),
        ({"size_range": (0.2, 0.1)}, "size_range"),
        ({"approach": "random"}, "approach"),
        ({"standoff_probability": 2.0}, "standoff_probability"),
        ({"thresholds": (0.1,)}, "thresholds"),
    ],
)
def test_invalid_parameters(kwargs, match):
    with pytest.raises(ValueError, match=match):
        make_grasping(**{"n_samples": 5, **kwargs})


def test_single_object_type_and_com_offset():
    d = make_grasping(30, object_types=("sphere",), com_offset=0.5, random_state=0)
    assert set(d.object_type) == {"sphere"}
    # inside the sphere shrunk by one half
    assert np.all(np.linalg.norm(d.center_of_mass, axis=1) <= 0.5 * d.object_params[:, 0])
    assert np.any(d.center_of_mass != 0)
    # the maximum radius is measured from the centre of mass
    expected = d.object_params[:, 0] + np.linalg.norm(d.center_of_mass, axis=1)
    assert np.allclose(d.max_radius, expected)


def _cv_accuracies(sets, y):
    cv = StratifiedKFold(5, shuffle=True, random_state=0)
    features = _summary_features(sets)
    counts = sets.counts[:, None]
    majority = cross_val_score(DummyClassifier(), counts, y, cv=cv).mean()
    count_tree = cross_val_score(
        DecisionTreeClassifier(max_depth=4, random_state=0), counts, y, cv=cv
    ).mean()
    svm = cross_val_score(make_pipeline(StandardScaler(), SVC(C=10)), features, y, cv=cv).mean()
    return majority, count_tree, svm


@pytest.mark.slow
def test_no_trivial_rule():
    d = make_grasping(1000, random_state=2)
    majority, count_tree, svm = _cv_accuracies(d.contacts, d.target)
    assert svm >= majority + 0.15
    assert svm >= count_tree + 0.07
    assert svm <= 0.97  # and not trivially separable either
