"""Tests for skcontact.extraction: tactile and point-cloud contact extraction, normals."""

import re
import warnings

import numpy as np
import pytest
from sklearn.base import BaseEstimator, TransformerMixin, clone
from sklearn.frozen import FrozenEstimator
from sklearn.model_selection import GridSearchCV, KFold
from sklearn.pipeline import Pipeline
from sklearn.svm import SVC

from skcontact import ContactSets
from skcontact.extraction import (
    PointCloudContactExtractor,
    Scene,
    TactileContactExtractor,
    estimate_normals,
    label_points_by_distance,
    proximity_features,
)
from skcontact.frames import ContactFrameAligner


class MeanRBFKernel(TransformerMixin, BaseEstimator):
    """Test-local kernel on sets: RBF between the sets' mean contact vectors."""

    def __init__(self, gamma=1.0):
        self.gamma = gamma

    def _means(self, X):
        X = X if isinstance(X, ContactSets) else ContactSets.from_list(X)
        rep = np.repeat(np.arange(len(X)), X.counts)
        sums = np.zeros((len(X), X.n_features))
        np.add.at(sums, rep, X.points)
        return sums / np.maximum(X.counts, 1)[:, None]

    def fit(self, X, y=None):
        self.means_ = self._means(X)
        return self

    def transform(self, X):
        m = self._means(X)
        return np.exp(-self.gamma * ((m[:, None] - self.means_[None]) ** 2).sum(-1))


# ============================================================================ tactile


def taxel(x, reading, normal=(0.0, 0.0, 1.0)):
    return [x, 0.0, 0.0, *normal, reading]


HAND_MADE = [
    np.array([taxel(0.0, 20), taxel(1.0, 3), taxel(2.0, 40), taxel(3.0, 15)]),
    np.array([taxel(4.0, 10), taxel(5.0, 30, (0.0, 1.0, 0.0))]),
    np.array([taxel(6.0, 1)]),
]
# Contact readings (>= 15): 20, 40, 15, 30 -> median 25; mean 26.25, population std
# sqrt((6.25^2 + 13.75^2 + 11.25^2 + 3.75^2) / 4) = sqrt(92.1875).
MEDIAN, STD = 25.0, np.sqrt(92.1875)


def test_tactile_thresholding_normal_representation():
    ext = TactileContactExtractor(threshold=15.0)
    Xt = ext.fit_transform(HAND_MADE)
    assert Xt.counts.tolist() == [3, 1, 0]
    np.testing.assert_array_equal(Xt[0][:, 0], [0.0, 2.0, 3.0])  # 15 is inclusive
    np.testing.assert_array_equal(Xt[0][:, 3:], np.tile([0.0, 0.0, 1.0], (3, 1)))
    np.testing.assert_array_equal(Xt[1], [[5.0, 0, 0, 0, 1, 0]])
    assert Xt[2].shape == (0, 6)
    assert Xt.n_features == 6


def test_tactile_force_standardisation_hand_computed():
    ext = TactileContactExtractor(representation="force").fit(HAND_MADE)
    assert ext.reading_median_ == MEDIAN
    assert np.isclose(ext.reading_scale_, STD)
    Xt = ext.transform(HAND_MADE)
    expected0 = np.array([(20 - 25) / STD + 1, (40 - 25) / STD + 1, (15 - 25) / STD + 1])
    np.testing.assert_allclose(Xt[0][:, 5], expected0)
    np.testing.assert_allclose(Xt[0][:, 3:5], 0.0)
    np.testing.assert_allclose(Xt[1][0, 3:], [0.0, (30 - 25) / STD + 1, 0.0])
    # The standardised readings of the training contacts have median one.
    scaled = np.concatenate([np.linalg.norm(s[:, 3:], axis=1) for s in Xt])
    assert np.isclose(np.median(scaled), 1.0)
    # Statistics are learned in fit, not on the transformed data.
    other = ext.transform([np.array([taxel(0.0, 25.0)])])
    np.testing.assert_allclose(other[0][0, 3:], [0.0, 0.0, 1.0])


