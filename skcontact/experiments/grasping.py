"""Grasping experiment (paper Section 3.1, Figs. 3 and 4): Bhat vs NEL vs Exp chi2 vs BoF."""

from __future__ import annotations

import os
import time

import numpy as np
from sklearn.model_selection import StratifiedKFold
from sklearn.pipeline import make_pipeline
from sklearn.preprocessing import StandardScaler

from ._common import (
    BEYOND_PAPER,
    STAND_IN,
    accuracy_at,
    agg_pyplot,
    beyond_paper_methods,
    curve_work,
    curves_data,
    gram_cache_for,
    iso_param_grid,
    run_learning_curves,
    save_learning_curve_figure,
    wants_beyond_paper,
)
from ._report import ExperimentResult, format_table, learning_curve_table

#: (n_samples, folds, resamples, sizes, fix_params_above) of the quick and the full run.
SETTINGS = {
    True: (300, 3, 3, [10, 30, 100], None),
    False: (2000, 5, 25, [10, 20, 30, 50, 100, 150, 200, 500, 1000], 200),
}

#: What the dataset is, and why the numbers may differ from the paper's.
DATASET = f"make_grasping grasps (simulated hand and lift outcomes): {STAND_IN}."

PAPER = (
    "2000 simulated Barrett grasps (GraspIt), 5-fold CV, 25 resamples: at 30 training samples "
    "Bhat 71.9 %, NEL 65.6 %, BoF 62.5 % (Section 3.1.4); Bhat highest, most clearly at small "
    "sizes (Fig. 3); Bhat selects small sigma_p (Fig. 4)."
)
PAPER_AT_30 = {"Bhat": 71.9, "NEL": 65.6, "BoF": 62.5}

#: Classifier regularisation used with every kernel (kernel logistic regression C).
KLR_C = 10.0


def dictionary_from_all_contacts(X, n_words=64, random_state=0):
    """The bag-of-contacts dictionary: k-means over all contacts of the dataset (as the paper)."""
    from sklearn.cluster import KMeans

    km = KMeans(n_clusters=n_words, n_init=1, random_state=random_state).fit(X.points)
    return km.cluster_centers_


def methods(X, *, dictionary, grid_p, grid_n):
    """The four compared representations as (estimator, X, param_grid) triples."""
    from .. import (
        BagOfContacts,
        BhattacharyyaKernel,
        ExpChi2Kernel,
        KernelLogisticRegression,
        NormalizedExpectedLikelihoodKernel,
    )

    def klr():
        return KernelLogisticRegression(C=KLR_C, kernel="precomputed")

    return {
        "Bhat": (
            make_pipeline(BhattacharyyaKernel(), klr()),
            X,
            iso_param_grid("bhattacharyyakernel", grid_p, grid_n),
        ),
        "NEL": (
            make_pipeline(NormalizedExpectedLikelihoodKernel(), klr()),
            X,
            iso_param_grid("normalizedexpectedlikelihoodkernel", grid_p, grid_n),
        ),
        "Exp chi2": (
            make_pipeline(BagOfContacts(dictionary=dictionary), ExpChi2Kernel(gamma=2.0), klr()),
            X,
            iso_param_grid("bagofcontacts", grid_p, grid_n),
        ),
        "BoF": (
            make_pipeline(
                BagOfContacts(dictionary=dictionary, bias=True),
                StandardScaler(),
                # Equal to L2 logistic regression (LogisticRegression(C=1.0)), fitted by
                # Newton steps in the dual, which is much faster for these small problems.
                KernelLogisticRegression(C=1.0, kernel="linear"),
            ),
            X,
            iso_param_grid("bagofcontacts", grid_p, grid_n),
        ),
    }


def hyperparameter_histograms(curves, sizes):
    """Counts of the selected (sigma_p, sigma_n) per method for the sizes 10..100 (Fig. 4)."""
    out = {}
    for name, curve in curves.items():
        counts = {"sigma_p": {}, "sigma_n": {}}
        for record in curve.selected_params:
            if record["size"] not in sizes or not record.get("searched", True):
                continue
            for key, value in record["params"].items():
                short = key.rsplit("__", 1)[-1]
                if short in counts:
                    counts[short][value] = counts[short].get(value, 0) + 1
        out[name] = counts
    return out


def _histogram_table(histograms, grid_p, grid_n):
    lines = []
    for short, grid, unit in (("sigma_p", grid_p, 100.0), ("sigma_n", grid_n, 1.0)):
        columns = {name: [str(h[short].get(v, 0)) for v in grid] for name, h in histograms.items()}
        label = "sigma_p (cm)" if short == "sigma_p" else "sigma_n"
        lines.append(format_table(label, [f"{unit * v:g}" for v in grid], columns))
    return "\n\n".join(lines)


