"""Block-tower experiment (paper Section 3.3.3, Fig. 13): towers built by placement search.

- :func:`build_towers` is the paper's tower demonstration on simulated blocks: predefined block
  sequences (:data:`TOWER_SEQUENCES` of :func:`toy_blocks`), each placement chosen by a
  :class:`~skcontact.placement.PlacementSearch`, each tower checked for static equilibrium
  after every placement (:func:`~skcontact.placement.tower_is_stable`). Its figure is
  :func:`skcontact.plotting.plot_towers`.
- :func:`run` is the experiment behind ``skcontact reproduce towers``.
"""

from __future__ import annotations

import os
import time
from dataclasses import dataclass
from numbers import Real

import numpy as np
from sklearn.utils import check_random_state
from sklearn.utils._param_validation import Interval, validate_params

from .._geometry import Block, add_noise, arch, box, cylinder, l_block, triangular_prism
from .._progress import make_progress, progress_label
from .._towers import _check_blocks, drop_block, top_surface_cloud, tower_is_stable
from ..placement import PlacementSearch
from ._common import STAND_IN, agg_pyplot
from ._report import ExperimentResult, format_table

__all__ = ["TOWER_SEQUENCES", "TowerResult", "build_towers", "run", "toy_blocks"]

#: What the dataset is, and why the numbers may differ from the paper's.
DATASET = (
    f"classifier trained on 60 make_stacking scenes, towers of simulated toy blocks: {STAND_IN}."
)

PAPER = (
    "classifier trained on the 60 stacking scenes, Sigma0 = 0; five towers of five blocks: "
    "24 of 25 blocks placed without knocking any down (one misplaced by a few mm fell); the "
    "arch was placed across gaps (Fig. 13)."
)

#: Inverse regularisation of the kernel logistic regression (as in the stacking experiment).
KLR_C = 10.0


def toy_blocks():
    """The simulated toy blocks of the tower demonstration (a child's block set, metres).

    Returns
    -------
    dict of str to Block
        ``"cube"``, ``"brick"``, ``"plank"``, ``"cylinder"``, ``"arch"``, ``"L"``, ``"prism"``,
        standing on ``z = 0``, centred on the vertical axis, long side along x; shapes and sizes
        are within those of :func:`~skcontact.datasets.make_stacking`.

    Examples
    --------
    >>> from skcontact.experiments.towers import toy_blocks
    >>> sorted(toy_blocks())
    ['L', 'arch', 'brick', 'cube', 'cylinder', 'plank', 'prism']
    """
    blocks = {
        "cube": box(0.035, 0.035, 0.035),
        "brick": box(0.06, 0.035, 0.025),
        "plank": box(0.09, 0.035, 0.018),
        "cylinder": cylinder(0.017, 0.04),
        "arch": arch(0.09, 0.035, 0.04, 0.018, 0.013),
        "L": l_block(0.07, 0.035, 0.015, 0.03, 0.035),
        "prism": triangular_prism(0.05, 0.03),
    }
    for name, b in blocks.items():
        b.name = name
    return blocks


#: The five predefined block sequences of the demonstration (five towers of five blocks).
TOWER_SEQUENCES = (
    ("brick", "cube", "cylinder", "plank", "prism"),
    ("cube", "cube", "arch", "brick", "cylinder"),
    ("plank", "L", "cube", "brick", "prism"),
    ("arch", "brick", "cylinder", "cube", "plank"),
    ("L", "brick", "arch", "cube", "cylinder"),
)


@dataclass
class TowerResult:
    """Outcome of :func:`build_towers`.

    Parameters
    ----------
    towers : list of list of Block
        Per tower, the blocks standing at the end (world coordinates).
    records : list of list of dict
        Per tower, one dict per attempted placement: ``name``, ``success`` (the tower stood
        afterwards), ``probability`` (of the chosen candidate), ``offset`` (along the strip,
        metres), ``block`` (the block where it was put, resting, even if the tower then fell;
        None if the search found no supported candidate), ``release_gap`` (metres between the
        release height chosen from the partial cloud and the exact resting height).
    board : Block
        The fixed board.
    n_placed : int
        Placements after which the tower stood.
    n_attempted : int
        Placements attempted.

    Examples
    --------
    >>> result = build_towers(PlacementSearch(classifier))  # doctest: +SKIP
    >>> f"{result.n_placed} of {result.n_attempted} blocks placed"  # doctest: +SKIP

    See :func:`build_towers` for a complete, runnable example.
    """

    towers: list
    records: list
    board: Block
    n_placed: int
    n_attempted: int


def _make_board(length, width, thickness):
    board = box(length, width, thickness).transformed(0.0, (0.0, 0.0, -thickness))
    board.name = "board"
    return board


