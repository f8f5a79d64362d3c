"""Tests for skcontact.frames: interaction frames (paper Section 2.2)."""

import warnings

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp
from sklearn.base import BaseEstimator, TransformerMixin, clone
from sklearn.model_selection import GridSearchCV, KFold, cross_val_score
from sklearn.pipeline import Pipeline
from sklearn.svm import SVC

from skcontact import ContactSets
from skcontact.frames import ContactFrameAligner, interaction_frame

# ---------------------------------------------------------------------------- helpers


def rotation_from_quaternion(q):
    q = np.asarray(q, dtype=np.float64)
    q = q / np.linalg.norm(q)
    w, x, y, z = q
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


def rodrigues(axis, angle):
    a = np.asarray(axis, dtype=np.float64)
    a = a / np.linalg.norm(a)
    K = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
    return np.eye(3) + np.sin(angle) * K + (1 - np.cos(angle)) * K @ K


def reference_axis_frame(P, rho, a, left=False):
    """The paper's recipe, written independently with a 3x3 eigendecomposition."""
    a = np.asarray(a, dtype=np.float64) / np.linalg.norm(a)
    Q = P - rho
    proj = Q - np.outer(Q @ a, a)
    S = proj.T @ proj / len(P)
    w, V = np.linalg.eigh(S)
    ay = V[:, -1]
    if np.sum(Q @ ay) < 0:
        ay = -ay
    az = np.cross(a, ay)
    if left:
        az = -az
    return np.column_stack([a, ay, az]), w


def well_posed(P, rho, a, margin=1e-3):
    """Whether the top eigenvalue is separated and the sign rule decided (no tie-breaks)."""
    R, w = reference_axis_frame(P, rho, a)
    if w[-1] <= 1e-12:
        return False
    if w[-1] - w[-2] <= margin * w[-1]:
        return False
    proj = (P - rho) @ R[:, 1]
    return np.sum(proj) > margin * np.sum(np.abs(proj))


coords = st.floats(-1.0, 1.0, allow_nan=False, allow_subnormal=False)
quaternions = hnp.arrays(np.float64, 4, elements=coords).filter(lambda q: np.linalg.norm(q) > 0.1)
vectors = hnp.arrays(np.float64, 3, elements=coords)
axes = vectors.filter(lambda v: np.linalg.norm(v) > 0.1)


@st.composite
def contact_set(draw, d=6):
    n = draw(st.integers(2, 9))
    pos = draw(hnp.arrays(np.float64, (n, 3), elements=coords))
    nrm = draw(hnp.arrays(np.float64, (n, 3), elements=coords))
    assume(np.all(np.linalg.norm(nrm, axis=1) > 0.1))
    nrm = nrm / np.linalg.norm(nrm, axis=1, keepdims=True)
    return np.hstack([pos, nrm])


class MeanRBFKernel(TransformerMixin, BaseEstimator):
    """Test-local kernel on sets: RBF between the sets' mean contact vectors."""

    def __init__(self, gamma=1.0):
        self.gamma = gamma

    def _means(self, X):
        X = X if isinstance(X, ContactSets) else ContactSets.from_list(X)
        counts = np.maximum(X.counts, 1)[:, None]
        rep = np.repeat(np.arange(len(X)), X.counts)
        sums = np.zeros((len(X), X.n_features))
        np.add.at(sums, rep, X.points)
        return sums / counts

    def fit(self, X, y=None):
        self.means_ = self._means(X)
        return self

    def transform(self, X):
        m = self._means(X)
        d2 = ((m[:, None, :] - self.means_[None, :, :]) ** 2).sum(-1)
        return np.exp(-self.gamma * d2)


# ---------------------------------------------------------------------------- geometry


@settings(max_examples=60, deadline=None)
@given(P=contact_set(), rho=vectors, a=axes, left=st.booleans())
def test_axis_frame_matches_independent_reference(P, rho, a, left):
    assume(well_posed(P[:, :3], rho, a))
    R, origin = interaction_frame(P[:, :3], rho, a, handedness="left" if left else "right")
    R_ref, _ = reference_axis_frame(P[:, :3], rho, a, left=left)
    np.testing.assert_allclose(origin, rho)
    np.testing.assert_allclose(R, R_ref, atol=1e-9)