def test_tactile_constant_readings_and_no_contacts():
    X = [np.array([taxel(0.0, 20), taxel(1.0, 20)])]
    ext = TactileContactExtractor(representation="force").fit(X)
    assert ext.reading_scale_ == 1.0
    np.testing.assert_allclose(ext.transform(X)[0][:, 5], [1.0, 1.0])
    none = [np.array([taxel(0.0, 1.0)])]
    with pytest.raises(ValueError, match="No taxel reading reaches"):
        TactileContactExtractor(representation="force").fit(none)
    ext = TactileContactExtractor().fit(none)
    assert np.isnan(ext.reading_median_)
    assert ext.transform(none).counts.tolist() == [0]


def test_tactile_normals_checked_only_on_contacts():
    X = [np.array([taxel(0.0, 20, (0.0, 0.0, 2.0)), taxel(1.0, 0, (0.0, 0.0, 0.0))])]
    with pytest.warns(UserWarning, match="renormalised"):
        Xt = TactileContactExtractor().fit_transform(X)
    np.testing.assert_allclose(Xt[0][:, 3:], [[0.0, 0.0, 1.0]])
    bad = [np.array([taxel(0.0, 20)]), np.array([taxel(0.0, 20, (0.0, 0.0, 0.0))])]
    with pytest.raises(ValueError, match="sample 1: contact taxel 0 has a zero normal"):
        TactileContactExtractor().fit(bad)


def test_tactile_input_errors():
    with pytest.raises(ValueError, match="7 columns"):
        TactileContactExtractor().fit([np.ones((2, 6))])
    with pytest.raises(ValueError, match="representation"):
        TactileContactExtractor(representation="pressure").fit(HAND_MADE)
    with pytest.raises(ValueError, match="threshold"):
        TactileContactExtractor(threshold=np.nan).fit(HAND_MADE)
    with pytest.raises(ValueError, match="sample 1 contains a non-finite"):
        TactileContactExtractor().fit([HAND_MADE[0], np.full((1, 7), np.nan)])


def test_tactile_accepts_padded_array_and_contact_sets_with_metadata():
    padded = np.full((2, 4, 7), np.nan)
    padded[0, :4] = HAND_MADE[0]
    padded[1, :2] = HAND_MADE[1]
    palm = np.stack([np.eye(3), np.eye(3)])
    X = ContactSets.from_padded(padded, metadata={"rotation": palm})
    Xt = TactileContactExtractor().fit_transform(X)
    assert Xt.counts.tolist() == [3, 1]
    np.testing.assert_array_equal(Xt.metadata["rotation"], palm)


def test_tactile_provenance():
    rng = np.random.default_rng(0)
    X = ContactSets.from_list(
        [np.hstack([rng.normal(size=(9, 6)), rng.uniform(0, 40, (9, 1))]) for _ in range(12)]
    )
    X = ContactSets(
        np.hstack(
            [
                X.points[:, :3],
                X.points[:, 3:6] / np.linalg.norm(X.points[:, 3:6], axis=1, keepdims=True),
                X.points[:, 6:],
            ]
        ),
        X.offsets,
    )
    train, test = next(KFold(3, shuffle=True, random_state=0).split(np.arange(12)))
    for representation in ("normal", "force"):
        ext = TactileContactExtractor(representation=representation).fit(X[train])
        full = ext.transform(X)
        a, b = ext.transform(X[train]), ext.transform(X[test])
        assert a.source == b.source == full.source
        np.testing.assert_array_equal(b.indices, test)
        for local, glob in enumerate(test):
            np.testing.assert_array_equal(b[local], full[int(glob)])
    # Normal representation: the tag does not depend on the (unused) fitted statistics.
    e1 = TactileContactExtractor().fit(X[train])
    e2 = TactileContactExtractor().fit(X[test])
    assert e1.transform(X[test]).source == e2.transform(X[test]).source
    # Force representation: different statistics derive different datasets.
    f1 = TactileContactExtractor(representation="force").fit(X[train])
    f2 = TactileContactExtractor(representation="force").fit(X[test])
    assert f1.reading_median_ != f2.reading_median_
    assert f1.transform(X[test]).source != f2.transform(X[test]).source


