"""Beyond the paper: composed kernels on blind grasps, learned vs grid-searched ARD on stacking.

Part 1 (``make_grasping``, palm-frame contacts, d = 6): the paper's resampled learning-curve
protocol (:func:`skcontact.model_selection.contact_learning_curve`, nested grid search per
drawn training set) at 30, 100 and 300 training grasps, comparing

* ``Bhat``: the Bhattacharyya kernel alone (ISO grid) with kernel logistic regression;
* ``Bhat x Count``: the Bhattacharyya kernel times ``ContactCountKernel`` (ISO grid x gamma);
* ``Bhat x Moments``: the Bhattacharyya kernel times ``ContactMomentsKernel`` (an RBF on the
  standardised count, mean and covariance of each set; ISO grid x gamma);
* ``SVM summary``: the simple baseline -- an RBF SVM on summary features of each set
  (contact count, mean, upper triangle of the covariance; standardised), grid over C, gamma.

Part 2 (``make_stacking``, contacts in the gravity-aligned interaction frame): the ARD
structure with its hyperparameters grid-searched (the paper's 2**6 = 64 settings) versus
learned by maximising the Laplace log-marginal likelihood
(:class:`skcontact.gaussian_process.LearnedKernelLogisticRegression`), with the ISO grid as a
reference: accuracy and wall time of the whole protocol.

Timings are wall-clock on a shared, loaded machine; the protocol is identical for all methods
of one part (same folds, same drawn training sets).

Run::

    python benchmarks/bench_beyond.py            # the numbers quoted in the report
    python benchmarks/bench_beyond.py --quick    # a smoke run in about a minute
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


def grasping(args):
    sizes = [30, 100] if args.quick else [30, 100, 300]
    n = 400 if args.quick else args.n_grasps
    data = make_grasping(n, random_state=args.seed)
    X, y = data.contacts, data.target
    print(
        f"make_grasping(n_samples={n}, random_state={args.seed}): {np.mean(y):.1%} successes, "
        f"contacts per grasp {np.median(X.counts):g} (median)"
    )
    sp, sn = [0.01, 0.025, 0.05], [0.25, 0.5, 1.0]
    Cs = [1.0, 10.0, 100.0, 1000.0]
    gammas = [0.5, 2.0, 8.0]
    klr = KernelLogisticRegression(kernel="precomputed")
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
                "productkernel__k1__sigma_p": sp,
                "productkernel__k1__sigma_n": sn,
                "productkernel__k2__gamma": gammas,
                "kernellogisticregression__C": Cs,
            },
        ),
        "Bhat x Moments": (
            make_pipeline(ProductKernel(BhattacharyyaKernel(), ContactMomentsKernel()), klr),
            {
                "productkernel__k1__sigma_p": sp,
                "productkernel__k1__sigma_n": sn,
                "productkernel__k2__gamma": [0.1, 0.3, 1.0],
                "kernellogisticregression__C": Cs,
            },
        ),
        "SVM summary": (
            make_pipeline(SummaryFeatures(), StandardScaler(), SVC()),
            {
                "svc__C": [0.3, 1.0, 3.0, 10.0, 30.0, 100.0],
                "svc__gamma": [0.003, 0.01, 0.03, 0.1, 0.3],
            },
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
        ("Bhat", "kernellogisticregression__C"),
        ("Bhat x Count", "productkernel__k2__gamma"),
        ("Bhat x Count", "kernellogisticregression__C"),
        ("Bhat x Moments", "productkernel__k2__gamma"),
        ("Bhat x Moments", "kernellogisticregression__C"),
        ("SVM summary", "svc__C"),
        ("SVM summary", "svc__gamma"),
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
    parser.add_argument("--resamples", type=int, default=5)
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