@settings(max_examples=60, deadline=None)
@given(P=contact_set(), rho=vectors, a=axes, left=st.booleans())
def test_frame_orthonormal_handedness_and_sign_rule(P, rho, a, left):
    R, _ = interaction_frame(P[:, :3], rho, a, handedness="left" if left else "right")
    assert np.all(np.isfinite(R))
    np.testing.assert_allclose(R.T @ R, np.eye(3), atol=1e-12)
    assert np.isclose(np.linalg.det(R), -1.0 if left else 1.0)
    np.testing.assert_allclose(R[:, 0], a / np.linalg.norm(a), atol=1e-15)
    q = P[:, :3] - rho
    proj = q - np.outer(q @ R[:, 0], R[:, 0])
    if (proj**2).sum() <= 1e-18 * (q**2).sum():
        # Documented degenerate case (no spread in the plane): the reference direction.
        a_hat = a / np.linalg.norm(a)
        e = np.eye(3)[np.argmin(np.abs(a_hat))]
        r = e - (e @ a_hat) * a_hat
        np.testing.assert_allclose(R[:, 1], r / np.linalg.norm(r), atol=1e-12)
    else:
        # The sign rule (with the tolerance of the documented undecided case).
        side = q @ R[:, 1]
        assert side.sum() >= -1e-9 * np.sqrt(len(P) * (proj**2).sum()) * (1 + 1e-6)


@settings(max_examples=40, deadline=None)
@given(
    sets=st.lists(contact_set(), min_size=1, max_size=3),
    origins=st.lists(vectors, min_size=3, max_size=3),
    ax=st.lists(axes, min_size=3, max_size=3),
    q=quaternions,
    t=vectors,
)
def test_axis_mode_invariant_to_rigid_motion(sets, origins, ax, q, t):
    n = len(sets)
    origins, ax = np.array(origins[:n]), np.array(ax[:n])
    for P, o, a in zip(sets, origins, ax):
        assume(well_posed(P[:, :3], o, a))
    Q = rotation_from_quaternion(q)
    moved = [np.hstack([P[:, :3] @ Q.T + t, P[:, 3:] @ Q.T]) for P in sets]
    X = ContactSets.from_list(sets, metadata={"origin": origins, "axis": ax})
    Y = ContactSets.from_list(moved, metadata={"origin": origins @ Q.T + t, "axis": ax @ Q.T})
    aligner = ContactFrameAligner(origin="metadata", axis="metadata")
    Xt, Yt = aligner.fit_transform(X), aligner.fit_transform(Y)
    np.testing.assert_allclose(Yt.points, Xt.points, atol=1e-10)
    np.testing.assert_allclose(
        Yt.metadata["frame_rotation"], Q @ Xt.metadata["frame_rotation"], atol=1e-10
    )


@settings(max_examples=40, deadline=None)
@given(P=contact_set(), o=vectors, a=axes, angle=st.floats(-np.pi, np.pi))
def test_axis_mode_invariant_to_rotation_about_axis(P, o, a, angle):
    assume(well_posed(P[:, :3], o, a))
    Rot = rodrigues(a, angle)
    moved = np.hstack([(P[:, :3] - o) @ Rot.T + o, P[:, 3:] @ Rot.T])
    meta = {"origin": o[None], "axis": a[None]}
    aligner = ContactFrameAligner()
    Xt = aligner.fit_transform(ContactSets.from_list([P], metadata=meta))
    Yt = aligner.fit_transform(ContactSets.from_list([moved], metadata=meta))
    np.testing.assert_allclose(Yt.points, Xt.points, atol=1e-10)


@settings(max_examples=40, deadline=None)
@given(P=contact_set(), o=vectors, q0=quaternions, q=quaternions, t=vectors)
def test_full_mode_invariant_to_rigid_motion(P, o, q0, q, t):
    R0, Q = rotation_from_quaternion(q0), rotation_from_quaternion(q)
    X = ContactSets.from_list([P], metadata={"origin": o[None], "rotation": R0[None]})
    moved = np.hstack([P[:, :3] @ Q.T + t, P[:, 3:] @ Q.T])
    Y = ContactSets.from_list([moved], metadata={"origin": (Q @ o + t)[None], "rotation": [Q @ R0]})
    aligner = ContactFrameAligner(frame="full")
    np.testing.assert_allclose(aligner.transform(Y).points, aligner.transform(X).points, atol=1e-10)


