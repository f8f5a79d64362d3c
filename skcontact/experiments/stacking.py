"""Stacking experiment (paper Section 3.3, Fig. 12): Zero vs ISO vs ARD hyperparameters."""

from __future__ import annotations

import time

from sklearn.model_selection import StratifiedKFold
from sklearn.pipeline import make_pipeline

from ._common import (
    BEYOND_PAPER,
    STAND_IN,
    beyond_paper_methods,
    curve_work,
    learning_curve_result,
    run_learning_curves,
    wants_beyond_paper,
)

#: The stacking grids of the paper (Section 3.3.1): zero included, positions in metres.
STACKING_SIGMA_P = (0.0, 0.005, 0.01, 0.025, 0.05, 0.10)
STACKING_SIGMA_N = (0.0, 0.05, 0.1, 0.25, 0.5, 1.0)

#: (sizes, folds, resamples) of the quick and the full run.
SETTINGS = {True: ([10, 30], 3, 3), False: ([5, 10, 20, 30, 40, 54], 10, 25)}

#: What the dataset is, and why the numbers may differ from the paper's.
DATASET = f"60 make_stacking scenes (simulated block placements, statics-labelled): {STAND_IN}."

PAPER = (
    "60 real scenes, 10-fold CV: ARD > ISO > Zero at every size (Fig. 12); 97.5 % accuracy "
    "with 30 training samples (abstract)."
)


def _methods(X, klr_c):
    from .. import BhattacharyyaKernel, KernelLogisticRegression
    from ..kernels import ard_grid

    def pipe(**kernel_params):
        return make_pipeline(
            BhattacharyyaKernel(**kernel_params),
            KernelLogisticRegression(C=klr_c, kernel="precomputed"),
        )

    iso = {
        "bhattacharyyakernel__sigma_p": list(STACKING_SIGMA_P),
        "bhattacharyyakernel__sigma_n": list(STACKING_SIGMA_N),
    }
    ard = {
        "bhattacharyyakernel__sigma0": ard_grid(
            position_values=(0.0, 0.10), normal_values=(0.0, 1.0)
        )
    }
    return {
        "Zero": (pipe(sigma_p=0.0, sigma_n=0.0), X, None),
        "ISO": (pipe(), X, iso),
        "ARD": (pipe(), X, ard),
    }


def expected_work(quick):
    """One line: the size of the work of :func:`run`."""
    sizes, folds, resamples = SETTINGS[bool(quick)]
    return curve_work(3 + (len(BEYOND_PAPER) if quick else 0), len(sizes), folds, resamples)


def run(
    *,
    quick=False,
    n_jobs=None,
    random_state=0,
    output_dir="skcontact_results",
    progress=None,
    beyond_paper=None,
):
    """Re-run the stacking experiment on :func:`skcontact.datasets.make_stacking`.

    Parameters
    ----------
    quick : bool, default=False
        Fewer folds, sizes and resamples (a first look in seconds).
    n_jobs : int, default=None
        Parallel jobs of the learning-curve protocol.
    random_state : int, default=0
        Seed of the dataset and the protocol.
    output_dir : str, default="skcontact_results"
        Folder for the figure.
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
        Learning-curve table per hyperparameter structure, data and figure.
    """
    from ..datasets import make_stacking
    from ..frames import ContactFrameAligner

    start = time.perf_counter()
    data = make_stacking(n_samples=60, random_state=random_state)
    aligner = ContactFrameAligner(frame="axis", origin="metadata", axis="metadata")
    X = aligner.fit_transform(data.contacts)
    y = data.target
    sizes, folds, resamples = SETTINGS[bool(quick)]
    cv = StratifiedKFold(folds, shuffle=True, random_state=random_state)
    methods = _methods(X, klr_c=10.0)
    if wants_beyond_paper(quick, beyond_paper):
        methods.update(beyond_paper_methods(data.contacts, X, random_state=random_state))
    curves, seconds = run_learning_curves(
        methods,
        y,
        train_sizes=sizes,
        cv=cv,
        n_resamples=resamples,
        inner_cv=5,
        fix_params_above=None,
        n_jobs=n_jobs,
        random_state=random_state,
        progress=progress,
    )
    return learning_curve_result(
        "stacking",
        curves,
        seconds,
        dataset="make_stacking",
        dataset_line=DATASET,
        paper=PAPER,
        compare_at=30,
        paper_at="97.5 % (ARD)",
        figure_title="Stacking: hyperparameter structures (cf. paper Fig. 12)",
        output_dir=output_dir,
        quick=quick,
        start=start,
    )
