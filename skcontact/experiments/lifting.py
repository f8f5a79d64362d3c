"""Lifting experiment (paper Section 3.2, Fig. 10): hand vs object frame, Pos vs PosNorm."""

from __future__ import annotations

import time

from sklearn.model_selection import StratifiedKFold
from sklearn.pipeline import make_pipeline

from ._common import (
    BEYOND_PAPER,
    PAPER_SIGMA_N,
    PAPER_SIGMA_P,
    STAND_IN,
    beyond_paper_methods,
    curve_work,
    learning_curve_result,
    run_learning_curves,
    wants_beyond_paper,
)

#: (sizes, folds, resamples) of the quick and the full run.
SETTINGS = {True: ([10, 40], 3, 3), False: ([10, 20, 30, 40, 54], 10, 25)}

#: What the dataset is, and why the numbers may differ from the paper's.
DATASET = f"60 make_lifting lifts (simulated grasps and lifts): {STAND_IN}."

PAPER = (
    "60 real lifts, 10-fold CV: Obj-PosNorm 89.3 % vs Obj-Pos 82.7 % at 40 training samples; "
    "object-relative frames beat hand-relative ones (Fig. 10); 85.93 % at 30 samples (abstract)."
)


def positions_only(X):
    """Keep the three position columns of every contact (the paper's "Pos" representation)."""
    return X.derive(X.points[:, :3], tag="positions-only")


def conditions(contacts):
    """The four contact representations of the lifting experiment, as ContactSets."""
    from ..frames import ContactFrameAligner

    hand = ContactFrameAligner(frame="full", origin="metadata", rotation="metadata")
    obj = ContactFrameAligner(
        frame="axis", origin="metadata", origin_key="object_origin", axis="metadata"
    )
    X_hand = hand.fit_transform(contacts)
    X_obj = obj.fit_transform(contacts)
    return {
        "Hand-Pos": positions_only(X_hand),
        "Hand-PosNorm": X_hand,
        "Obj-Pos": positions_only(X_obj),
        "Obj-PosNorm": X_obj,
    }


def expected_work(quick):
    """One line: the size of the work of :func:`run`."""
    sizes, folds, resamples = SETTINGS[bool(quick)]
    return curve_work(4 + (len(BEYOND_PAPER) if quick else 0), len(sizes), folds, resamples)


def run(
    *,
    quick=False,
    n_jobs=None,
    random_state=0,
    output_dir="skcontact_results",
    progress=None,
    beyond_paper=None,
):
    """Re-run the lifting experiment on :func:`skcontact.datasets.make_lifting`.

    Parameters
    ----------
    quick : bool, default=False
        Fewer folds, sizes and resamples and a smaller grid.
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
        Learning-curve table per condition, data and figure.
    """
    from .. import BhattacharyyaKernel, KernelLogisticRegression
    from ..datasets import make_lifting

    start = time.perf_counter()
    data = make_lifting(n_samples=60, random_state=random_state)
    y = data.target
    sizes, folds, resamples = SETTINGS[bool(quick)]
    if quick:
        grid_p, grid_n = PAPER_SIGMA_P[1::2], PAPER_SIGMA_N[1::2]
    else:
        grid_p, grid_n = PAPER_SIGMA_P, PAPER_SIGMA_N
    methods = {}
    for name, X in conditions(data.contacts).items():
        estimator = make_pipeline(
            BhattacharyyaKernel(), KernelLogisticRegression(C=10.0, kernel="precomputed")
        )
        grid = {"bhattacharyyakernel__sigma_p": list(grid_p)}
        if X.n_features > 3:
            grid["bhattacharyyakernel__sigma_n"] = list(grid_n)
        methods[name] = (estimator, X, grid)
    if wants_beyond_paper(quick, beyond_paper):
        methods.update(
            beyond_paper_methods(
                data.contacts, methods["Obj-PosNorm"][1], random_state=random_state
            )
        )
    cv = StratifiedKFold(folds, shuffle=True, random_state=random_state)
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
        "lifting",
        curves,
        seconds,
        dataset="make_lifting",
        dataset_line=DATASET,
        paper=PAPER,
        compare_at=40,
        paper_at="Obj-PosNorm 89.3 %, Obj-Pos 82.7 %",
        figure_title="Lifting: interaction frames and representations (cf. paper Fig. 10)",
        output_dir=output_dir,
        quick=quick,
        start=start,
    )