def test_full_frame_by_hand_d9_and_passthrough():
    rng = np.random.default_rng(0)
    sets = [rng.normal(size=(k, 9)) for k in (3, 0, 5)]
    R = np.stack([rotation_from_quaternion(rng.normal(size=4)) for _ in sets])
    o = rng.normal(size=(3, 3))
    X = ContactSets.from_list(sets, metadata={"rotation": R, "origin": o})
    # Random columns 3:9, not normals: rotated only, never renormalised.
    aligner = ContactFrameAligner(frame="full", origin="metadata", normal_columns=None)
    Xt = aligner.fit_transform(X)
    for i, P in enumerate(sets):
        expected = np.empty_like(P)
        for j, row in enumerate(P):
            expected[j, :3] = R[i].T @ (row[:3] - o[i])
            expected[j, 3:6] = R[i].T @ row[3:6]
            expected[j, 6:9] = R[i].T @ row[6:9]
        np.testing.assert_allclose(Xt[i], expected, atol=1e-12)
    np.testing.assert_array_equal(Xt.metadata["frame_rotation"], R)
    np.testing.assert_array_equal(Xt.metadata["frame_origin"], o)

    # Custom layout: reading in column 0 passes through, positions in 4:7, normal in 1:4.
    P = rng.normal(size=(4, 7))
    Rc = rotation_from_quaternion([1.0, 2.0, 3.0, 4.0])
    oc = np.array([0.5, -1.0, 2.0])
    aligner = ContactFrameAligner(
        frame="full",
        rotation=Rc,
        origin=oc,
        position_columns=[4, 5, 6],
        direction_columns=[(1, 2, 3)],
    )
    out = aligner.fit_transform([P])[0]
    np.testing.assert_array_equal(out[:, 0], P[:, 0])
    np.testing.assert_allclose(out[:, 4:7], (P[:, 4:7] - oc) @ Rc, atol=1e-12)
    np.testing.assert_allclose(out[:, 1:4], P[:, 1:4] @ Rc, atol=1e-12)


def test_default_columns_d3_and_mean_origin():
    P = np.array([[1.0, 0.0, 0.0], [3.0, 0.0, 2.0], [2.0, 1.0, 1.0]])
    Xt = ContactFrameAligner(frame="full", rotation=np.eye(3), origin="mean").fit_transform([P])
    np.testing.assert_allclose(Xt[0], P - P.mean(axis=0))
    np.testing.assert_allclose(Xt.metadata["frame_origin"], [P.mean(axis=0)])


def test_auto_defaults_use_metadata_or_mean_and_gravity():
    P = np.array([[1.0, 0.0, 0.0, 0, 0, 1], [-0.5, 0.0, 1.0, 0, 0, 1]])
    meta_o = np.array([[0.0, 0.0, 0.0]])
    auto = ContactFrameAligner().fit_transform(
        ContactSets.from_list([P], metadata={"origin": meta_o})
    )
    explicit = ContactFrameAligner(origin=[0, 0, 0], axis=[0, 0, -1]).fit_transform([P])
    np.testing.assert_array_equal(auto.points, explicit.points)
    auto_mean = ContactFrameAligner().fit_transform([P])
    np.testing.assert_allclose(auto_mean.metadata["frame_origin"], [P[:, :3].mean(axis=0)])
    # Gravity is the first axis: the first coordinate is the depth below the origin.
    np.testing.assert_allclose(explicit[0][:, 0], -P[:, 2])


# ---------------------------------------------------------------------------- degenerate cases