_NON_NEGATIVE = Interval(Real, 0, np.inf, closed="left")


@validate_params(
    {
        "search": [PlacementSearch],
        "sequences": [None, "array-like", list, tuple],
        "board_size": ["array-like"],
        "placement_noise": [_NON_NEGATIVE],
        "point_spacing": [Interval(Real, 0, np.inf, closed="neither")],
        "model_noise": [_NON_NEGATIVE],
        "scene_noise": [_NON_NEGATIVE],
        "normal_noise": [_NON_NEGATIVE],
        "stability_margin": [Interval(Real, None, None, closed="neither")],
        "random_state": ["random_state"],
        "progress": [None, "boolean", callable],
    },
    prefer_skip_nested_validation=True,
)
def build_towers(
    search,
    sequences=None,
    *,
    board_size=(0.12, 0.08, 0.012),
    placement_noise=0.002,
    point_spacing=0.005,
    model_noise=0.0005,
    scene_noise=0.001,
    normal_noise=0.05,
    stability_margin=0.0,
    random_state=None,
    progress=None,
):
    """Build block towers by placement search (the paper's Section 3.3.3 demonstration).

    For each sequence a tower is built on an empty board: for every block in turn the scene is
    observed from above (:func:`~skcontact.placement.top_surface_cloud` of the board and the standing blocks:
    partial and noisy), ``search`` picks the most probably stable placement of the block's
    point-cloud model (sampled from its exact shape with noise, as from a turntable scan), the
    block is put there -- with a horizontal execution error of standard deviation
    ``placement_noise`` -- and dropped onto the exact geometry (``drop_block``).
    The whole tower is then checked for static equilibrium (:func:`~skcontact.placement.tower_is_stable`). A
    placement counts as a success iff the tower stands; a block whose placement would topple
    the tower is counted as a failure and removed (it falls off; the rest of the tower is kept,
    a simplification: which blocks a real collapse would take down is not simulated).

    Parameters
    ----------
    search : PlacementSearch
        The search, with a fitted classifier; its strip is centred on the board.
    sequences : sequence of sequence of (str or Block), default=None
        Block sequences, one per tower: names of :func:`toy_blocks` or Blocks (standing on
        ``z = 0`` around the vertical axis). None means :data:`TOWER_SEQUENCES` (five towers
        of five blocks).
    board_size : tuple of 3 float, default=(0.12, 0.08, 0.012)
        Length (along the strip), width and thickness of the board (metres); its top is at
        ``z = 0``, centred on the origin.
    placement_noise : float, default=0.002
        Standard deviation of the robot's horizontal placement error per axis (metres).
    point_spacing : float, default=0.005
        Pitch of the block models and of the camera's pixels (metres).
    model_noise : float, default=0.0005
        Noise of the block models' points (metres).
    scene_noise : float, default=0.001
        Noise of the observed scene points (metres).
    normal_noise : float, default=0.05
        Noise of the normals of both clouds.
    stability_margin : float, default=0.0
        Margin of the equilibrium check (:func:`~skcontact.placement.tower_is_stable`).
    random_state : int, RandomState instance or None, default=None
        Seed of the noise.
    progress : None, bool or callable, default=None
        Progress reporting per placement (see ``skcontact._progress.make_progress``).

    Returns
    -------
    TowerResult
        The towers, per-placement records and the counts.

    Examples
    --------
    >>> from sklearn.pipeline import make_pipeline
    >>> from skcontact import BhattacharyyaKernel, ContactFrameAligner, KernelLogisticRegression
    >>> from skcontact.datasets import make_stacking
    >>> from skcontact.experiments.towers import build_towers
    >>> from skcontact.placement import PlacementSearch
    >>> data = make_stacking(n_samples=60, random_state=0)
    >>> X = ContactFrameAligner().fit_transform(data.contacts)
    >>> clf = make_pipeline(BhattacharyyaKernel(sigma_p=0.005, sigma_n=0.05),
    ...                     KernelLogisticRegression(C=10.0)).fit(X, data.target)
    >>> result = build_towers(PlacementSearch(clf), [["cube", "brick"]], random_state=0)
    >>> result.n_attempted
    2
    """
    catalogue = toy_blocks()
    if sequences is None:
        sequences = TOWER_SEQUENCES
    seqs = []
    for t, seq in enumerate(sequences):
        blocks = []
        for k, item in enumerate(seq):
            if isinstance(item, str):
                if item not in catalogue:
                    raise ValueError(
                        f"Tower {t}, block {k}: unknown block {item!r}; choose from "
                        f"{sorted(catalogue)} or pass a Block."
                    )
                blocks.append(catalogue[item])
            else:
                blocks.append(_check_blocks([item], f"sequences[{t}]")[0])
        seqs.append(blocks)
    size = np.asarray(board_size, dtype=np.float64)
    if size.shape != (3,) or not np.all(np.isfinite(size)) or np.any(size <= 0):
        raise ValueError(f"board_size must be three positive lengths, got {board_size!r}.")
    placement_noise = float(placement_noise)
    point_spacing = float(point_spacing)
    rng = check_random_state(random_state)
    board = _make_board(*size)

    total = sum(len(s) for s in seqs)
    bar = make_progress(progress, total, desc="towers")
    towers, records = [], []
    n_placed = 0
    for t, seq in enumerate(seqs):
        standing, recs = [], []
        for k, block in enumerate(seq):
            bar.describe(f"tower {t + 1}/{len(seqs)}, block {k + 1} ({block.name})")
            scene = top_surface_cloud(
                [board, *standing],
                spacing=point_spacing,
                noise=scene_noise,
                normal_noise=normal_noise,
                random_state=rng,
            )
            model = add_noise(block.sample_surface(point_spacing), model_noise, normal_noise, rng)
            result = search.search(model, scene, centre=(0.0, 0.0))
            rec = {
                "name": block.name,
                "success": False,
                "probability": result.best_probability,
                "offset": float(result.offsets[result.best_index]),
                "block": None,
                "release_gap": float("nan"),
            }
            if result.supported[result.best_index]:
                t = result.best_translation
                t[:2] += rng.normal(scale=placement_noise, size=2) if placement_noise else 0.0
                high = block.transformed(0.0, (t[0], t[1], 1.0 + t[2]))
                rested = drop_block(high, [board, *standing])
                if rested is not None:
                    rec["block"] = rested
                    rec["release_gap"] = float(t[2] - (rested.z_min - block.z_min))
                    if tower_is_stable([*standing, rested], [board], margin=stability_margin):
                        rec["success"] = True
                        standing.append(rested)
                        n_placed += 1
            recs.append(rec)
            bar.update()
        towers.append(standing)
        records.append(recs)
    bar.close()
    return TowerResult(
        towers=towers,
        records=records,
        board=board,
        n_placed=n_placed,
        n_attempted=total,
    )