def make_tactile_dataset(n=40, seed=0):
    """Palm-frame taxel arrays; class 1 presses the distal taxels, class 0 the proximal ones."""
    rng = np.random.default_rng(seed)
    sets, palms, y = [], [], []
    for i in range(n):
        label = i % 2
        x = np.linspace(0.0, 0.08, 9)
        local = np.column_stack([x, np.zeros(9), np.zeros(9)])
        reading = rng.uniform(0, 10, 9)
        pressed = slice(5, 9) if label else slice(0, 4)
        reading[pressed] += rng.uniform(20, 40, 4)
        q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
        q *= np.sign(np.linalg.det(q))
        pos = local @ q.T + rng.normal(size=3)
        normals = np.tile(q[:, 2], (9, 1))
        sets.append(np.column_stack([pos, normals, reading]))
        palms.append(q)
        y.append(label)
    origins = np.array([s[0, :3] for s in sets])
    return ContactSets.from_list(sets, metadata={"rotation": palms, "origin": origins}), np.array(y)


def test_tactile_in_pipeline_and_grid_search():
    X, y = make_tactile_dataset()
    pipe = Pipeline(
        [
            ("tactile", TactileContactExtractor()),
            ("aligner", ContactFrameAligner(frame="full")),
            ("kernel", MeanRBFKernel(gamma=100.0)),
            ("svc", SVC(kernel="precomputed")),
        ]
    )
    grid = {"tactile__representation": ["normal", "force"], "tactile__threshold": [15.0, 25.0]}
    search = GridSearchCV(pipe, grid, cv=KFold(4, shuffle=True, random_state=0)).fit(X, y)
    assert search.best_score_ >= 0.9
    assert search.predict(X[:3]).shape == (3,)


# ============================================================================ point clouds


def box_surface(lo, hi, spacing, rotation=None, centre=None):
    """Cell-centred samples of the six faces of a box, outward normals; face ids 0..5 =
    -x, +x, -y, +y, -z (bottom), +z (top)."""
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    pts, normals, ids = [], [], []
    for k in range(3):
        u, v = [j for j in range(3) if j != k]
        nu = max(1, int(np.round((hi[u] - lo[u]) / spacing)))
        nv = max(1, int(np.round((hi[v] - lo[v]) / spacing)))
        cu = lo[u] + (np.arange(nu) + 0.5) * (hi[u] - lo[u]) / nu
        cv = lo[v] + (np.arange(nv) + 0.5) * (hi[v] - lo[v]) / nv
        gu, gv = np.meshgrid(cu, cv, indexing="ij")
        for side, value in ((-1.0, lo[k]), (1.0, hi[k])):
            p = np.zeros((gu.size, 3))
            p[:, u], p[:, v], p[:, k] = gu.ravel(), gv.ravel(), value
            nrm = np.zeros((gu.size, 3))
            nrm[:, k] = side
            pts.append(p)
            normals.append(nrm)
            ids.append(np.full(gu.size, 2 * k + (side > 0)))
    pts, normals, ids = np.vstack(pts), np.vstack(normals), np.concatenate(ids)
    if rotation is not None:
        pts = (pts - centre) @ rotation.T + centre
        normals = normals @ rotation.T
    return np.hstack([pts, normals]), ids


def rot_z(angle):
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def two_box_scene(top_lo, top_hi, angle=0.0):
    bottom, _ = box_surface([0.0, 0.0, 0.0], [0.12, 0.12, 0.05], 0.002)
    centre = (np.asarray(top_lo) + np.asarray(top_hi)) / 2
    top, ids = box_surface(top_lo, top_hi, 0.005, rotation=rot_z(angle), centre=centre)
    return Scene(top, bottom), ids == 4  # the top block's bottom face


