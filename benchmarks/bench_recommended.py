"""The recommended classifier against the simple baseline and the plain Bhattacharyya pipeline.

The paper's resampling protocol (:func:`skcontact.model_selection.contact_learning_curve`:
outer stratified K-fold, training sets drawn with replacement from each fold's pool at 30, 100
and 300 sets, or the pool's largest size) on three datasets:

* ``make_grasping``: contacts in the palm frame for the baselines; the recommended
  classifier gets them in the object frame with the palm pose as metadata (as ``reproduce``);
* ``make_lifting``: world-frame contacts with the hand frame (``origin``, ``rotation``) and the
  object frame (``object_origin``, ``axis``) as metadata;
* ``make_stacking``: world-frame contacts, interaction-frame ``origin`` and ``axis`` metadata.

Methods:

* ``Recommended``: :class:`skcontact.ContactClassifierCV` with its defaults; it chooses the
  representation, the frame (from the metadata) and the hyperparameters by its own inner
  3-fold CV on each drawn training set (repeated 5 times at 30 sets, twice at 100), and
  lets the representations that score alike vote;
* ``SVM summary``: :class:`skcontact.ContactSummaryFeatures`, ``StandardScaler`` and an RBF
  ``SVC``, C in {0.3, ..., 100} x gamma in {0.003, ..., 0.3}, in the dataset's paper frame
  (grasping: palm; lifting: object; stacking: interaction frame);
* ``Bhat``: ``BhattacharyyaKernel`` + ``KernelLogisticRegression`` in the same frame, sigma_p in
  {1, 2.5, 5, 10} cm x sigma_n in {0.1, 0.25, 0.5, 1} x C in {10, 100, 1000}.

The baselines' grids are searched by the protocol's inner 3-fold CV. Paired differences to
``SVM summary`` are over the same test samples and drawn training sets; their standard errors
are over test samples only. ``fit (s)`` is the wall time of one ``Recommended`` fit on the
largest size (one BLAS thread, serial search).

Measured (``--folds 3 --resamples 5``, seeds 0 and 1, both seeds at once on 2 cores; paired
differences in points, standard errors over test samples only, so training-draw noise is
understated). The recommended classifier is the default soft vote (``ensemble=True``); the
single choice of the selection rule (``--no-ensemble``, measured last session) in brackets::

    Rec - SVM summary        30              100             300
    grasping  seed 0    +3.8 ± 0.8 (+2.7)  +1.7 ± 0.8 (+0.1)  +1.6 ± 1.0 (+0.7)
              seed 1    +2.9 ± 1.0 (+1.3)  +0.3 ± 0.9 (-2.0)  +1.6 ± 0.9 (+0.5)
    lifting   seed 0    +2.4 ± 0.5 (+1.1)  +0.7 ± 0.4 (+0.0)  +0.7 ± 0.4 (+0.7)
              seed 1    +0.8 ± 0.4 (+0.2)  +0.3 ± 0.3 (-0.4)  +1.9 ± 0.6 (+1.4)
    stacking  seed 0   +11.4 ± 1.2 (+11.8) +7.5 ± 1.0 (+7.6)  +6.0 ± 1.0 (+5.4)
              seed 1   +17.5 ± 1.3 (+17.6) +7.7 ± 1.0 (+6.2)  +5.3 ± 1.0 (+4.5)

    Rec - Bhat: lowest -0.8 ± 0.7 (stacking 30, seed 0), then -0.4 ± 0.6 (stacking 100,
    seed 0); every other cell is positive, up to +4.1 ± 0.7 on grasping.

One fit on 300 sets: 1.4-2.5 s with both seeds running (two runs each). The vote's rule (each
representation's pick votes when within two standard errors of the best pick; probabilities
averaged) was chosen on seeds 2 and 3 of the same protocol, not on these draws; there the
single choice fell to -1.7 ± 0.6 points below the SVM (lifting, 30 sets, seed 3) and the vote
was at or above the SVM in all 18 cells.

Run::

    python benchmarks/bench_recommended.py                       # 5 folds, 25 resamples (hours)
    python benchmarks/bench_recommended.py --folds 3 --resamples 2   # a reduced run
    python benchmarks/bench_recommended.py --quick               # smoke run
    python benchmarks/bench_recommended.py --folds 3 --resamples 5 --no-ensemble  # single choice
"""

import argparse
import time
import warnings

import numpy as np
from sklearn.model_selection import StratifiedKFold
from sklearn.pipeline import make_pipeline
from sklearn.preprocessing import StandardScaler
from sklearn.svm import SVC
from threadpoolctl import threadpool_limits

from skcontact import (
    BhattacharyyaKernel,
    ContactClassifierCV,
    ContactFrameAligner,
    ContactSummaryFeatures,
    KernelLogisticRegression,
)
from skcontact.datasets import make_grasping, make_lifting, make_stacking
from skcontact.model_selection import contact_learning_curve

SVM_GRID = {
    "svc__C": [0.3, 1.0, 3.0, 10.0, 30.0, 100.0],
    "svc__gamma": [0.003, 0.01, 0.03, 0.1, 0.3],
}
BHAT_GRID = {
    "bhattacharyyakernel__sigma_p": [0.01, 0.025, 0.05, 0.1],
    "bhattacharyyakernel__sigma_n": [0.1, 0.25, 0.5, 1.0],
    "kernellogisticregression__C": [10.0, 100.0, 1000.0],
}


