"""Tests for skcontact.plotting (Agg backend; checks artists against the inputs)."""

import json
import sys

import numpy as np
import pytest

matplotlib = pytest.importorskip("matplotlib")
matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from skcontact._contact_sets import ContactSets  # noqa: E402
from skcontact.model_selection import LearningCurveResult  # noqa: E402
from skcontact.plotting import (  # noqa: E402
    plot_coclustering,
    plot_contacts,
    plot_hyperparameter_histograms,
    plot_kernel_matrix,
    plot_learning_curves,
    plot_towers,
)


@pytest.fixture(autouse=True)
def _close_figures():
    yield
    plt.close("all")


def _result(sizes, mean, stderr):
    n = len(sizes)
    return LearningCurveResult(
        train_sizes=np.asarray(sizes),
        mean_accuracy=np.asarray(mean, dtype=float),
        stderr_accuracy=np.asarray(stderr, dtype=float),
        per_sample_accuracy=np.zeros((n, 3)),
        test_counts=np.ones((n, 3), dtype=int),
        n_folds=3,
        n_resamples=1,
    )


# ------------------------------------------------------------------ learning curves
def test_learning_curves_line_data_error_bars_and_labels(tmp_path):
    curves = {
        "Bhat": _result([10, 30, 100], [0.62, 0.719, 0.80], [0.02, 0.015, 0.01]),
        "NEL": _result([10, 30, 100], [0.58, 0.656, 0.77], [0.025, 0.02, 0.012]),
    }
    ax = plot_learning_curves(curves, title="Simulated grasping")
    assert ax.get_xlabel() == "training set size"
    assert ax.get_ylabel() == "accuracy (%)"
    assert ax.get_title() == "Simulated grasping"
    assert [t.get_text() for t in ax.get_legend().get_texts()] == ["Bhat", "NEL"]
    assert len(ax.containers) == 2
    for container, res in zip(ax.containers, curves.values()):
        line = container.lines[0]
        np.testing.assert_array_equal(line.get_xdata(), res.train_sizes)
        np.testing.assert_allclose(line.get_ydata(), 100 * res.mean_accuracy)
        (bars,) = container.lines[2]
        lengths = [seg[1][1] - seg[0][1] for seg in bars.get_segments()]
        np.testing.assert_allclose(lengths, 2 * 100 * res.stderr_accuracy)
    path = tmp_path / "curves.png"
    ax.figure.savefig(path, dpi=80)
    assert path.stat().st_size > 1000


def test_learning_curves_accept_json_dicts_and_fractions():
    res = _result([5, 10], [0.5, 0.75], [np.nan, 0.1])
    data = json.loads(json.dumps(res.to_dict()))  # NaN stderr became None
    _fig, ax = plt.subplots()
    out = plot_learning_curves({"x": data}, ax=ax, percent=False, xscale="log", title=None)
    assert out is ax
    assert ax.get_ylabel() == "accuracy"
    assert ax.get_xscale() == "log"
    np.testing.assert_allclose(ax.containers[0].lines[0].get_ydata(), [0.5, 0.75])
    # a single result without a name: no legend
    ax2 = plot_learning_curves(res)
    assert ax2.get_legend() is None
    with pytest.raises(TypeError, match="train_sizes"):
        plot_learning_curves({"bad": object()})
    with pytest.raises(ValueError, match="empty"):
        plot_learning_curves({})


# ------------------------------------------------------------------ kernel and co-clustering
def test_kernel_matrix_grouped_by_labels(tmp_path):
    rng = np.random.RandomState(0)
    A = rng.normal(size=(7, 3))
    K = np.exp(-((A[:, None] - A[None]) ** 2).sum(-1))
    labels = np.array(["fail", "ok", "fail", "ok", "ok", "fail", "ok"])
    ax = plot_kernel_matrix(K, labels=labels)
    order = [i for i in range(7) if labels[i] == "fail"] + [
        i for i in range(7) if labels[i] == "ok"
    ]
    shown = np.asarray(ax.images[0].get_array())
    for a, i in enumerate(order):
        for b, j in enumerate(order):
            assert shown[a, b] == K[i, j]
    # one horizontal and one vertical boundary between the two groups, at 3 - 0.5
    boundaries = [ln for ln in ax.lines if ln.get_color() == "white"]
    assert len(boundaries) == 2
    assert {float(np.ravel(ln.get_ydata())[0]) for ln in boundaries} >= {2.5}
    assert [t.get_text() for t in ax.get_xticklabels()] == ["fail", "ok"]
    assert len(ax.figure.axes) == 2  # the colour bar
    assert ax.figure.axes[1].get_ylabel() == "kernel value"
    ax.figure.savefig(tmp_path / "kernel.png", dpi=80)