@pytest.mark.parametrize(
    "points, expected_ay",
    [
        (np.empty((0, 3)), [1.0, 0.0, 0.0]),  # empty: reference e_x (smallest |a_k|, k=0)
        (np.array([[0.0, 0.0, 0.0]]), [1.0, 0.0, 0.0]),  # single contact at the origin
        (np.array([[0.0, 0.0, 1.0], [0.0, 0.0, -2.0]]), [1.0, 0.0, 0.0]),  # all on the axis
        (np.array([[0.0, 2.0, 5.0]]), [0.0, 1.0, 0.0]),  # single contact: towards it
        # isotropic square around the axis with zero mean: reference direction
        (np.array([[1.0, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0]]), [1.0, 0.0, 0.0]),
        # isotropic second moments, non-zero mean: direction of the mean
        (np.array([[1.0, 0, 0], [0, 1, 0]]), [2**-0.5, 2**-0.5, 0.0]),
        # symmetric pair along y: sign undecided, angle +90 deg from e_x towards a_x x e_x
        (np.array([[0.0, 1, 0], [0, -1, 0]]), [0.0, -1.0, 0.0]),
        (np.array([[1.0, 0, 3], [-1, 0, -3]]), [1.0, 0.0, 0.0]),
    ],
)
def test_degenerate_sets_documented_frame(points, expected_ay):
    a = np.array([0.0, 0.0, -1.0])
    R, _ = interaction_frame(points, origin=np.zeros(3), axis=a)
    assert np.all(np.isfinite(R))
    np.testing.assert_allclose(R[:, 0], a)
    np.testing.assert_allclose(R[:, 1], expected_ay, atol=1e-12)
    np.testing.assert_allclose(R[:, 2], np.cross(a, expected_ay), atol=1e-12)
    # Deterministic: the same call gives the same bits.
    R2, _ = interaction_frame(points.copy(), origin=np.zeros(3), axis=a)
    np.testing.assert_array_equal(R, R2)


def test_degenerate_reference_rule_and_custom_reference():
    # axis along e_x: the world axis with smallest |a_k| is e_y (lowest k on ties).
    R, _ = interaction_frame(np.empty((0, 3)), origin=np.zeros(3), axis=[2.0, 0.0, 0.0])
    np.testing.assert_allclose(R[:, 1], [0.0, 1.0, 0.0])
    # Tilted axis: the reference is projected onto the plane.
    a = np.array([0.1, 0.5, -1.0])
    R, _ = interaction_frame(np.empty((0, 3)), origin=np.zeros(3), axis=a)
    a_hat = a / np.linalg.norm(a)
    r = np.array([1.0, 0.0, 0.0]) - a_hat[0] * a_hat
    np.testing.assert_allclose(R[:, 1], r / np.linalg.norm(r), atol=1e-15)
    # A user reference; one parallel to the axis falls back to the world rule.
    R, _ = interaction_frame(np.empty((0, 3)), np.zeros(3), [0, 0, -1], reference=[1, 1, 5])
    np.testing.assert_allclose(R[:, 1], [2**-0.5, 2**-0.5, 0.0])
    R, _ = interaction_frame(np.empty((0, 3)), np.zeros(3), [0, 0, -1], reference=[0, 0, 3])
    np.testing.assert_allclose(R[:, 1], [1.0, 0.0, 0.0])


def test_degenerate_sets_in_aligner_finite_and_mean_origin_of_empty_set():
    X = ContactSets.from_list([np.empty((0, 6)), np.array([[1.0, 2, 3, 0, 0, 1]]), np.ones((3, 6))])
    Xt = ContactFrameAligner(origin="mean").fit_transform(X)
    assert np.all(np.isfinite(Xt.points)) and np.all(np.isfinite(Xt.metadata["frame_rotation"]))
    np.testing.assert_array_equal(Xt.metadata["frame_origin"][0], np.zeros(3))
    np.testing.assert_allclose(Xt[1][:, :3], 0.0)  # a single contact at its own mean
    np.testing.assert_allclose(Xt[2][:, :3], 0.0)  # identical contacts
    for R in Xt.metadata["frame_rotation"]:
        np.testing.assert_allclose(R.T @ R, np.eye(3), atol=1e-12)
    # A dataset without samples.
    empty = ContactFrameAligner().fit_transform(ContactSets.from_list([], n_features=6))
    assert len(empty) == 0 and empty.metadata["frame_rotation"].shape == (0, 3, 3)


def test_huge_and_tiny_scales_are_scale_invariant():
    rng = np.random.default_rng(3)
    P = rng.normal(size=(6, 3))
    R, _ = interaction_frame(P, np.zeros(3), [0, 0, -1])
    for scale in (1e-150, 1e-8, 1e8, 1e150):
        Rs, _ = interaction_frame(P * scale, np.zeros(3), [0, 0, -1])
        np.testing.assert_allclose(Rs, R, atol=1e-12)