def _dataset(name, n, seed):
    """The recommended classifier's input, the baselines' input and paper frame, and labels."""
    if name == "grasping":
        data = make_grasping(n, random_state=seed)
        # as in `skcontact reproduce grasping`: object-frame contacts with the palm pose, so
        # that the "full" frame candidate maps them into the palm frame
        return data.contacts_object, data.contacts, None, data.target
    if name == "lifting":
        data = make_lifting(n, random_state=seed)
        frame = ContactFrameAligner(
            frame="axis", origin="metadata", axis="metadata", origin_key="object_origin"
        )
        return data.contacts, data.contacts, frame, data.target
    data = make_stacking(n, random_state=seed)
    frame = ContactFrameAligner(frame="axis", origin="metadata", axis="metadata")
    return data.contacts, data.contacts, frame, data.target


def _recommended(args):
    return ContactClassifierCV(
        n_repeats=args.n_repeats, ensemble=not args.no_ensemble, random_state=args.seed
    )


def _methods(frame, args):
    head = [] if frame is None else [frame]
    return {
        "Recommended": (_recommended(args), None),
        "SVM summary": (
            make_pipeline(*head, ContactSummaryFeatures(), StandardScaler(), SVC()),
            SVM_GRID,
        ),
        "Bhat": (
            make_pipeline(*head, BhattacharyyaKernel(), KernelLogisticRegression()),
            BHAT_GRID,
        ),
    }


def _run(name, args):
    X_rec, X, frame, y = _dataset(name, args.n_samples, args.seed)
    pool = len(X) * (args.folds - 1) // args.folds
    sizes = [s for s in args.sizes if s <= pool] or [pool]
    print(
        f"\n{name}: {len(X)} samples, {np.mean(y):.1%} positive, sizes {sizes}, "
        f"metadata {sorted(X_rec.metadata)}",
        flush=True,
    )
    cv = StratifiedKFold(args.folds, shuffle=True, random_state=args.seed)
    results = {}
    for method, (est, grid) in _methods(frame, args).items():
        start = time.perf_counter()
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            res = contact_learning_curve(
                est,
                X_rec if method == "Recommended" else X,
                y,
                train_sizes=sizes,
                n_resamples=args.resamples,
                cv=cv,
                param_grid=grid,
                inner_cv=3,
                random_state=args.seed,
                progress=False,
            )
        results[method] = (res, time.perf_counter() - start)
        print(f"  {method}: {results[method][1]:.0f} s", flush=True)
    rng = np.random.default_rng(args.seed)
    idx = rng.choice(len(X), size=sizes[-1], replace=False)
    start = time.perf_counter()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        rec = _recommended(args).fit(X_rec[idx], y[idx])
    fit_time = time.perf_counter() - start
    _table(name, results, sizes, fit_time, rec)
    return results


def _table(name, results, sizes, fit_time, rec):
    names = list(results)
    print("  accuracy (%), mean ± s.e. over test samples; paired difference to SVM summary")
    print("  size  " + "".join(n.rjust(16) for n in names) + "  Rec - SVM      Rec - Bhat")
    ref = results["SVM summary"][0].per_sample_accuracy
    bhat = results["Bhat"][0].per_sample_accuracy
    rec_acc = results["Recommended"][0].per_sample_accuracy
    for s_idx, size in enumerate(sizes):
        row = f"  {size:<6d}"
        for n in names:
            res = results[n][0]
            row += (
                f"{100 * res.mean_accuracy[s_idx]:9.1f} ± {100 * res.stderr_accuracy[s_idx]:3.1f}"
            )
        for other in (ref, bhat):
            d = (rec_acc[s_idx] - other[s_idx])[np.isfinite(rec_acc[s_idx])]
            row += f"  {100 * d.mean():+5.1f} ± {100 * d.std(ddof=1) / np.sqrt(d.size):3.1f}"
        print(row)
    print("  time (s)" + "".join(f"{results[n][1]:16.0f}" for n in names))
    votes = ", ".join(f"{p['representation']} ({p['frame']})" for p in rec.vote_params_)
    print(
        f"  one Recommended fit on {sizes[-1]} sets: {fit_time:.1f} s; voting: {votes} "
        f"(frames {rec.frames_}); the rule's single choice {rec.best_params_}"
    )


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="small smoke run")
    parser.add_argument("--datasets", nargs="+", default=["grasping", "lifting", "stacking"])
    parser.add_argument("--n-samples", type=int, default=None, help="default: 1.5 x largest size")
    parser.add_argument("--sizes", type=int, nargs="+", default=[30, 100, 300])
    parser.add_argument("--folds", type=int, default=5)
    parser.add_argument("--resamples", type=int, default=25)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument(
        "--n-repeats",
        type=lambda v: v if v == "auto" else int(v),
        default="auto",
        help="ContactClassifierCV's n_repeats (an ablation: 1 is one pass of the inner folds)",
    )
    parser.add_argument(
        "--no-ensemble",
        action="store_true",
        help="ContactClassifierCV(ensemble=False): the single choice, without the soft vote",
    )
    args = parser.parse_args()
    if args.quick:
        args.sizes, args.folds, args.resamples = [30, 100], 3, 1
    if args.n_samples is None:
        args.n_samples = int(np.ceil(max(args.sizes) * args.folds / (args.folds - 1)))
    # One BLAS thread: small Gram matrices on a shared machine.
    with threadpool_limits(limits=1):
        for name in args.datasets:
            _run(name, args)


if __name__ == "__main__":
    main()
