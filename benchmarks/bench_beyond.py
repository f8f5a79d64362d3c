"""Beyond the paper: composed kernels on blind grasps, learned vs grid-searched ARD on stacking.

Part 1 (``make_grasping``, 1000 grasps, palm-frame contacts, d = 6): the paper's resampled
learning-curve protocol (:func:`skcontact.model_selection.contact_learning_curve`: 5-fold outer
CV, 25 training sets drawn with replacement per fold and size, a 3-fold inner grid search on
every drawn set) at 30, 100 and 300 training grasps, comparing

* ``Bhat``: the Bhattacharyya kernel alone with kernel logistic regression; grid sigma_p in
  {1, 2.5, 5, 10} cm x sigma_n in {0.1, 0.25, 0.5, 1} x C in {10, 100, 1000} (48 settings);
* ``Bhat x Count``: the Bhattacharyya kernel times ``ContactCountKernel`` (an RBF on
  log(1 + n)); sigma_p in {2.5, 10} cm x sigma_n in {0.1, 0.5} x gamma in {0.5, 2, 8} x C
  (36 settings);
* ``Bhat x Moments``: the Bhattacharyya kernel times ``ContactMomentsKernel`` (an RBF on the
  standardised count, mean and covariance of each set, gamma per feature); sigma_p in
  {2.5, 10} cm x sigma_n in {0.1, 0.5} x gamma in {0.3, 1, 3} x C (36 settings);
* ``SVM summary``: the simple baseline -- an RBF SVM on summary features of each set
  (contact count, mean, upper triangle of the covariance; standardised), C in {0.3, ..., 100}
  x gamma in {0.003, ..., 0.3} (30 settings);
* ``SVM wide grid``: the same baseline with a wider, denser grid, C in {0.1, ..., 1000} x
  gamma in {0.001, ..., 1} (63 settings), to check that the baseline is not grid-limited.

All sigma values are points of the paper's grid (Section 3.1.2). The products use a 2 x 2
sigma subset so that their searches stay about as large as the baseline's: on 30-300 drawn
grasps a 3-fold search over more settings mostly adds selection noise. Paired differences to
``SVM summary`` are over the same test grasps and the same drawn training sets; their
standard errors are over test grasps only and do not include the variability of the outer
split and of the draws, which is of the same order (rerunning with other seeds moves the
differences by up to about 1-2 points at 5 resamples).

Part 2 (``make_stacking``, contacts in the gravity-aligned interaction frame): the ARD
structure with its hyperparameters grid-searched (the paper's 2**6 = 64 settings) versus
learned by maximising the Laplace log-marginal likelihood
(:class:`skcontact.gaussian_process.LearnedKernelLogisticRegression`), with the ISO grid as a
reference: accuracy and wall time of the whole protocol.

Timings are wall-clock on a shared, loaded machine; the protocol is identical for all methods
of one part (same folds, same drawn training sets, same inner folds).

Run::

    python benchmarks/bench_beyond.py --part grasping   # part 1, about 15 minutes
    python benchmarks/bench_beyond.py --part stacking   # part 2 (5 resamples)
    python benchmarks/bench_beyond.py --quick           # a smoke run of both parts
"""

import argparse
import time
import warnings

import numpy as np
from sklearn.base import BaseEstimator, TransformerMixin
from sklearn.model_selection import StratifiedKFold
from sklearn.pipeline import make_pipeline
from sklearn.preprocessing import StandardScaler
from sklearn.svm import SVC
from threadpoolctl import threadpool_limits

from skcontact.datasets import make_grasping, make_stacking
from skcontact.frames import ContactFrameAligner
from skcontact.gaussian_process import BhattacharyyaGPKernel, LearnedKernelLogisticRegression
from skcontact.kernels import BhattacharyyaKernel, ard_grid
from skcontact.kernels._compose import ProductKernel
from skcontact.kernels._count import ContactCountKernel, ContactMomentsKernel
from skcontact.linear_model import KernelLogisticRegression
from skcontact.model_selection import contact_learning_curve
from skcontact.utils import check_contact_sets


class SummaryFeatures(TransformerMixin, BaseEstimator):
    """Contact count, mean and covariance upper triangle of every set (zeros when empty)."""

    def fit(self, X, y=None):
        return self

    def transform(self, X):
        X = check_contact_sets(X)
        d = X.n_features
        iu = np.triu_indices(d)
        out = np.zeros((len(X), 1 + d + len(iu[0])))
        for i, x in enumerate(X):
            out[i, 0] = len(x)
            if len(x):
                mu = x.mean(axis=0)
                out[i, 1 : 1 + d] = mu
                out[i, 1 + d :] = ((x - mu).T @ (x - mu) / len(x))[iu]
        return out


def _curve(estimator, X, y, grid, sizes, args, cv):
    start = time.perf_counter()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = contact_learning_curve(
            estimator,
            X,
            y,
            train_sizes=sizes,
            n_resamples=args.resamples,
            cv=cv,
            param_grid=grid,
            inner_cv=args.inner_cv,
            n_jobs=args.n_jobs,
            random_state=args.seed,
            progress=False,
        )
    return res, time.perf_counter() - start