# ---------------------------------------------------------------------------- errors


def test_errors_name_the_problem():
    X = ContactSets.from_list([np.ones((2, 6)), np.ones((1, 6))])
    with pytest.raises(ValueError, match="no metadata entry 'axis'"):
        ContactFrameAligner(axis="metadata").fit(X)
    with pytest.raises(ValueError, match="no metadata entry 'rotation'"):
        ContactFrameAligner(frame="full").fit(X)
    Xa = ContactSets.from_list(list(X), metadata={"axis": [[0, 0, 1.0], [0, 0, 0.0]]})
    with pytest.raises(ValueError, match="Sample 1: metadata\\['axis'\\] is a zero vector"):
        ContactFrameAligner().fit(Xa)
    bad = np.stack([np.eye(3), 2 * np.eye(3)])
    Xr = ContactSets.from_list(list(X), metadata={"rotation": bad})
    with pytest.raises(ValueError, match="Sample 1: .* not orthonormal"):
        ContactFrameAligner(frame="full").transform(Xr)
    with pytest.raises(ValueError, match="'frame' parameter of ContactFrameAligner"):
        ContactFrameAligner(frame="palm").fit(X)
    with pytest.raises(ValueError, match="'handedness' parameter of ContactFrameAligner"):
        ContactFrameAligner(handedness="up").fit(X)
    with pytest.raises(ValueError, match="default columns"):
        ContactFrameAligner().fit([np.ones((2, 7))])
    with pytest.raises(ValueError, match="overlap"):
        ContactFrameAligner(direction_columns=[(2, 3, 4)]).fit(X)
    with pytest.raises(ValueError, match="lie in"):
        ContactFrameAligner(direction_columns=[(6, 7, 8)]).fit(X)
    with pytest.raises(ValueError, match="'origin' parameter of ContactFrameAligner"):
        ContactFrameAligner(origin="centre").fit(X)
    with pytest.raises(ValueError, match="axis must be a non-zero"):
        ContactFrameAligner(axis=[0, 0, 0]).fit(X)
    with pytest.raises(ValueError, match="6 features, but 3"):
        ContactFrameAligner().fit([np.ones((2, 3))]).transform(X)
    with pytest.raises(ValueError, match="axis must be a non-zero"):
        interaction_frame(np.ones((2, 3)), None, [0, 0, 0])
    with pytest.raises(ValueError, match="shape \\(n_contacts, 3\\)"):
        interaction_frame(np.ones((2, 6)))


def test_error_names_sample_of_view_only():
    # A bad row outside the view must not break transforming the view.
    meta = {"axis": np.array([[0, 0, 1.0], [0, 0, 0.0], [1.0, 0, 0]])}
    X = ContactSets.from_list([np.ones((2, 6)), np.ones((2, 6)), np.ones((1, 6))], metadata=meta)
    out = ContactFrameAligner().transform(X[[0, 2]])
    assert np.all(np.isfinite(out.points))
    with pytest.raises(ValueError, match="Sample 0"):
        ContactFrameAligner().transform(X[[1, 2]])


# ---------------------------------------------------------------------------- sklearn integration


def make_rotated_dataset(n=60, seed=0):
    """Sets whose class shows only in the aligned frame (random yaw about gravity)."""
    rng = np.random.default_rng(seed)
    sets, y, origins = [], [], []
    for i in range(n):
        label = i % 2
        m = rng.integers(3, 8)
        # Aligned frame: a_x = gravity (depth), a_y = main radial direction.
        depth = rng.normal(0.0, 0.01, m) + (0.05 if label else -0.05)
        radial = rng.choice([-1.0, 1.0], m) * rng.uniform(0.05, 0.1, m)
        radial[0] = abs(radial[0]) + 0.2  # the mean lies on the positive side
        side = rng.normal(0.0, 0.005, m)
        yaw = rng.uniform(0, 2 * np.pi)
        c, s = np.cos(yaw), np.sin(yaw)
        o = rng.normal(size=3)
        pos = o + np.column_stack([c * radial - s * side, s * radial + c * side, -depth])
        normals = np.tile([0.0, 0.0, 1.0], (m, 1))
        sets.append(np.hstack([pos, normals]))
        y.append(label)
        origins.append(o)
    return ContactSets.from_list(sets, metadata={"origin": np.array(origins)}), np.array(y)


