"""Clustering experiment (paper Section 3.4, Fig. 15): discovering interaction types."""

from __future__ import annotations

import os
import time

import numpy as np
from sklearn.metrics import adjusted_rand_score

from ._common import STAND_IN, agg_pyplot
from ._report import ExperimentResult, format_table

#: What the dataset is, and why the numbers may differ from the paper's.
DATASET = (
    f"25 make_interactions scenes (simulated tool-object contacts of five interaction "
    f"types): {STAND_IN}."
)

PAPER = (
    "25 real scenes (placing, inserting, cutting, wiping, pushing), sigma_p = 3.5 cm: "
    "3 clusters with sigma_n = 0.35 (insertion and pushing apart; placing, cutting and wiping "
    "together) and 4 with sigma_n = 0.035 (cutting separated); mean kernel value between "
    "cutting and placing 0.63 -> 0.44."
)

SETTINGS = ((0.035, 0.35), (0.035, 0.035))


def _mean_between(K, target, names, a, b):
    if a not in names or b not in names:
        return float("nan")
    ia, ib = names.index(a), names.index(b)
    return float(K[np.ix_(target == ia, target == ib)].mean())


def expected_work(quick):
    """One line: the size of the work of :func:`run`."""
    trials = 300 if quick else 1500
    return f"{len(SETTINGS)} kernel settings x {trials} spectral-clustering trials on 25 scenes"


def run(*, quick=False, n_jobs=None, random_state=0, output_dir="skcontact_results", progress=None):
    """Re-run the clustering experiment on :func:`skcontact.datasets.make_interactions`.

    Parameters
    ----------
    quick : bool, default=False
        300 instead of the paper's 1500 clusterings per setting.
    n_jobs : int, default=None
        Threads of the clustering trials.
    random_state : int, default=0
        Seed of the scenes and the clusterings.
    output_dir : str, default="skcontact_results"
        Folder for the figure.
    progress : bool or None, default=None
        Unused (the experiment takes seconds); accepted for a uniform interface.

    Returns
    -------
    ExperimentResult
        Clusters found and adjusted Rand index per setting, data and figure.
    """
    from .. import BhattacharyyaKernel, SpectralContactClustering
    from ..datasets import make_interactions
    from ..frames import ContactFrameAligner

    start = time.perf_counter()
    data = make_interactions(n_per_type=5, random_state=random_state)
    names = list(data.target_names)
    target = np.asarray(data.target)
    X = ContactFrameAligner(frame="axis", origin="metadata", axis="metadata").fit_transform(
        data.contacts
    )
    rows, outcome = [], []
    for sigma_p, sigma_n in SETTINGS:
        K = BhattacharyyaKernel(sigma_p=sigma_p, sigma_n=sigma_n).fit_transform(X)
        model = SpectralContactClustering(
            n_trials=300 if quick else 1500, random_state=random_state, n_jobs=n_jobs
        ).fit(K)
        ari = adjusted_rand_score(target, model.labels_)
        cut_place = _mean_between(K, target, names, "cutting", "placing")
        groups = []
        for c in range(model.n_clusters_):
            members = target[model.labels_ == c]
            kinds = sorted({names[t] for t in members})
            groups.append("+".join(kinds))
        rows.append((sigma_p, sigma_n))
        outcome.append(
            {
                "sigma_p": sigma_p,
                "sigma_n": sigma_n,
                "n_clusters": int(model.n_clusters_),
                "adjusted_rand_index": float(ari),
                "score": float(model.score_),
                "labels": model.labels_.tolist(),
                "clusters": groups,
                "mean_kernel_cutting_placing": cut_place,
                "kernel": K.tolist(),
            }
        )
    table = format_table(
        "sigma_p, sigma_n",
        [f"{100 * p:g} cm, {n:g}" for p, n in rows],
        {
            "clusters": [str(o["n_clusters"]) for o in outcome],
            "ARI": [f"{o['adjusted_rand_index']:.2f}" for o in outcome],
            "k(cut, place)": [f"{o['mean_kernel_cutting_placing']:.2f}" for o in outcome],
            "clusters found": [" | ".join(o["clusters"]) for o in outcome],
        },
    )
    result = ExperimentResult(name="clustering", paper=PAPER, dataset=DATASET)
    result.tables.append((f"Spectral clustering of {len(target)} make_interactions scenes:", table))
    result.data = {
        "settings": outcome,
        "target": target.tolist(),
        "target_names": names,
        "quick": quick,
    }
    fig = _figure(outcome, target, names, os.path.join(output_dir, "clustering.png"))
    if fig:
        result.figures.append(fig)
    result.seconds = time.perf_counter() - start
    return result


def _figure(outcome, target, names, path):
    plt = agg_pyplot()
    if plt is None:
        return None
    from ..plotting import plot_coclustering, plot_kernel_matrix

    name_labels = np.asarray(names)[target]
    order = np.argsort(name_labels, kind="stable")
    fig, axes = plt.subplots(len(outcome), 2, figsize=(11, 4.8 * len(outcome)), squeeze=False)
    for row, o in enumerate(outcome):
        setting = f"sigma_p = {100 * o['sigma_p']:g} cm, sigma_n = {o['sigma_n']:g}"
        plot_kernel_matrix(
            np.asarray(o["kernel"]),
            ax=axes[row, 0],
            labels=name_labels,
            vmin=0.0,
            vmax=1.0,
            title=f"Kernel values ({setting})",
        )
        plot_coclustering(np.asarray(o["labels"]), ax=axes[row, 1], order=order)
        axes[row, 1].set_title(
            f"Same cluster: {o['n_clusters']} clusters, ARI {o['adjusted_rand_index']:.2f}"
        )
    fig.suptitle("Clustering interactions, samples grouped by true type (cf. paper Fig. 15)")
    fig.tight_layout()
    os.makedirs(os.path.dirname(path) or ".", exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