def test_kernel_matrix_rectangular_and_errors():
    K = np.arange(6.0).reshape(2, 3)
    ax = plot_kernel_matrix(K, colorbar=False, title=None)
    np.testing.assert_array_equal(np.asarray(ax.images[0].get_array()), K)
    assert len(ax.figure.axes) == 1
    assert ax.get_xlabel() == "sample j"
    with pytest.raises(ValueError, match="square"):
        plot_kernel_matrix(K, labels=[0, 1])
    with pytest.raises(ValueError, match="non-finite value at \\(0, 1\\)"):
        plot_kernel_matrix([[1.0, np.nan], [0.0, 1.0]])
    with pytest.raises(ValueError, match="shape"):
        plot_kernel_matrix(np.eye(3), labels=[0, 1])


def test_coclustering_matrix_matches_brute_force(tmp_path):
    labels = np.array([2, 0, 2, 1, 0, 2])
    order = np.array([1, 4, 3, 0, 2, 5])
    ax = plot_coclustering(labels, order=order)
    shown = np.asarray(ax.images[0].get_array())
    for a in range(6):
        for b in range(6):
            assert shown[a, b] == float(labels[order[a]] == labels[order[b]])
    assert "3 clusters" in ax.get_title()
    ax.figure.savefig(tmp_path / "cocluster.png", dpi=80)
    with pytest.raises(ValueError, match="permutation"):
        plot_coclustering(labels, order=[0, 0, 1, 2, 3, 4])


# ------------------------------------------------------------------ contacts
def _offsets3d(collection):
    return np.column_stack([np.asarray(c, dtype=float) for c in collection._offsets3d])


def test_contacts_positions_normals_and_units(tmp_path):
    pts = np.array([[0.0, 0.0, 0.0], [0.04, 0.0, 0.01], [0.02, 0.03, 0.0]])
    nrm = np.array([[0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, -1.0, 0.0]])
    ax = plot_contacts(pts, nrm, normal_length=0.01)
    assert ax.name == "3d"
    assert (ax.get_xlabel(), ax.get_ylabel(), ax.get_zlabel()) == ("x (m)", "y (m)", "z (m)")
    scatter, arrows = ax.collections
    np.testing.assert_allclose(_offsets3d(scatter), pts)
    segments = [np.asarray(seg) for seg in arrows._segments3d]
    assert len(segments) == 3 * len(pts)  # one shaft and two head strokes per arrow
    shafts = segments[: len(pts)]
    for p, n, seg in zip(pts, nrm, shafts):
        ends = sorted([tuple(seg[0]), tuple(seg[-1])])  # shaft from p to p + length * n
        np.testing.assert_allclose(ends, sorted([tuple(p), tuple(p + 0.01 * n)]), atol=1e-12)
    # equal extents in all three directions
    spans = [np.diff(lim)[0] for lim in (ax.get_xlim(), ax.get_ylim(), ax.get_zlim())]
    np.testing.assert_allclose(spans, spans[0])
    ax.figure.savefig(tmp_path / "contacts.png", dpi=80)


def test_contacts_from_six_columns_sets_and_errors():
    a = np.array([[0.0, 0.0, 0.0, 0.0, 0.0, 1.0]])
    b = np.array([[0.1, 0.0, 0.0, 1.0, 0.0, 0.0], [0.1, 0.1, 0.0, 0.0, 1.0, 0.0]])
    ax = plot_contacts(a)
    assert len(ax.collections) == 2  # points + normals taken from columns 3:6
    ax = plot_contacts(ContactSets.from_list([a, b]), labels=["grasp A", "grasp B"])
    scatters = ax.collections[:2]
    np.testing.assert_allclose(_offsets3d(scatters[0]), a[:, :3])
    np.testing.assert_allclose(_offsets3d(scatters[1]), b[:, :3])
    assert [t.get_text() for t in ax.get_legend().get_texts()] == ["grasp A", "grasp B"]
    ax = plot_contacts(np.empty((0, 3)))  # nothing to draw, still a labelled 3-D axes
    assert ax.get_zlabel() == "z (m)"
    _fig, flat = plt.subplots()
    with pytest.raises(ValueError, match="3-D axes"):
        plot_contacts(a, ax=flat)
    with pytest.raises(ValueError, match="shape"):
        plot_contacts(a[:, :3], normals=np.ones((2, 3)))
    with pytest.raises(ValueError, match="non-finite"):
        plot_contacts([[0.0, np.nan, 0.0]])