def test_pipeline_and_grid_search_with_contact_sets():
    X, y = make_rotated_dataset()
    pipe = Pipeline(
        [
            ("aligner", ContactFrameAligner()),
            ("kernel", MeanRBFKernel()),
            ("svc", SVC(kernel="precomputed")),
        ]
    )
    search = GridSearchCV(
        pipe,
        {"kernel__gamma": [10.0, 100.0], "aligner__handedness": ["right", "left"]},
        cv=KFold(3, shuffle=True, random_state=0),
    )
    search.fit(X, y)
    assert search.best_score_ >= 0.9
    assert search.predict(X[:5]).shape == (5,)
    # clone keeps parameters exactly.
    assert clone(pipe).get_params()["aligner__origin"] == "auto"
    scores = cross_val_score(pipe, X, y, cv=3)
    assert np.all(np.isfinite(scores))


def test_provenance_two_folds_share_derived_source():
    X, _ = make_rotated_dataset(n=20)
    aligner = ContactFrameAligner()
    full = aligner.fit_transform(X)
    train, test = next(KFold(4, shuffle=True, random_state=1).split(np.arange(len(X))))
    a, b = aligner.fit(X[train]).transform(X[train]), aligner.transform(X[test])
    assert a.source == b.source == full.source != X.source
    np.testing.assert_array_equal(a.indices, train)
    np.testing.assert_array_equal(b.indices, test)
    for local, glob in enumerate(test):
        np.testing.assert_array_equal(b[local], full[int(glob)])
    # Another parameter setting derives another dataset.
    other = clone(aligner).set_params(handedness="left").transform(X[test])
    assert other.source != b.source
    # A clone with equal parameters derives the same one.
    assert clone(aligner).transform(X[test]).source == b.source


def test_aligner_output_frames_match_function():
    X, _ = make_rotated_dataset(n=6)
    Xt = ContactFrameAligner().fit_transform(X)
    for i in range(len(X)):
        R, o = interaction_frame(X[i][:, :3], X.metadata["origin"][i], [0, 0, -1])
        np.testing.assert_allclose(Xt.metadata["frame_rotation"][i], R, atol=1e-13)
        np.testing.assert_allclose(Xt[i][:, :3], (X[i][:, :3] - o) @ R, atol=1e-13)
        np.testing.assert_allclose(Xt[i][:, 3:], X[i][:, 3:] @ R, atol=1e-13)


def test_sklearn_tags_and_stateless():
    tags = ContactFrameAligner().__sklearn_tags__()
    assert tags.requires_fit is False
    out = ContactFrameAligner().transform([np.ones((1, 3))])
    assert out.n_features == 3


# ---------------------------------------------------------------------------- issue #20 item 6


def test_overflowing_axis_is_normalised_not_replaced_by_gravity():
    P = np.array([[0.0, 1.0, 0.2, 0, 0, 1], [0.0, -0.5, 0.3, 0, 0, 1], [0.1, 0.7, 0.0, 0, 0, 1]])
    origin = np.zeros((1, 3))
    expected = ContactFrameAligner(axis=[1.0, 0.0, 0.0]).fit_transform(
        ContactSets.from_list([P], metadata={"origin": origin})
    )
    for axis in ([[1e200, 0.0, 0.0]], [[1e-200, 0.0, 0.0]]):
        X = ContactSets.from_list([P], metadata={"origin": origin, "axis": axis})
        out = ContactFrameAligner().fit_transform(X)
        np.testing.assert_allclose(out.metadata["frame_rotation"][0][:, 0], [1.0, 0.0, 0.0])
        np.testing.assert_allclose(out.points, expected.points, atol=1e-15)
    const = ContactFrameAligner(axis=[3e300, 0.0, 0.0], origin=[0.0, 0.0, 0.0]).fit_transform([P])
    np.testing.assert_allclose(const.points, expected.points, atol=1e-15)