def test_features_equal_brute_force_within_truncation_bound():
    rng = np.random.default_rng(1)
    sigma = 0.01
    primary = np.hstack([rng.uniform(0, 0.05, (40, 3)), rng.normal(size=(40, 3))])
    secondary = np.hstack([rng.uniform(0, 0.05, (60, 3)), rng.normal(size=(60, 3))])
    primary[:, 3:] /= np.linalg.norm(primary[:, 3:], axis=1, keepdims=True)
    secondary[:, 3:] /= np.linalg.norm(secondary[:, 3:], axis=1, keepdims=True)
    phi1 = np.zeros(40)
    phi2 = np.zeros(40)
    for j in range(40):
        for k in range(60):
            w = np.exp(-np.sum((primary[j, :3] - secondary[k, :3]) ** 2) / sigma**2)
            phi1[j] += w
            phi2[j] += (primary[j, 3:] @ secondary[k, 3:]) * w
    for cutoff in (1.0, 2.0, 4.0):
        f = proximity_features(primary, secondary, sigma=sigma, cutoff=cutoff)
        dist = np.linalg.norm(primary[:, None, :3] - secondary[None, :, :3], axis=2)
        n_dropped = (dist > cutoff * sigma).sum(axis=1)
        bound = n_dropped * np.exp(-(cutoff**2)) + 1e-12
        assert np.all(np.abs(f[:, 0] - phi1) <= bound)
        assert np.all(np.abs(f[:, 1] - phi2) <= bound)
        if cutoff == 1.0:  # the truncation really drops something here
            assert np.abs(f[:, 0] - phi1).max() > 1e-6
    f = proximity_features(primary, secondary, sigma=sigma, cutoff=50.0)
    np.testing.assert_allclose(f, np.column_stack([phi1, phi2]), rtol=1e-12, atol=1e-14)


def test_features_empty_clouds():
    assert proximity_features(np.empty((0, 6)), np.ones((3, 6)) / np.sqrt(3)).shape == (0, 2)
    f = proximity_features(np.tile([0, 0, 0, 0, 0, 1.0], (2, 1)), np.empty((0, 6)))
    np.testing.assert_array_equal(f, 0.0)


def test_two_boxes_recover_contact_face():
    train_scene, _ = two_box_scene([0.03, 0.03, 0.05], [0.09, 0.09, 0.09])
    all_labels = label_points_by_distance([train_scene], threshold=0.0018)
    # The paper's protocol: ten labelled points of one scene.
    ten = label_points_by_distance([train_scene], 0.0018, n_per_class=5, random_state=0)
    test_a = two_box_scene([0.03, 0.03, 0.05], [0.09, 0.09, 0.09])
    test_b = two_box_scene([0.03, 0.04, 0.05], [0.08, 0.08, 0.08], angle=np.pi / 6)
    for labels in (ten, all_labels):
        ext = PointCloudContactExtractor(sigma=0.005).fit([train_scene], labels)
        for scene, truth in (test_a, test_b):
            pred = ext.predict_points([scene])[0]
            tp = np.sum(pred & truth)
            precision, recall = tp / max(pred.sum(), 1), tp / truth.sum()
            assert precision >= 0.95 and recall >= 0.95, (precision, recall)
    contacts = ext.transform([test_b[0]])
    assert contacts.n_features == 6
    np.testing.assert_allclose(contacts[0][:, 2], 0.05, atol=1e-12)
    np.testing.assert_allclose(
        contacts[0][:, 3:], np.tile([0.0, 0.0, -1.0], (len(contacts[0]), 1)), atol=1e-12
    )
    np.testing.assert_allclose(contacts.metadata["origin"][0], test_b[0].primary[:, :3].mean(0))
    np.testing.assert_array_equal(contacts.metadata["axis"][0], [0.0, 0.0, -1.0])


def test_label_points_by_distance_and_subsets():
    scene, truth = two_box_scene([0.03, 0.03, 0.05], [0.09, 0.09, 0.09])
    labels = label_points_by_distance([scene], threshold=0.0018)[0]
    np.testing.assert_array_equal(labels == 1, truth)
    sub = label_points_by_distance([scene, scene], 0.0018, n_per_class=5, random_state=0)
    flat = np.concatenate(sub)
    assert np.sum(flat == 1) == 5 and np.sum(flat == 0) == 5
    assert np.all(np.concatenate([labels, labels])[flat >= 0] == flat[flat >= 0])
    again = label_points_by_distance([scene, scene], 0.0018, n_per_class=5, random_state=0)
    for a, b in zip(sub, again):
        np.testing.assert_array_equal(a, b)


def test_point_label_formats_agree():
    scene, _ = two_box_scene([0.03, 0.03, 0.05], [0.09, 0.09, 0.09])
    labels = label_points_by_distance([scene], 0.0018, n_per_class=20, random_state=0)
    idx = np.flatnonzero(labels[0] >= 0)
    triples = np.column_stack([np.zeros(idx.size, int), idx, labels[0][idx]])
    a = PointCloudContactExtractor().fit([scene], labels)
    b = PointCloudContactExtractor().fit([scene], triples)
    assert a.n_labelled_ == b.n_labelled_ == 40
    np.testing.assert_allclose(a.classifier_.coef_, b.classifier_.coef_)