def _table(title, results, sizes):
    names = list(results)
    width = max(14, *(len(n) + 2 for n in names))
    print(f"\n{title}")
    print("size".ljust(8) + "".join(n.rjust(width) for n in names))
    for s_idx, size in enumerate(sizes):
        row = f"{size:<8d}"
        for name in names:
            res = results[name][0]
            row += f"{100 * res.mean_accuracy[s_idx]:8.1f} ± {100 * res.stderr_accuracy[s_idx]:3.1f}".rjust(
                width
            )
        print(row)
    print("time (s)" + "".join(f"{results[n][1]:.0f}".rjust(width) for n in names))


def _selected(res, key):
    values = [r["params"].get(key) for r in res.selected_params if r.get("params")]
    values = [v for v in values if v is not None]
    if not values:
        return ""
    uniq, counts = np.unique(np.round(np.asarray(values, dtype=float), 6), return_counts=True)
    return ", ".join(f"{u:g}:{c}" for u, c in zip(uniq, counts))


def _with_resamples(args, default):
    """``args`` with ``resamples`` set to ``default`` unless given on the command line."""
    return argparse.Namespace(**{**vars(args), "resamples": args.resamples or default})


def grasping(args):
    args = _with_resamples(args, 25)
    sizes = [30, 100] if args.quick else [30, 100, 300]
    n = 400 if args.quick else args.n_grasps
    data = make_grasping(n, random_state=args.seed)
    X, y = data.contacts, data.target
    print(
        f"make_grasping(n_samples={n}, random_state={args.seed}): {np.mean(y):.1%} successes, "
        f"contacts per grasp {np.median(X.counts):g} (median)"
    )
    # Bhattacharyya sigmas: values of the paper's grid (Section 3.1.2: sigma_p 0.5-15 cm,
    # sigma_n 0.05-1.5). The plain kernel gets a 4 x 4 subset; in the products, where the
    # second factor adds its own gamma, a 2 x 2 subset spanning the same range keeps the
    # inner search about as large as the baseline's (36 vs 30 settings): every extra setting
    # is another chance for a 3-fold search on 30-300 drawn grasps to overfit its folds.
    sp, sn = [0.01, 0.025, 0.05, 0.1], [0.1, 0.25, 0.5, 1.0]
    sp2, sn2 = [0.025, 0.1], [0.1, 0.5]
    Cs = [10.0, 100.0, 1000.0]
    klr = KernelLogisticRegression(kernel="precomputed")
    svm_grid = {
        "svc__C": [0.3, 1.0, 3.0, 10.0, 30.0, 100.0],
        "svc__gamma": [0.003, 0.01, 0.03, 0.1, 0.3],
    }
    svm_wide_grid = {
        "svc__C": [0.1, 0.3, 1.0, 3.0, 10.0, 30.0, 100.0, 300.0, 1000.0],
        "svc__gamma": [0.001, 0.003, 0.01, 0.03, 0.1, 0.3, 1.0],
    }
    methods = {
        "Bhat": (
            make_pipeline(BhattacharyyaKernel(), klr),
            {
                "bhattacharyyakernel__sigma_p": sp,
                "bhattacharyyakernel__sigma_n": sn,
                "kernellogisticregression__C": Cs,
            },
        ),
        "Bhat x Count": (
            make_pipeline(ProductKernel(BhattacharyyaKernel(), ContactCountKernel()), klr),
            {
                "productkernel__k1__sigma_p": sp2,
                "productkernel__k1__sigma_n": sn2,
                "productkernel__k2__gamma": [0.5, 2.0, 8.0],
                "kernellogisticregression__C": Cs,
            },
        ),
        "Bhat x Moments": (
            make_pipeline(ProductKernel(BhattacharyyaKernel(), ContactMomentsKernel()), klr),
            {
                "productkernel__k1__sigma_p": sp2,
                "productkernel__k1__sigma_n": sn2,
                "productkernel__k2__gamma": [0.3, 1.0, 3.0],
                "kernellogisticregression__C": Cs,
            },
        ),
        "SVM summary": (make_pipeline(SummaryFeatures(), StandardScaler(), SVC()), svm_grid),
        "SVM wide grid": (
            make_pipeline(SummaryFeatures(), StandardScaler(), SVC()),
            svm_wide_grid,
        ),
    }
    cv = StratifiedKFold(args.folds, shuffle=True, random_state=args.seed)
    results = {}
    for name, (est, grid) in methods.items():
        results[name] = _curve(est, X, y, grid, sizes, args, cv)
        print(f"  {name}: done in {results[name][1]:.0f} s", flush=True)
    _table(
        f"Grasping accuracy (%), mean ± s.e. over test grasps ({args.folds}-fold outer CV, "
        f"{args.resamples} resamples, inner {args.inner_cv}-fold grid search)",
        results,
        sizes,
    )
    for name, key in [
        ("Bhat", "bhattacharyyakernel__sigma_p"),
        ("Bhat", "bhattacharyyakernel__sigma_n"),
        ("Bhat", "kernellogisticregression__C"),
        ("Bhat x Count", "productkernel__k1__sigma_p"),
        ("Bhat x Count", "productkernel__k1__sigma_n"),
        ("Bhat x Count", "productkernel__k2__gamma"),
        ("Bhat x Count", "kernellogisticregression__C"),
        ("Bhat x Moments", "productkernel__k1__sigma_p"),
        ("Bhat x Moments", "productkernel__k1__sigma_n"),
        ("Bhat x Moments", "productkernel__k2__gamma"),
        ("Bhat x Moments", "kernellogisticregression__C"),
        ("SVM summary", "svc__C"),
        ("SVM summary", "svc__gamma"),
        ("SVM wide grid", "svc__C"),
        ("SVM wide grid", "svc__gamma"),
    ]:
        print(
            f"  selected {key.split('__')[-1]} ({name}), value:count: "
            f"{_selected(results[name][0], key)}"
        )
    _paired(results, "SVM summary", sizes)
    return results