def _zero_classifier(X, y):
    from sklearn.pipeline import make_pipeline

    from ..kernels import BhattacharyyaKernel
    from ..linear_model import KernelLogisticRegression

    model = make_pipeline(
        BhattacharyyaKernel(sigma_p=0.0, sigma_n=0.0),
        KernelLogisticRegression(C=KLR_C, kernel="precomputed"),
    )
    return model.fit(X, y), {"sigma_p": 0.0, "sigma_n": 0.0}


def _iso_classifier(X, y, n_jobs, random_state):
    from sklearn.model_selection import GridSearchCV, StratifiedKFold
    from sklearn.pipeline import make_pipeline

    from ..kernels import BhattacharyyaKernel
    from ..linear_model import KernelLogisticRegression
    from .stacking import STACKING_SIGMA_N, STACKING_SIGMA_P

    model = make_pipeline(
        BhattacharyyaKernel(), KernelLogisticRegression(C=KLR_C, kernel="precomputed")
    )
    grid = {
        "bhattacharyyakernel__sigma_p": list(STACKING_SIGMA_P),
        "bhattacharyyakernel__sigma_n": list(STACKING_SIGMA_N),
    }
    cv = StratifiedKFold(5, shuffle=True, random_state=random_state)
    search = GridSearchCV(model, grid, cv=cv, n_jobs=n_jobs).fit(X, y)
    best = {k.split("__")[1]: float(v) for k, v in search.best_params_.items()}
    return search.best_estimator_, best


def _records_data(result):
    return [
        [
            {
                "name": r["name"],
                "success": bool(r["success"]),
                "probability": float(r["probability"]),
                "offset_m": float(r["offset"]),
                "release_gap_m": float(r["release_gap"]),
            }
            for r in recs
        ]
        for recs in result.records
    ]


def _tower_table(result):
    labels = [f"tower {t + 1}" for t in range(len(result.records))]
    seqs = [" > ".join(r["name"] for r in recs) for recs in result.records]
    placed = [f"{sum(r['success'] for r in recs)}/{len(recs)}" for recs in result.records]
    fails = [
        ", ".join(f"{k + 1} ({r['name']})" for k, r in enumerate(recs) if not r["success"]) or "-"
        for recs in result.records
    ]
    return format_table(
        "", labels, {"blocks (bottom first)": seqs, "placed": placed, "fell": fails}
    )