def _save_histogram_figure(histograms, grid_p, grid_n, path):
    plt = agg_pyplot()
    if plt is None:
        return None
    names = list(histograms)
    fig, axes = plt.subplots(len(names), 2, figsize=(8, 2.2 * len(names)), squeeze=False)
    for row, name in enumerate(names):
        for col, (short, grid, scale, label) in enumerate(
            (("sigma_p", grid_p, 100.0, "sigma_p (cm)"), ("sigma_n", grid_n, 1.0, "sigma_n"))
        ):
            ax = axes[row, col]
            counts = [histograms[name][short].get(v, 0) for v in grid]
            ax.bar(range(len(grid)), counts, color="tab:blue" if col == 0 else "tab:orange")
            ax.set_xticks(range(len(grid)), [f"{scale * v:g}" for v in grid])
            ax.set_xlabel(label)
            ax.set_ylabel("times selected")
            ax.set_title(f"{name}: selected {label}", fontsize=9)
    fig.suptitle("Selected hyperparameters, 10-100 training grasps (cf. paper Fig. 4)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def expected_work(quick):
    """One line: the size of the work of :func:`run`."""
    n_samples, folds, resamples, sizes, _ = SETTINGS[bool(quick)]
    return f"{n_samples} grasps; " + curve_work(
        4 + (len(BEYOND_PAPER) if quick else 0), len(sizes), folds, resamples
    )


def run(
    *,
    quick=False,
    n_jobs=None,
    random_state=0,
    output_dir="skcontact_results",
    progress=None,
    beyond_paper=None,
):
    """Re-run the grasping experiment on :func:`skcontact.datasets.make_grasping`.

    Parameters
    ----------
    quick : bool, default=False
        300 grasps, three folds, three resamples and a 3 x 3 grid instead of 2000 grasps,
        five folds, 25 resamples and the paper's 6 x 6 grid.
    n_jobs : int, default=None
        Parallel jobs of the learning-curve protocol.
    random_state : int, default=0
        Seed of the dataset and the protocol.
    output_dir : str, default="skcontact_results"
        Folder for the figures.
    progress : bool or None, default=None
        Progress bar setting passed to the protocol.
    beyond_paper : bool, default=None
        Add the two rows beyond the paper: the recommended classifier
        (:class:`~skcontact.ContactClassifierCV`) and the summary-feature SVM. None means with
        ``quick`` only: in the full protocol the recommended classifier's own inner searches
        multiply the run time (hours for grasping), so pass True to include them.

    Returns
    -------
    ExperimentResult
        Learning-curve table, selected-hyperparameter counts, data and figures.
    """
    from ..datasets import make_grasping
    from ._common import PAPER_SIGMA_N, PAPER_SIGMA_P

    start = time.perf_counter()
    n_samples, folds, resamples, sizes, fix_above = SETTINGS[bool(quick)]
    if quick:
        grid_p, grid_n = PAPER_SIGMA_P[::2], PAPER_SIGMA_N[1::2]
    else:
        grid_p, grid_n = PAPER_SIGMA_P, PAPER_SIGMA_N
    data = make_grasping(n_samples=n_samples, random_state=random_state)
    X, y = data.contacts, data.target
    dictionary = dictionary_from_all_contacts(X, random_state=random_state)
    cv = StratifiedKFold(folds, shuffle=True, random_state=random_state)
    with gram_cache_for(n_samples, len(grid_p) * len(grid_n)):
        rows = methods(X, dictionary=dictionary, grid_p=grid_p, grid_n=grid_n)
        # successive halving keeps the recommended classifier's searches practical at 1000
        if wants_beyond_paper(quick, beyond_paper):
            rows.update(
                beyond_paper_methods(
                    data.contacts_object,
                    X,
                    random_state=random_state,
                    search="grid" if quick else "halving",
                )
            )
        curves, seconds = run_learning_curves(
            rows,
            y,
            train_sizes=sizes,
            cv=cv,
            n_resamples=resamples,
            inner_cv=5,
            fix_params_above=fix_above,
            n_jobs=n_jobs,
            random_state=random_state,
            progress=progress,
        )
    result = ExperimentResult(name="grasping", paper=PAPER, dataset=DATASET)
    result.tables.append(
        (
            f"Accuracy (%) on make_grasping ({n_samples} grasps, {np.mean(y) * 100:.0f} % "
            "successful), mean ± s.e.:",
            learning_curve_table(curves),
        )
    )
    at30 = {name: accuracy_at(c, 30) for name, c in curves.items()}
    result.tables.append(
        (
            "At 30 training samples, ours vs paper:",
            format_table(
                "method",
                list(at30),
                {
                    "ours (%)": [f"{v:.1f}" for v in at30.values()],
                    "paper (%)": [
                        f"{PAPER_AT_30[k]:.1f}" if k in PAPER_AT_30 else "-" for k in at30
                    ],
                },
            ),
        )
    )
    hist_sizes = [s for s in sizes if 10 <= s <= 100]
    histograms = hyperparameter_histograms(
        {k: c for k, c in curves.items() if k not in BEYOND_PAPER}, hist_sizes
    )
    result.tables.append(
        (
            f"Selected hyperparameters (counts over fits at sizes {hist_sizes}):",
            _histogram_table(histograms, grid_p, grid_n),
        )
    )
    result.data = {
        "curves": curves_data(curves, seconds),
        "class_balance": float(np.mean(y)),
        "n_samples": n_samples,
        "quick": quick,
        "hyperparameter_counts": {
            name: {k: {str(v): c for v, c in d.items()} for k, d in h.items()}
            for name, h in histograms.items()
        },
    }
    for fig in (
        save_learning_curve_figure(
            curves,
            os.path.join(output_dir, "grasping_learning_curves.png"),
            "Blind grasping: contact representations (cf. paper Fig. 3)",
        ),
        _save_histogram_figure(
            histograms, grid_p, grid_n, os.path.join(output_dir, "grasping_hyperparameters.png")
        ),
    ):
        if fig:
            result.figures.append(fig)
    result.seconds = time.perf_counter() - start
    return result