def test_scene_forms_metadata_and_empty_results():
    top = np.array([[0.0, 0.0, 0.0, 0, 0, -1], [0.0, 0.0, 0.05, 0, 0, 1]])
    table = np.array([[0.0, 0.0, -0.001, 0, 0, 1], [0.002, 0.0, -0.001, 0, 0, 1]])
    labels = [np.array([1, 0])]
    ext = PointCloudContactExtractor().fit([(top, table)], labels)
    far = table + np.array([0, 0, -1.0, 0, 0, 0])
    scenes = [
        {"primary": top, "secondary": table, "origin": [1.0, 2.0, 3.0], "axis": [0, 0, 2.0]},
        (top, far),
        Scene(np.empty((0, 6)), table),
        Scene(top, np.empty((0, 6))),
    ]
    Xt = ext.transform(scenes)
    assert Xt.counts.tolist() == [1, 0, 0, 0]
    np.testing.assert_array_equal(Xt[0], top[:1])
    np.testing.assert_array_equal(Xt.metadata["origin"][0], [1.0, 2.0, 3.0])
    np.testing.assert_array_equal(Xt.metadata["axis"][0], [0.0, 0.0, 1.0])
    np.testing.assert_array_equal(Xt.metadata["origin"][1], top[:, :3].mean(0))
    np.testing.assert_array_equal(Xt.metadata["origin"][2], [0.0, 0.0, 0.0])
    np.testing.assert_array_equal(Xt.metadata["axis"][3], [0.0, 0.0, -1.0])
    assert ext.transform([]).shape == (0,)
    # n_jobs gives the same result.
    Xp = clone(ext).set_params(n_jobs=2).fit([(top, table)], labels).transform(scenes)
    np.testing.assert_array_equal(Xp.points, Xt.points)


def test_point_cloud_errors():
    top = np.array([[0.0, 0.0, 0.0, 0, 0, -1], [0.0, 0.0, 0.05, 0, 0, 1]])
    table = np.array([[0.0, 0.0, -0.001, 0, 0, 1]])
    ext = PointCloudContactExtractor()
    with pytest.raises(TypeError, match="list of scenes"):
        ext.fit(Scene(top, table), [np.array([1, 0])])
    with pytest.raises(ValueError, match="Scene 0: the secondary cloud must have shape"):
        ext.fit([(top, table[:, :3])], [np.array([1, 0])])
    with pytest.raises(ValueError, match="Scene 0: primary point 1 contains NaN"):
        ext.fit([(np.vstack([top[:1], np.full(6, np.nan)]), table)], [np.array([1, 0])])
    with pytest.raises(ValueError, match="both contacts"):
        ext.fit([(top, table)], [np.array([1, -1])])
    with pytest.raises(ValueError, match="Scene 0: expected 2 point labels"):
        ext.fit([(top, table)], [np.array([1, 0, 0])])
    with pytest.raises(ValueError, match="must be 1 \\(contact\\), 0 or -1"):
        ext.fit([(top, table)], [np.array([1, 2])])
    with pytest.raises(ValueError, match="point index 5 is out of range"):
        ext.fit([(top, table)], np.array([[0, 0, 1], [0, 5, 0]]))
    with pytest.raises(ValueError, match="label arrays for 2 scenes, but X has 1"):
        ext.fit([(top, table)], [np.array([1, 0]), np.array([1, 0])])
    with pytest.raises(ValueError, match="sigma"):
        PointCloudContactExtractor(sigma=-1).fit([(top, table)], [np.array([1, 0])])
    with pytest.raises(ValueError, match="zero normal"):
        ext.fit([(top, table * [1, 1, 1, 0, 0, 0])], [np.array([1, 0])])
    with pytest.raises(ValueError, match="axis must be a finite non-zero"):
        ext.fit([{"primary": top, "secondary": table, "axis": [0, 0, 0]}], [np.array([1, 0])])