def test_overflowing_mean_is_computed_stably_not_replaced_by_zero():
    P = np.array([[1.5e308, 0.0, 0.0], [1.7e308, 2.0, 0.0]])
    Q = np.array([[1.0, 0.0, 0.0], [3.0, 0.0, 2.0]])
    out = ContactFrameAligner(frame="full", rotation=np.eye(3), origin="mean").fit_transform([Q, P])
    mean = P[0] / 2 + P[1] / 2  # an independent overflow-free mean
    np.testing.assert_array_equal(out.metadata["frame_origin"][1], mean)
    np.testing.assert_allclose(out[1], P - mean)
    # The set that did not overflow keeps its plain mean, bitwise.
    np.testing.assert_array_equal(out.metadata["frame_origin"][0], Q.sum(axis=0) / 2)


def test_second_moments_beyond_1e154_keep_the_frame():
    rng = np.random.default_rng(3)
    P = rng.normal(size=(6, 3))
    R, _ = interaction_frame(P, np.zeros(3), [0, 0, -1])
    for scale in (1e200, 1e300):
        Rs, _ = interaction_frame(P * scale, np.zeros(3), [0, 0, -1])
        np.testing.assert_allclose(Rs, R, atol=1e-12)
    out = ContactFrameAligner(origin=[0.0, 0.0, 0.0]).fit_transform([P, P * 1e250])
    np.testing.assert_allclose(out.metadata["frame_rotation"][1], R, atol=1e-12)


def test_contacts_overflowing_in_the_frame_raise_naming_the_sample():
    ok = np.array([[0.0, 0.0, 0.0]])
    far = np.array([[1.7e308, 0.0, 0.0]])
    aligner = ContactFrameAligner(frame="full", rotation=np.eye(3), origin=[-1.7e308, 0.0, 0.0])
    with pytest.raises(ValueError, match="Sample 1: contact 0 overflows float64"):
        aligner.fit_transform([ok, far])
    # The overflowing sample outside a view does not break aligning the view.
    X = ContactSets.from_list([ok, far])
    np.testing.assert_array_equal(aligner.transform(X[[0]])[0], ok - [-1.7e308, 0.0, 0.0])


def test_non_unit_normals_warn_and_are_renormalised():
    P = np.array([[0.0, 0.0, 0.0, 0.0, 0.0, 2.0], [1.0, 0.0, 0.0, 0.0, 1.0, 0.0]])
    frame = {"frame": "full", "rotation": np.eye(3), "origin": [0.0, 0.0, 0.0]}
    with pytest.warns(UserWarning, match="Sample 1: contact 0 has a normal of length 2"):
        out = ContactFrameAligner(**frame).fit_transform([P[1:], P])
    np.testing.assert_array_equal(out[1][:, 3:], [[0.0, 0.0, 1.0], [0.0, 1.0, 0.0]])
    huge = P.copy()
    huge[0, 3:] = [1e200, 0.0, 0.0]
    with pytest.warns(UserWarning, match="renormalised"):
        out = ContactFrameAligner(**frame).fit_transform([huge])
    np.testing.assert_array_equal(out[0][0, 3:], [1.0, 0.0, 0.0])
    zero = P.copy()
    zero[1, 3:] = 0.0
    with pytest.raises(ValueError, match="Sample 0: contact 1 has a zero normal"):
        ContactFrameAligner(**frame).fit_transform([zero])
    # Columns that are not normals (forces) pass through as they are, with no warning.
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        out = ContactFrameAligner(**frame, normal_columns=None).fit_transform([zero])
    np.testing.assert_array_equal(out[0], zero)
    with pytest.raises(ValueError, match="not one of the direction_columns"):
        ContactFrameAligner(**frame, normal_columns=[(0, 1, 2)]).fit_transform([P])


def test_parameters_checked_at_fit_and_transform_whatever_the_size():
    with pytest.raises(ValueError, match="'tol' parameter of ContactFrameAligner"):
        ContactFrameAligner(tol=2.0).fit(ContactSets.from_list([], n_features=6))
    with pytest.raises(TypeError, match="'handedness' parameter of ContactFrameAligner"):
        ContactFrameAligner(handedness=1).transform([np.zeros((1, 3))])
    with pytest.raises(ValueError, match="'tol' parameter of interaction_frame"):
        interaction_frame(np.zeros((1, 3)), tol=-1.0)
    aligner = ContactFrameAligner().fit([np.zeros((1, 3))])
    assert aligner.n_contact_features_ == 3
    assert not hasattr(aligner, "n_features_in_")