def expected_work(quick):
    """One line: the size of the work of :func:`run`."""
    n = sum(len(s) for s in TOWER_SEQUENCES)
    if quick:
        return f"1 build of {n} placement searches (Zero classifier)"
    return (
        f"a 5-fold ISO grid search, then 2 classifiers x 5 seeds x {n} = {10 * n} placement "
        "searches"
    )


def run(*, quick=False, n_jobs=None, random_state=0, output_dir="skcontact_results", progress=None):
    """Build the paper's five block towers with a placement search on simulated blocks.

    A kernel logistic regression with the Bhattacharyya kernel and ``Sigma0 = 0`` (the paper's
    setting; ``reg_covar`` keeps the Gaussians proper) is trained on 60 scenes of
    :func:`skcontact.datasets.make_stacking` (contacts in the interaction frame: origin at the
    top block's centre, first axis along gravity). :func:`build_towers`
    then builds five towers of five toy blocks each: every block is placed where
    :class:`skcontact.placement.PlacementSearch` (20 positions 7.5 mm apart, 5 mm vertical
    steps, a partial noisy top-view scene cloud) finds the most probably stable placement, and
    the tower's static equilibrium is checked after each placement. The full run also repeats
    the build for five noise seeds, and with an ISO ``Sigma0`` chosen by a 5-fold grid search
    over the paper's stacking grid.

    Parameters
    ----------
    quick : bool, default=False
        One build with the Zero classifier only.
    n_jobs : int, default=None
        Parallel jobs of the ISO grid search.
    random_state : int, default=0
        Seed of the training data, the sensor noise and the placement errors.
    output_dir : str, default="skcontact_results"
        Folder for ``towers.png``.
    progress : bool or None, default=None
        Progress reporting per placement.

    Returns
    -------
    ExperimentResult
        The outcome per tower, the counts, data and the figure.
    """
    from ..datasets import make_stacking
    from ..frames import ContactFrameAligner

    start = time.perf_counter()
    data = make_stacking(n_samples=60, random_state=random_state)
    aligner = ContactFrameAligner(frame="axis", origin="metadata", axis="metadata")
    X = aligner.fit_transform(data.contacts)
    y = data.target
    classifiers = {"Zero": _zero_classifier(X, y)}
    if not quick:
        classifiers["ISO"] = _iso_classifier(X, y, n_jobs, random_state)
    seeds = [random_state] if quick else [random_state + k for k in range(5)]

    result = ExperimentResult(name="towers", paper=PAPER, dataset=DATASET)
    counts, runs = {}, {}
    first = None
    for name, (clf, _) in classifiers.items():
        search = PlacementSearch(clf)
        counts[name] = []
        runs[name] = []
        for seed in seeds:
            with progress_label(f"{name} classifier", f"seed {seed}"):
                res = build_towers(search, random_state=seed, progress=progress)
            counts[name].append(res.n_placed)
            runs[name].append(
                {"seed": seed, "n_placed": res.n_placed, "records": _records_data(res)}
            )
            if first is None:
                first = res
    n_total = first.n_attempted
    result.tables.append(
        (
            f"Towers with the Zero classifier (Sigma0 = 0, trained on 60 make_stacking scenes), "
            f"seed {random_state}: {first.n_placed} of {n_total} blocks placed without collapse:",
            _tower_table(first),
        )
    )
    if not quick:
        rows = list(counts)
        result.tables.append(
            (
                f"Blocks placed without collapse (of {n_total}) over noise seeds {seeds}:",
                format_table(
                    "Sigma0",
                    [
                        f"{k} ({', '.join(f'{p}={v:g}' for p, v in classifiers[k][1].items())})"
                        for k in rows
                    ],
                    {
                        "per seed": [" ".join(str(c) for c in counts[k]) for k in rows],
                        "mean": [f"{np.mean(counts[k]):.1f}" for k in rows],
                    },
                ),
            )
        )
    result.tables.append(
        (
            "Ours vs paper:",
            f"{first.n_placed} of {n_total} (Zero, seed {random_state}) | paper: 24 of 25",
        )
    )
    result.data = {
        "quick": quick,
        "n_training_samples": len(y),
        "klr_C": KLR_C,
        "classifiers": {k: v[1] for k, v in classifiers.items()},
        "counts": counts,
        "n_attempted": n_total,
        "runs": runs,
    }
    fig_path = _save_figure(first, os.path.join(output_dir, "towers.png"))
    if fig_path:
        result.figures.append(fig_path)
    result.seconds = time.perf_counter() - start
    return result


def _save_figure(res, path):
    plt = agg_pyplot()
    if plt is None:
        return None
    from ..plotting import plot_towers

    os.makedirs(os.path.dirname(path) or ".", exist_ok=True)
    fig = plot_towers(res)
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path