@pytest.mark.slow
def test_point_cloud_in_pipeline_with_frozen_extractor():
    """Resting (class 1) vs. hovering (class 0) blocks on a table."""
    rng = np.random.default_rng(0)
    table, _ = box_surface([-0.1, -0.1, -0.02], [0.1, 0.1, 0.0], 0.004)
    scenes, y = [], []
    for i in range(24):
        label = i % 2
        lo = np.r_[rng.uniform(-0.05, 0.0, 2), 0.0 if label else 0.03]
        top, _ = box_surface(lo, lo + np.array([0.04, 0.04, 0.03]), 0.005)
        scenes.append(Scene(top, table))
        y.append(label)
    y = np.array(y)
    labels = label_points_by_distance(scenes[:1] + scenes[1:2], threshold=0.0035)
    ext = PointCloudContactExtractor().fit(scenes[:2], labels)
    pipe = Pipeline(
        [
            ("extract", FrozenEstimator(ext)),
            ("aligner", ContactFrameAligner()),
            ("kernel", MeanRBFKernel(gamma=100.0)),
            ("svc", SVC(kernel="precomputed")),
        ]
    )
    search = GridSearchCV(pipe, {"svc__C": [0.1, 1.0]}, cv=3).fit(scenes, y)
    assert search.best_score_ >= 0.9


# ============================================================================ normals


def fibonacci_sphere(n, radius=1.0):
    i = np.arange(n) + 0.5
    phi = np.arccos(1 - 2 * i / n)
    theta = np.pi * (1 + 5**0.5) * i
    u = np.column_stack([np.cos(theta) * np.sin(phi), np.sin(theta) * np.sin(phi), np.cos(phi)])
    return radius * u, u


@pytest.mark.parametrize("kwargs", [{"k": 10}, {"radius": 0.25}])
def test_normals_on_sphere_recover_radial_direction(kwargs):
    pts, truth = fibonacci_sphere(800, radius=2.0)
    if "radius" in kwargs:
        kwargs = {"radius": kwargs["radius"] * 2.0}
    normals = estimate_normals(pts + np.array([5.0, -3.0, 1.0]), **kwargs)
    np.testing.assert_allclose(np.linalg.norm(normals, axis=1), 1.0)
    cos = np.sum(normals * truth, axis=1)
    assert cos.min() > 0.99  # oriented outward and within ~8 degrees everywhere
    inward = estimate_normals(pts, orient=[0.0, 0.0, 0.0], **kwargs)
    np.testing.assert_allclose(inward, -estimate_normals(pts, **kwargs))


def test_normals_on_plane_exact_and_viewpoint():
    rng = np.random.default_rng(0)
    xy = rng.uniform(-1, 1, (200, 2))
    n = np.array([1.0, 2.0, 2.0]) / 3.0
    basis = np.linalg.svd(n[None])[2][1:]  # two vectors orthogonal to n
    pts = xy @ basis + 0.5 * n
    up = estimate_normals(pts, k=6, orient=5 * n)
    np.testing.assert_allclose(up, np.tile(n, (200, 1)), atol=1e-10)
    down = estimate_normals(pts, k=6, orient=-5 * n)
    np.testing.assert_allclose(down, -up, atol=1e-10)
    # k larger than the cloud is clipped.
    np.testing.assert_allclose(estimate_normals(pts[:5], k=50, orient=5 * n), up[:5], atol=1e-10)


def test_normals_errors():
    with pytest.raises(ValueError, match="at least 3 points"):
        estimate_normals(np.zeros((2, 3)))
    with pytest.raises(ValueError, match="k must be an integer >= 3"):
        estimate_normals(np.random.default_rng(0).normal(size=(10, 3)), k=2)
    with pytest.raises(ValueError, match="Point 1 has only 1"):
        estimate_normals(np.array([[0.0, 0, 0], [5, 0, 0], [0, 0.1, 0], [0.1, 0, 0]]), radius=0.5)
    with pytest.raises(ValueError, match="shape \\(n_points, 3\\)"):
        estimate_normals(np.zeros((5, 2)))
    with pytest.raises(ValueError, match="orient"):
        estimate_normals(np.random.default_rng(0).normal(size=(10, 3)), orient="inward")


def test_no_warnings_for_unit_normals():
    scene, _ = two_box_scene([0.03, 0.03, 0.05], [0.09, 0.09, 0.09])
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        proximity_features(scene.primary, scene.secondary)