def _paired(results, reference, sizes):
    """Paired differences to ``reference`` over the same test samples and training draws."""
    ref = results[reference][0].per_sample_accuracy
    print(f"  paired difference to {reference} (percentage points, mean ± s.e. over test samples):")
    for name, (res, _) in results.items():
        if name == reference:
            continue
        diff = res.per_sample_accuracy - ref
        parts = []
        for s_idx, size in enumerate(sizes):
            dd = diff[s_idx][np.isfinite(diff[s_idx])]
            se = dd.std(ddof=1) / np.sqrt(dd.size)
            parts.append(f"{size}: {100 * dd.mean():+.1f} ± {100 * se:.1f}")
        print(f"    {name}: " + ", ".join(parts))


def stacking(args):
    args = _with_resamples(args, 5)
    sizes = [10, 30] if args.quick else [10, 30, 90]
    data = make_stacking(n_samples=args.n_scenes, random_state=args.seed)
    aligner = ContactFrameAligner(frame="axis", origin="metadata", axis="metadata")
    X, y = aligner.fit_transform(data.contacts), data.target
    print(
        f"\nmake_stacking(n_samples={args.n_scenes}, random_state={args.seed}): "
        f"{np.mean(y):.1%} stable, contacts per scene {np.median(X.counts):g} (median)"
    )
    klr = KernelLogisticRegression(C=10.0, kernel="precomputed")
    iso = {
        "bhattacharyyakernel__sigma_p": [0.0, 0.005, 0.01, 0.025, 0.05, 0.10],
        "bhattacharyyakernel__sigma_n": [0.0, 0.05, 0.1, 0.25, 0.5, 1.0],
    }
    ard = {"bhattacharyyakernel__sigma0": ard_grid((0.0, 0.10), (0.0, 1.0))}
    start = np.array([0.03, 0.03, 0.03, 0.3, 0.3, 0.3])
    methods = {
        "ISO grid (36)": (make_pipeline(BhattacharyyaKernel(), klr), iso),
        "ARD grid (64)": (make_pipeline(BhattacharyyaKernel(), klr), ard),
        "ARD learned": (
            LearnedKernelLogisticRegression(BhattacharyyaGPKernel(sigma0=start), C=10.0),
            None,
        ),
        "ARD learned, C=10": (
            LearnedKernelLogisticRegression(
                BhattacharyyaGPKernel(sigma0=start), C=10.0, learn_C=False
            ),
            None,
        ),
    }
    cv = StratifiedKFold(args.folds, shuffle=True, random_state=args.seed)
    results = {}
    for name, (est, grid) in methods.items():
        results[name] = _curve(est, X, y, grid, sizes, args, cv)
        print(f"  {name}: done in {results[name][1]:.0f} s", flush=True)
    _table(
        f"Stacking accuracy (%), mean ± s.e. ({args.folds}-fold outer CV, {args.resamples} "
        "resamples; KLR C = 10 for the grids)",
        results,
        sizes,
    )
    _paired(results, "ARD grid (64)", sizes)
    return results


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="small smoke run")
    parser.add_argument("--part", choices=["all", "grasping", "stacking"], default="all")
    parser.add_argument("--n-grasps", type=int, default=1000)
    parser.add_argument("--n-scenes", type=int, default=120)
    parser.add_argument("--folds", type=int, default=5)
    parser.add_argument(
        "--resamples",
        type=int,
        default=None,
        help="training sets drawn per fold and size (default: 25 for grasping, 5 for stacking)",
    )
    parser.add_argument("--inner-cv", type=int, default=3)
    parser.add_argument("--n-jobs", type=int, default=1)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--blas-threads", type=int, default=1)
    args = parser.parse_args()
    if args.quick:
        args.resamples, args.folds = 2, 3
    # One BLAS thread: the Gram matrices are small and the machine is shared, where threaded
    # Cholesky factorisations oversubscribe the cores.
    with threadpool_limits(limits=args.blas_threads):
        if args.part in ("all", "grasping"):
            grasping(args)
        if args.part in ("all", "stacking"):
            stacking(args)


if __name__ == "__main__":
    main()
