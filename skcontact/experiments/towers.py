"""Block-tower experiment (paper Section 3.3.3, Fig. 13): towers built by placement search."""

from __future__ import annotations

import os
import time

import numpy as np

from ._report import ExperimentResult, format_table

PAPER = (
    "classifier trained on the 60 stacking scenes, Sigma0 = 0; five towers of five blocks: "
    "24 of 25 blocks placed without knocking any down (one misplaced by a few mm fell); the "
    "arch was placed across gaps (Fig. 13)."
)

#: Inverse regularisation of the kernel logistic regression (as in the stacking experiment).
KLR_C = 10.0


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


def run(*, quick=False, n_jobs=None, random_state=0, output_dir="skcontact_results", progress=None):
    """Build the paper's five block towers with a placement search on simulated blocks.

    A kernel logistic regression with the Bhattacharyya kernel and ``Sigma0 = 0`` (the paper's
    setting; ``reg_covar`` keeps the Gaussians proper) is trained on 60 scenes of
    :func:`skcontact.datasets.make_stacking` (contacts in the interaction frame: origin at the
    top block's centre, first axis along gravity). :func:`skcontact.placement.build_towers`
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
    from ..placement import PlacementSearch, build_towers

    start = time.perf_counter()
    data = make_stacking(n_samples=60, random_state=random_state)
    aligner = ContactFrameAligner(frame="axis", origin="metadata", axis="metadata")
    X = aligner.fit_transform(data.contacts)
    y = data.target
    classifiers = {"Zero": _zero_classifier(X, y)}
    if not quick:
        classifiers["ISO"] = _iso_classifier(X, y, n_jobs, random_state)
    seeds = [random_state] if quick else [random_state + k for k in range(5)]

    result = ExperimentResult(name="towers", paper=PAPER)
    counts, runs = {}, {}
    first = None
    for name, (clf, _) in classifiers.items():
        search = PlacementSearch(clf)
        counts[name] = []
        runs[name] = []
        for seed in seeds:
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
    try:
        import matplotlib

        matplotlib.use("Agg", force=False)
        import matplotlib.pyplot as plt
    except ImportError:
        return None
    from ..placement import plot_towers

    os.makedirs(os.path.dirname(path) or ".", exist_ok=True)
    fig = plot_towers(res)
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path