# ---------------------------------------------------------------------------- issue #20 item 6


@pytest.mark.parametrize("length", [1e200, 1e-200, 3.0])
def test_tactile_normals_of_any_scale_are_renormalised_not_zeroed(length):
    taxels = np.array([[0.1, 0.2, 0.3, length, 0.0, 0.0, 20.0], [0, 0, 0, 0, 0, 1, 1.0]])
    with pytest.warns(UserWarning, match=re.escape(f"length {length:.6g}; normals are renormal")):
        out = TactileContactExtractor().fit_transform([taxels])
    np.testing.assert_array_equal(out[0], [[0.1, 0.2, 0.3, 1.0, 0.0, 0.0]])
    diagonal = taxels.copy()
    diagonal[0, 3:6] = length
    with pytest.warns(UserWarning, match="renormalised"):
        out = TactileContactExtractor().fit_transform([diagonal])
    np.testing.assert_allclose(out[0][0, 3:], np.full(3, 3**-0.5), rtol=1e-15)


def test_tactile_empty_input_gives_an_empty_result():
    ext = TactileContactExtractor().fit([])
    assert ext.n_contact_features_ == 7 and not hasattr(ext, "n_features_in_")
    for empty in ([], np.empty((0, 4, 7)), ContactSets.from_list([], n_features=7)):
        out = ext.transform(empty)
        assert len(out) == 0 and out.n_features == 6
    with pytest.raises(ValueError, match="No taxel reading reaches"):
        TactileContactExtractor(representation="force").fit([])


def test_tactile_parameters_checked_at_fit_and_transform():
    with pytest.raises(ValueError, match="'threshold' parameter of TactileContactExtractor"):
        TactileContactExtractor(threshold=np.inf).fit([])
    ext = TactileContactExtractor().fit([])
    with pytest.raises(ValueError, match="'representation' parameter"):
        ext.set_params(representation="pressure").transform([])


def test_point_clouds_too_large_for_distances_raise_naming_the_scene():
    top = np.array([[0.0, 0.0, 0.0, 0, 0, -1], [1e200, 0.0, 0.05, 0, 0, 1]])
    table = np.array([[-1e200, 0.0, -0.001, 0, 0, 1], [0.0, 0.0, -0.001, 0, 0, 1]])
    small = np.array([[0.0, 0.0, 0.0, 0, 0, -1], [0.0, 0.0, 0.05, 0, 0, 1]])
    ok = (small, table[1:])
    with pytest.raises(ValueError, match="Scene 1: the primary and secondary clouds span 2e"):
        PointCloudContactExtractor().fit([ok, (top, table)], [np.array([1, 0])] * 2)
    with pytest.raises(ValueError, match="Scene 0: .* overflow float64"):
        proximity_features(top, table)
    # 1e140 m apart still works and gives the features of far-away points: none.
    far = top.copy()
    far[1, 0] = 1e140
    np.testing.assert_array_equal(proximity_features(far, table[1:])[1], [0.0, 0.0])


def test_point_cloud_parameters_checked_whatever_the_size():
    top = np.array([[0.0, 0.0, 0.0, 0, 0, -1], [0.0, 0.0, 0.05, 0, 0, 1]])
    table = np.array([[0.0, 0.0, -0.001, 0, 0, 1]])
    for params, name in [
        ({"n_jobs": "x"}, "n_jobs"),
        ({"n_jobs": 2.5}, "n_jobs"),
        ({"sigma": np.inf}, "sigma"),
        ({"cutoff": 0.0}, "cutoff"),
        ({"classifier": "logistic"}, "classifier"),
    ]:
        with pytest.raises((ValueError, TypeError), match=f"'{name}' parameter"):
            PointCloudContactExtractor(**params).fit([(top, table)], [np.array([1, 0])])
    ext = PointCloudContactExtractor().fit([(top, table)], [np.array([1, 0])])
    with pytest.raises(ValueError, match="'sigma' parameter"):
        ext.set_params(sigma=-1.0).transform([(top, table)])
    with pytest.raises(ValueError, match="'cutoff' parameter of proximity_features"):
        proximity_features(top, table, cutoff=-1.0)