# ------------------------------------------------------------------ hyperparameter histograms
def _records():
    rng = np.random.RandomState(0)
    recs = []
    for size in (10, 30, 100):
        for r in range(20):
            recs.append(
                {
                    "size": size,
                    "fold": r % 5,
                    "resample": r // 5,
                    "params": {
                        "k__sigma_p": float(rng.choice([0.005, 0.01, 0.05])),
                        "k__sigma_n": float(rng.choice([0.1, 0.5])),
                    },
                    "searched": size <= 30,
                }
            )
    return recs


def test_hyperparameter_bars_match_counts(tmp_path):
    recs = _records()
    fig = plot_hyperparameter_histograms(recs, ["k__sigma_p", "k__sigma_n"])
    ax_p, ax_n = fig.axes
    assert ax_p.get_xlabel() == "sigma_p" and ax_n.get_xlabel() == "sigma_n"
    assert [t.get_text() for t in ax_p.get_xticklabels()] == ["0.005", "0.01", "0.05"]
    # only searched sizes (10, 30) are shown by default: 2 sizes x 3 values bars
    assert len(ax_p.patches) == 6
    heights = [p.get_height() for p in ax_p.patches]
    expected = []
    for size in (10, 30):
        values = [r["params"]["k__sigma_p"] for r in recs if r["size"] == size]
        expected += [values.count(v) / len(values) for v in (0.005, 0.01, 0.05)]
    np.testing.assert_allclose(heights, expected)
    legend = [t.get_text() for t in ax_p.get_legend().get_texts()]
    assert legend == ["n = 10", "n = 30"]
    fig.savefig(tmp_path / "hyper_bar.png", dpi=80)


def test_hyperparameter_heatmap_and_array_values(tmp_path):
    recs = _records()
    fig = plot_hyperparameter_histograms(
        recs, "k__sigma_n", sizes=[10, 30, 100], kind="heatmap", title=None
    )
    ax = fig.axes[0]
    table = np.asarray(ax.images[0].get_array())
    for a, size in enumerate((10, 30, 100)):
        values = [r["params"]["k__sigma_n"] for r in recs if r["size"] == size]
        np.testing.assert_allclose(table[a], [values.count(v) / 20 for v in (0.1, 0.5)])
    assert len(ax.texts) == 6
    fig.savefig(tmp_path / "hyper_heat.png", dpi=80)
    # ARD settings are arrays (unhashable); they are grouped by value
    ard = [
        {"size": 10, "params": {"sigma0": np.array([0.1, 1.0])}},
        {"size": 10, "params": {"sigma0": np.array([0.1, 1.0])}},
        {"size": 10, "params": {"sigma0": np.array([1.0, 1.0])}},
    ]
    fig = plot_hyperparameter_histograms(ard, "sigma0")
    np.testing.assert_allclose([p.get_height() for p in fig.axes[0].patches], [2 / 3, 1 / 3])
    assert [t.get_text() for t in fig.axes[0].get_xticklabels()] == ["[0.1, 1]", "[1, 1]"]


def test_hyperparameter_errors_and_given_axes():
    recs = _records()
    with pytest.raises(ValueError, match="'missing' is not in the selected params"):
        plot_hyperparameter_histograms(recs, "missing")
    with pytest.raises(ValueError, match="empty"):
        plot_hyperparameter_histograms([], "k__sigma_p")
    with pytest.raises(ValueError, match="kind"):
        plot_hyperparameter_histograms(recs, "k__sigma_p", kind="pie")
    fig, axes = plt.subplots(1, 2)
    out = plot_hyperparameter_histograms(recs, ["k__sigma_p", "k__sigma_n"], axes=axes)
    assert out is fig
    with pytest.raises(ValueError, match="axes has 2 entries"):
        plot_hyperparameter_histograms(recs, ["k__sigma_p"], axes=axes)


def test_missing_matplotlib_gives_clear_error(monkeypatch):
    monkeypatch.setitem(sys.modules, "matplotlib.pyplot", None)
    with pytest.raises(ImportError, match=r'pip install "skcontact\[plot\]"'):
        plot_coclustering([0, 1])
    # plot_towers fails before touching its argument.
    with pytest.raises(ImportError, match=r'pip install "skcontact\[plot\]"'):
        plot_towers(None)
