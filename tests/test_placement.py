"""Tests of the placement search, the tower statics and the block-tower demonstration."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.special import expit

from skcontact._contact_sets import check_contact_sets
from skcontact._geometry import (
    add_noise,
    arch,
    box,
    convex_hull_2d,
    cylinder,
    polygon_area,
    signed_distance_to_polygon,
    support_polygon,
)
from skcontact._towers import (
    contact_polygons,
    drop_block,
    shrink_convex_polygon,
    top_surface_cloud,
    tower_is_stable,
)
from skcontact.experiments.towers import TOWER_SEQUENCES, build_towers, toy_blocks
from skcontact.placement import PlacementSearch
from skcontact.plotting import plot_towers


class SupportOracle:
    """Stand-in classifier: P(stable) grows with the support margin of the contacts.

    The contacts arrive in the interaction frame (axis 0 along gravity, origin at the block's
    centre), so the margin is the signed distance of the origin to the convex hull of the
    contacts' horizontal coordinates.
    """

    classes_ = np.array([0, 1])

    def predict_proba(self, X):
        X = check_contact_sets(X)
        margins = []
        for c in X:
            hull = convex_hull_2d(c[:, 1:3]) if len(c) else np.empty((0, 2))
            if hull.shape[0] < 3 or abs(polygon_area(hull)) < 1e-12:
                margins.append(-0.05)
            else:
                margins.append(signed_distance_to_polygon([0.0, 0.0], hull))
        p = expit(np.asarray(margins) / 0.002)
        return np.column_stack([1 - p, p])


def _model(block, rng, noise=0.0005):
    return add_noise(block.sample_surface(0.005), noise, 0.05 if noise else 0.0, rng)


@pytest.fixture(scope="module")
def stacking_classifier():
    """KLR + Bhattacharyya kernel with Sigma0 = 0, trained on 60 make_stacking scenes."""
    from sklearn.pipeline import make_pipeline

    from skcontact.datasets import make_stacking
    from skcontact.frames import ContactFrameAligner
    from skcontact.kernels import BhattacharyyaKernel
    from skcontact.linear_model import KernelLogisticRegression

    data = make_stacking(60, random_state=0)
    X = ContactFrameAligner(frame="axis", origin="metadata", axis="metadata").fit_transform(
        data.contacts
    )
    model = make_pipeline(
        BhattacharyyaKernel(sigma_p=0.0, sigma_n=0.0), KernelLogisticRegression(C=10.0)
    )
    return model.fit(X, data.target)


# ============================================================================ search


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_flat_base_best_placement_is_centred(seed):
    rng = np.random.RandomState(seed)
    centre = rng.uniform(-0.02, 0.02, size=2)
    base = box(0.04, 0.04, 0.03).transformed(0.0, (*centre, 0.0))
    scene = top_surface_cloud([base], random_state=rng)
    block = box(0.04, 0.04, 0.02)
    search = PlacementSearch(SupportOracle(), centre=centre + np.array([0.01, 0.0]))
    res = search.search(_model(block, rng), scene)
    best = res.best_position
    assert abs(best[0] - centre[0]) <= search.horizontal_step
    # The block rests on the base's top (3 cm), within the sensor noise and the clearance.
    assert abs(res.heights[res.best_index] - 0.03) < 0.005
    # Far off the base the block has nothing under it.
    assert not res.supported[0] and not res.supported[-1]
    assert res.probabilities[0] == 0 and res.probabilities[-1] == 0
    assert set(res.ranking[-2:]) <= set(np.flatnonzero(~res.supported))


def _gap_scene(gap=0.01, height=0.03):
    half = 0.015
    a = box(0.03, 0.035, height).transformed(0.0, (-(gap / 2 + half), 0.0, 0.0))
    b = box(0.03, 0.035, height).transformed(0.0, (gap / 2 + half, 0.0, 0.0))
    return [a, b]


def _rests_on_both(arch_block, translation, bases):
    placed = drop_block(arch_block.transformed(0.0, (translation[0], translation[1], 1.0)), bases)
    lowers = {j for _, j, _, _ in contact_polygons([placed], bases)}
    return lowers == {1, 2}, placed


@pytest.mark.parametrize("gap", [0.01, 0.02])
def test_arch_is_placed_across_a_gap_oracle(gap):
    rng = np.random.RandomState(0)
    bases = _gap_scene(gap)
    scene = top_surface_cloud(bases, random_state=rng)
    block = arch(0.09, 0.035, 0.04, 0.018, 0.013)
    res = PlacementSearch(SupportOracle()).search(_model(block, rng), scene)
    ok, placed = _rests_on_both(block, res.best_translation, bases)
    assert ok
    assert tower_is_stable([placed], bases)


@pytest.mark.slow
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_arch_is_placed_across_a_gap_trained_classifier(stacking_classifier, seed):
    rng = np.random.RandomState(seed)
    bases = _gap_scene(0.01)
    scene = top_surface_cloud(bases, random_state=rng)
    block = toy_blocks()["arch"]
    res = PlacementSearch(stacking_classifier).search(_model(block, rng), scene)
    ok, _ = _rests_on_both(block, res.best_translation, bases)
    assert ok
    assert res.best_probability > 0.5


def _surface_and_distance(placed, scene, radius):
    """Brute force: per block point, the highest scene point within ``radius`` horizontally."""
    dxy = np.linalg.norm(placed[:, None, :2] - scene[None, :, :2], axis=2)
    z = np.where(dxy <= radius, scene[None, :, 2], -np.inf).max(axis=1)
    d3 = np.linalg.norm(placed[:, None, :3] - scene[None, :, :3], axis=2)
    return z, d3.min()


@st.composite
def _scenes(draw):
    n = draw(st.integers(1, 3))
    blocks = []
    for _ in range(n):
        lx = draw(st.floats(0.02, 0.07))
        ly = draw(st.floats(0.02, 0.05))
        lz = draw(st.floats(0.01, 0.05))
        x = draw(st.floats(-0.04, 0.04))
        z0 = draw(st.sampled_from([0.0, 0.02, 0.04]))
        blocks.append(box(lx, ly, lz).transformed(0.0, (x, 0.0, z0)))
    kind = draw(st.sampled_from(sorted(toy_blocks())))
    seed = draw(st.integers(0, 2**16))
    partial = draw(st.booleans())
    settle = draw(st.booleans())
    return blocks, kind, seed, partial, settle


@pytest.mark.slow
@settings(max_examples=25, deadline=None)
@given(_scenes())
def test_search_never_penetrates_the_scene(case):
    blocks, kind, seed, partial, settle = case
    rng = np.random.RandomState(seed)
    if partial:
        scene = top_surface_cloud(blocks, noise=0.001, random_state=rng)
    else:
        scene = np.concatenate([_model(b, rng, noise=0.001) for b in blocks])
    block = toy_blocks()[kind]
    search = PlacementSearch(SupportOracle(), n_horizontal=8, horizontal_step=0.012, settle=settle)
    res = search.search(_model(block, rng), scene)
    assert res.supported.any()
    for i in np.flatnonzero(res.supported):
        placed = res.placed_cloud(i)
        surface, dmin = _surface_and_distance(placed, scene, search.surface_radius)
        # No block point below the scene surface under it (plus the clearance) ...
        assert np.all(placed[:, 2] >= surface + search.clearance - 1e-9)
        # ... hence no scene point closer than the clearance (or than surface_radius).
        assert dmin >= min(search.clearance, search.surface_radius) - 1e-9
        if settle:
            # Released, the block rests on the surface: some point exactly at the clearance.
            assert np.min(placed[:, 2] - surface) == pytest.approx(search.clearance, abs=1e-9)
    for i in np.flatnonzero(~res.supported):
        assert np.isnan(res.heights[i]) and res.probabilities[i] == 0
        assert len(res.contacts[i]) == 0


@pytest.mark.slow
@settings(max_examples=15, deadline=None)
@given(_scenes())
def test_stepped_descent_matches_a_step_by_step_reference(case):
    blocks, kind, seed, _, _ = case
    rng = np.random.RandomState(seed)
    scene = top_surface_cloud(blocks, noise=0.001, random_state=rng)
    model = _model(toy_blocks()[kind], rng)
    search = PlacementSearch(SupportOracle(), n_horizontal=6, horizontal_step=0.015, settle=False)
    res = search.search(model, scene)
    v, cd, r, c = search.vertical_step, search.contact_distance, search.surface_radius, 0.0005
    z_start = scene[:, 2].max() + cd + v - model[:, 2].min()
    for i in np.flatnonzero(res.supported):
        t = res.translations[i].copy()
        k = 0
        while True:  # lower step by step, as the robot does
            t[2] = z_start - k * v
            q = model[:, :3] + t
            _, dmin = _surface_and_distance(q, scene, r)
            nxt = q - [0.0, 0.0, v]
            surface_next, _ = _surface_and_distance(nxt, scene, r)
            if dmin <= cd or np.any(nxt[:, 2] < surface_next + c):
                break
            k += 1
        assert res.n_steps[i] == k
        assert res.translations[i][2] == pytest.approx(z_start - k * v, abs=1e-12)


def test_contacts_are_the_block_points_near_the_scene():
    rng = np.random.RandomState(3)
    base = box(0.05, 0.04, 0.02)
    scene = top_surface_cloud([base], random_state=rng)
    res = PlacementSearch(SupportOracle(), n_horizontal=5).search(
        _model(box(0.03, 0.03, 0.02), rng), scene
    )
    for i in np.flatnonzero(res.supported):
        placed = res.placed_cloud(i)
        d = np.linalg.norm(placed[:, None, :3] - scene[None, :, :3], axis=2).min(axis=1)
        np.testing.assert_array_equal(res.contacts[i], placed[d <= 0.004])
        np.testing.assert_allclose(res.contacts.metadata["origin"][i], placed[:, :3].mean(axis=0))
    np.testing.assert_array_equal(res.contacts.metadata["axis"], np.tile([0, 0, -1.0], (5, 1)))


def test_point_cloud_extractor_gives_the_same_choice():
    from skcontact.extraction import PointCloudContactExtractor, label_points_by_distance

    rng = np.random.RandomState(4)
    base = box(0.04, 0.04, 0.03)
    scene = top_surface_cloud([base], random_state=rng)
    block = box(0.04, 0.04, 0.02)
    train_primary = _model(block, rng) + np.array([0, 0, 0.0305, 0, 0, 0])
    labels = label_points_by_distance([(train_primary, scene)], threshold=0.004)
    ext = PointCloudContactExtractor().fit([(train_primary, scene)], labels)
    res = PlacementSearch(SupportOracle(), ext).search(_model(block, rng), scene)
    assert abs(res.best_position[0]) <= 0.0075
    assert len(res.contacts[res.best_index]) > 10


def test_passthrough_aligner_hands_world_contacts_to_the_classifier():
    seen = []

    class Recorder(SupportOracle):
        def predict_proba(self, X):
            seen.append(check_contact_sets(X))
            return super().predict_proba(X)

    scene = top_surface_cloud([box(0.04, 0.04, 0.03)], noise=0.0, random_state=0)
    block = box(0.04, 0.04, 0.02).sample_surface(0.005)
    PlacementSearch(Recorder(), aligner="passthrough", n_horizontal=3).search(block, scene)
    assert np.all(seen[0].points[:, 2] > 0.02)  # world heights, not frame coordinates


def test_ties_prefer_the_strip_centre():
    class Constant(SupportOracle):
        def predict_proba(self, X):
            return np.tile([0.4, 0.6], (len(check_contact_sets(X)), 1))

    scene = top_surface_cloud([box(0.3, 0.1, 0.01)], noise=0.0, random_state=0)
    res = PlacementSearch(Constant(), n_horizontal=7).search(
        box(0.03, 0.03, 0.02).sample_surface(), scene
    )
    assert res.offsets[res.best_index] == 0.0
    assert np.all(np.diff(np.abs(res.offsets[res.ranking])) >= 0)


def test_invalid_inputs_have_clear_errors():
    scene = top_surface_cloud([box(0.04, 0.04, 0.03)], noise=0.0, random_state=0)
    block = box(0.04, 0.04, 0.02).sample_surface(0.005)
    with pytest.raises(ValueError, match="scene_cloud is empty"):
        PlacementSearch(SupportOracle()).search(block, np.empty((0, 6)))
    with pytest.raises(ValueError, match="block_cloud is empty"):
        PlacementSearch(SupportOracle()).search(np.empty((0, 6)), scene)
    with pytest.raises(ValueError, match="shape"):
        PlacementSearch(SupportOracle()).search(block[:, :3], scene)
    bad = scene.copy()
    bad[3, 0] = np.nan
    with pytest.raises(ValueError, match="point 3"):
        PlacementSearch(SupportOracle()).search(block, bad)
    for params, msg in [
        ({"horizontal_step": 0.0}, "horizontal_step"),
        ({"n_horizontal": 0}, "n_horizontal"),
        ({"vertical_step": -1.0}, "vertical_step"),
        ({"direction": (0, 0, 1)}, "direction"),
        ({"centre": (1.0,)}, "centre"),
        ({"clearance": -0.001}, "clearance"),
    ]:
        with pytest.raises(ValueError, match=msg):
            PlacementSearch(SupportOracle(), **params).search(block, scene)
    with pytest.raises(TypeError, match="predict_proba"):
        PlacementSearch(object()).search(block, scene)


def test_params_are_stored_unchanged():
    s = PlacementSearch("clf", n_horizontal=3, direction=[0, 1, 0])
    assert s.get_params()["n_horizontal"] == 3 and s.get_params()["direction"] == [0, 1, 0]


def test_strip_direction_is_used():
    rng = np.random.RandomState(5)
    base = box(0.04, 0.04, 0.03).transformed(0.0, (0.0, 0.02, 0.0))
    scene = top_surface_cloud([base], random_state=rng)
    res = PlacementSearch(SupportOracle(), direction=(0, 1, 0), centre=(0, 0)).search(
        _model(box(0.04, 0.04, 0.02), rng), scene
    )
    np.testing.assert_allclose(res.positions[:, 0], 0.0, atol=1e-12)
    assert abs(res.best_position[1] - 0.02) <= 0.0075


# ============================================================================ geometry


def test_top_surface_cloud_sees_only_the_highest_faces():
    a = arch(0.09, 0.035, 0.04, 0.018, 0.013)
    cube = box(0.02, 0.02, 0.015)  # under the arch's opening: hidden
    board = box(0.2, 0.1, 0.01).transformed(0.0, (0.0, 0.0, -0.01))
    cloud = top_surface_cloud([board, a, cube], noise=0.0, normal_noise=0.0, random_state=0)
    assert set(np.round(cloud[:, 2], 9)) == {0.0, 0.04}
    over_arch = (np.abs(cloud[:, 0]) < 0.045) & (np.abs(cloud[:, 1]) < 0.0175)
    assert np.all(cloud[over_arch, 2] == 0.04)
    np.testing.assert_array_equal(cloud[:, 3:], np.tile([0, 0, 1.0], (len(cloud), 1)))
    # Pixel count matches the visible area (board) up to the boundary pixels.
    assert abs(len(cloud) - 0.2 * 0.1 / 0.005**2) < 2 * (0.2 + 0.1) / 0.005 + 4
    noisy = top_surface_cloud([board], noise=0.001, random_state=1)
    assert 0.0007 < noisy[:, 2].std() < 0.0013
    np.testing.assert_allclose(np.linalg.norm(noisy[:, 3:], axis=1), 1.0)


def test_top_surface_cloud_of_a_cylinder():
    cloud = top_surface_cloud([cylinder(0.02, 0.03)], noise=0.0, spacing=0.002, random_state=0)
    assert np.all(np.hypot(cloud[:, 0], cloud[:, 1]) < 0.02)
    assert abs(len(cloud) * 0.002**2 - np.pi * 0.02**2) < 0.15 * np.pi * 0.02**2


def test_drop_block_rests_on_the_highest_overlapping_face():
    low = box(0.04, 0.04, 0.02).transformed(0.0, (-0.02, 0.0, 0.0))
    high = box(0.04, 0.04, 0.05).transformed(0.0, (0.03, 0.0, 0.0))
    top = box(0.03, 0.03, 0.01).transformed(0.0, (0.0, 0.0, 0.3))
    assert drop_block(top, [low, high]).z_min == pytest.approx(0.05)
    assert drop_block(top.transformed(0.0, (-0.025, 0, 0)), [low, high]).z_min == pytest.approx(
        0.02
    )
    assert drop_block(top.transformed(0.0, (1.0, 0, 0)), [low, high]) is None
    # An arch over a small cube rests on its legs if the cube is lower than the opening ...
    a = arch(0.09, 0.035, 0.04, 0.018, 0.013)
    floor = box(0.3, 0.3, 0.01).transformed(0.0, (0.0, 0.0, -0.01))
    rested = drop_block(a.transformed(0.0, (0, 0, 0.5)), [floor, box(0.02, 0.02, 0.02)])
    assert rested.z_min == pytest.approx(0.0)
    # ... and on its bar if the cube is taller than the legs.
    rested = drop_block(a.transformed(0.0, (0, 0, 0.5)), [floor, box(0.02, 0.02, 0.035)])
    assert rested.z_min == pytest.approx(0.035 - 0.027)


def test_shrink_convex_polygon():
    sq = np.array([[0, 0], [1, 0], [1, 1], [0, 1.0]])
    inner = shrink_convex_polygon(sq, 0.25)
    assert polygon_area(inner) == pytest.approx(0.25)  # counter-clockwise, 0.5 x 0.5
    np.testing.assert_allclose(
        sorted(map(tuple, inner)), [(0.25, 0.25), (0.25, 0.75), (0.75, 0.25), (0.75, 0.75)]
    )
    assert shrink_convex_polygon(sq, 0.6).shape == (0, 2)
    tri = np.array([[0, 0], [1, 0], [0, 1.0]])
    small = shrink_convex_polygon(tri, 0.05)
    # Every vertex of the shrunk triangle is 0.05 from the two edges that meet there.
    for v in small:
        assert signed_distance_to_polygon(v, tri) == pytest.approx(0.05)


def _substack_reference(chain):
    """Independent rule for a chain (each block on the one below): the centre of mass of each
    sub-stack must lie strictly inside the support polygon of its lowest block."""
    for k in range(1, len(chain)):
        above = chain[k:]
        masses = np.array([b.volume for b in above])
        com = masses @ np.array([b.center_of_mass()[:2] for b in above]) / masses.sum()
        hull, _ = support_polygon(chain[k], [chain[k - 1]])
        if hull.shape[0] < 3 or signed_distance_to_polygon(com, hull) <= 0:
            return False
    return True


@settings(max_examples=40, deadline=None)
@given(
    st.lists(
        st.tuples(
            st.floats(0.02, 0.08),
            st.floats(0.02, 0.05),
            st.floats(0.01, 0.04),
            st.floats(-0.03, 0.03),
            st.floats(-0.01, 0.01),
        ),
        min_size=1,
        max_size=5,
    )
)
def test_tower_statics_agree_with_the_substack_rule_on_chains(dims):
    board = box(0.5, 0.5, 0.01).transformed(0.0, (0.0, 0.0, -0.01))
    chain, z = [board], 0.0
    for lx, ly, lz, dx, dy in dims:
        chain.append(box(lx, ly, lz).transformed(0.0, (dx, dy, z)))
        z += lz
    expected = _substack_reference(chain)
    margins = [
        signed_distance_to_polygon(*_sub_com_and_hull(chain, k)) for k in range(1, len(chain))
    ]
    if min(abs(m) for m in margins) < 1e-6:  # too close to the boundary to call
        return
    assert tower_is_stable(chain[1:], [board]) == expected


def _sub_com_and_hull(chain, k):
    above = chain[k:]
    masses = np.array([b.volume for b in above])
    com = masses @ np.array([b.center_of_mass()[:2] for b in above]) / masses.sum()
    hull, _ = support_polygon(chain[k], [chain[k - 1]])
    return com, hull


def test_tower_statics_with_several_supports():
    board = box(0.5, 0.5, 0.01).transformed(0.0, (0.0, 0.0, -0.01))
    a, b = _gap_scene(0.02)
    plank = box(0.1, 0.035, 0.01).transformed(0.0, (0.0, 0.0, 0.03))
    assert tower_is_stable([a, b, plank], [board])
    # A plank overhanging the right base stands alone, tips over under a heavy block at its
    # overhanging end ...
    plank_long = box(0.16, 0.035, 0.01).transformed(0.0, (0.03, 0.0, 0.03))
    heavy = box(0.03, 0.035, 0.06).transformed(0.0, (0.095, 0.0, 0.04))
    assert tower_is_stable([a, b, plank_long], [board])
    assert not tower_is_stable([a, b, plank_long, heavy], [board])
    # ... unless a counterweight holds its other end down.
    counter = box(0.03, 0.035, 0.08).transformed(0.0, (-0.035, 0.0, 0.04))
    assert tower_is_stable([a, b, plank_long, heavy, counter], [board])
    light = box(0.03, 0.035, 0.02).transformed(0.0, (-0.035, 0.0, 0.04))
    assert not tower_is_stable([a, b, plank_long, heavy, light], [board])
    # A block in the air is not supported.
    stable, details = tower_is_stable(
        [box(0.02, 0.02, 0.02).transformed(0.0, (0, 0, 0.5))], [board], return_details=True
    )
    assert not stable and details["unsupported"] == [0]
    assert tower_is_stable([], [board])


def test_margin_makes_the_statics_stricter():
    board = box(0.5, 0.5, 0.01).transformed(0.0, (0.0, 0.0, -0.01))
    base = box(0.04, 0.04, 0.03)
    top = box(0.04, 0.04, 0.02).transformed(0.0, (0.018, 0.0, 0.03))  # 2 mm inside
    assert tower_is_stable([base, top], [board])
    assert tower_is_stable([base, top], [board], margin=0.0015)
    assert not tower_is_stable([base, top], [board], margin=0.0025)


# ============================================================================ towers


@pytest.mark.slow
def test_build_towers_places_most_blocks(stacking_classifier, tmp_path):
    res = build_towers(PlacementSearch(stacking_classifier), random_state=0)
    assert res.n_attempted == 25 and len(res.towers) == 5
    assert res.n_placed >= 20
    assert res.n_placed == sum(r["success"] for recs in res.records for r in recs)
    board = res.board
    for standing, seq in zip(res.towers, TOWER_SEQUENCES):
        assert len(standing) <= len(seq)
        assert tower_is_stable(standing, [board])
        # Every standing block rests on something (no floating blocks) and none overlap.
        _, details = tower_is_stable(standing, [board], return_details=True)
        assert details["unsupported"] == []
        for i, b in enumerate(standing):
            probe = b.sample_surface(0.004)[:, :3]
            inward = probe - 1e-4 * b.sample_surface(0.004)[:, 3:]
            for j, other in enumerate(standing):
                if i != j:
                    assert not other.contains(inward).any()
    import matplotlib

    matplotlib.use("Agg")
    fig = plot_towers(res)
    fig.savefig(tmp_path / "towers.png")
    assert (tmp_path / "towers.png").stat().st_size > 10_000


def test_build_towers_validates_sequences(stacking_classifier):
    with pytest.raises(ValueError, match="Tower 0, block 1: unknown block 'tower'"):
        build_towers(PlacementSearch(stacking_classifier), [("cube", "tower")])
    with pytest.raises(TypeError, match="PlacementSearch"):
        build_towers(stacking_classifier)
    res = build_towers(
        PlacementSearch(SupportOracle()),
        [[box(0.04, 0.04, 0.02)]],
        random_state=0,
        placement_noise=0.0,
    )
    assert res.n_placed == 1 and res.n_attempted == 1
    assert res.towers[0][0].z_min == pytest.approx(0.0)


@pytest.mark.slow
def test_towers_experiment_quick(tmp_path):
    from skcontact.experiments.towers import run

    result = run(quick=True, output_dir=str(tmp_path))
    assert result.data["counts"]["Zero"][0] >= 20
    assert result.figures == [str(tmp_path / "towers.png")]
    assert (tmp_path / "towers.png").exists()
    text = result.render()
    assert "of 25 blocks placed without collapse" in text and "24 of 25" in text
