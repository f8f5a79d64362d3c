"""Timing study (paper Section 3.1.3): time to compute each representation's values."""

from __future__ import annotations

import time

import numpy as np

from ._common import PAPER_SIGMA_N, PAPER_SIGMA_P, STAND_IN
from ._report import ExperimentResult, format_table

PAPER_SECONDS = {
    "Bhat": (0.187, 0.693),
    "NEL": (0.215, 0.837),
    "Exp chi2": (0.050, 0.142),
    "BoF": (0.029, 0.056),
}
#: What the dataset is, and why the numbers may differ from the paper's.
DATASET = f"make_grasping grasps (simulated hand): {STAND_IN}; timings also depend on this machine."

PAPER = (
    "Matlab, 1.8 GHz Core i7, mean over the 36 grid settings; 64 / 128 samples: "
    + ", ".join(f"{k} {a} s / {b} s" for k, (a, b) in PAPER_SECONDS.items())
    + " (dictionary given, k-means excluded)."
)


def _time_representations(X, dictionary, settings):
    from .. import (
        BagOfContacts,
        BhattacharyyaKernel,
        ExpChi2Kernel,
        NormalizedExpectedLikelihoodKernel,
    )

    timers = {name: [] for name in PAPER_SECONDS}
    for sigma_p, sigma_n in settings:
        params = {"sigma_p": sigma_p, "sigma_n": sigma_n}
        for name in timers:
            t0 = time.perf_counter()
            if name == "Bhat":
                BhattacharyyaKernel(**params, cache=False).fit_transform(X)
            elif name == "NEL":
                NormalizedExpectedLikelihoodKernel(**params, cache=False).fit_transform(X)
            else:
                features = BagOfContacts(dictionary=dictionary, **params).fit_transform(X)
                if name == "Exp chi2":
                    ExpChi2Kernel(gamma=2.0).fit_transform(features)
            timers[name].append(time.perf_counter() - t0)
    return {name: float(np.mean(t)) for name, t in timers.items()}


def expected_work(quick):
    """One line: the size of the work of :func:`run`."""
    sizes = "64 and 128" if quick else "64, 128 (36 settings) and 2000 (3 settings)"
    return f"4 representations timed on {sizes} grasps"


def run(*, quick=False, n_jobs=None, random_state=0, output_dir="skcontact_results", progress=None):
    """Time the four representations on grasps from :func:`skcontact.datasets.make_grasping`.

    Parameters
    ----------
    quick : bool, default=False
        64 and 128 samples only (the full run adds 2000).
    n_jobs : int, default=None
        Unused: timings are single-threaded, like the paper's.
    random_state : int, default=0
        Seed of the grasps.
    output_dir : str, default="skcontact_results"
        Unused (no figure).
    progress : bool or None, default=None
        Unused.

    Returns
    -------
    ExperimentResult
        Seconds per representation and sample count, beside the paper's.
    """
    from ..datasets import make_grasping
    from .grasping import dictionary_from_all_contacts

    start = time.perf_counter()
    sizes = [64, 128] if quick else [64, 128, 2000]
    data = make_grasping(n_samples=max(sizes), random_state=random_state)
    dictionary = dictionary_from_all_contacts(data.contacts, random_state=random_state)
    settings = [(p, n) for p in PAPER_SIGMA_P for n in PAPER_SIGMA_N]
    # Warm-up: compile and load the numba engines outside the timed region.
    _time_representations(data.contacts[:8], dictionary, settings[:1])
    measured = {}
    for n in sizes:
        use = settings if n <= 128 else settings[:3]
        measured[n] = _time_representations(data.contacts[:n], dictionary, use)
    columns = {}
    for n in sizes:
        columns[f"ours {n} (s)"] = [f"{measured[n][k]:.4f}" for k in PAPER_SECONDS]
    for j, n in enumerate((64, 128)):
        columns[f"paper {n} (s)"] = [f"{PAPER_SECONDS[k][j]:.3f}" for k in PAPER_SECONDS]
    columns["speed-up at 128"] = [
        f"{PAPER_SECONDS[k][1] / measured[128][k]:.0f}x" for k in PAPER_SECONDS
    ]
    result = ExperimentResult(name="timing", paper=PAPER, dataset=DATASET)
    result.tables.append(
        (
            "Seconds to compute all kernel / feature values (mean over the 36 settings"
            + ("; 3 settings at 2000" if 2000 in sizes else "")
            + "; one thread):",
            format_table("method", list(PAPER_SECONDS), columns),
        )
    )
    result.data = {"seconds": {str(n): v for n, v in measured.items()}, "paper": PAPER_SECONDS}
    result.seconds = time.perf_counter() - start
    return result
