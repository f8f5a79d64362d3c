"""How hard is each built-in dataset? Trivial rules against the kernel pipeline.

For every default dataset this prints the cross-validated accuracy of the majority class, of
a classifier that sees only the number of contacts per sample, and of the paper's pipeline
(interaction frame -> Bhattacharyya kernel -> kernel logistic regression, sigma_p / sigma_n
chosen by an inner grid search), all on the same stratified folds. A dataset whose labels a
trivial rule predicts as well as the kernel would be a poor benchmark.

Run: ``python benchmarks/bench_dataset_difficulty.py`` (add ``--quick`` for fewer grasps).
"""

import argparse
import time

from sklearn.dummy import DummyClassifier
from sklearn.model_selection import GridSearchCV, StratifiedKFold, cross_val_score
from sklearn.pipeline import make_pipeline
from sklearn.tree import DecisionTreeClassifier

from skcontact import BhattacharyyaKernel, ContactFrameAligner, KernelLogisticRegression
from skcontact.datasets import make_grasping, make_lifting, make_stacking

GRID = {
    "bhattacharyyakernel__sigma_p": [0.005, 0.01, 0.025, 0.05],
    "bhattacharyyakernel__sigma_n": [0.05, 0.1, 0.25, 0.5],
}


def evaluate(name, X, y, folds, seed):
    cv = StratifiedKFold(folds, shuffle=True, random_state=seed)
    counts = X.counts.reshape(-1, 1).astype(float)
    majority = cross_val_score(DummyClassifier(), counts, y, cv=cv).mean()
    count_only = cross_val_score(
        DecisionTreeClassifier(max_depth=3, random_state=seed), counts, y, cv=cv
    ).mean()
    kernel = GridSearchCV(
        make_pipeline(BhattacharyyaKernel(), KernelLogisticRegression(C=10.0)),
        GRID,
        cv=StratifiedKFold(5, shuffle=True, random_state=seed),
    )
    start = time.perf_counter()
    bhat = cross_val_score(kernel, X, y, cv=cv).mean()
    seconds = time.perf_counter() - start
    print(
        f"{name:<28} {len(y):>5} {100 * y.mean():>7.1f} {100 * majority:>9.1f} "
        f"{100 * count_only:>11.1f} {100 * bhat:>13.1f} {seconds:>8.1f}",
        flush=True,
    )


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true")
    args = parser.parse_args()
    seed = 0
    print(
        f"{'dataset':<28} {'n':>5} {'% pos':>7} {'majority':>9} {'count-only':>11} "
        f"{'Bhat kernel':>13} {'time s':>8}"
    )
    print("-" * 86)
    n_grasps = 500 if args.quick else 2000
    g = make_grasping(n_samples=n_grasps, random_state=seed)
    evaluate(f"make_grasping ({n_grasps})", g.contacts, g.target, 5, seed)
    s = make_stacking(n_samples=60, random_state=seed)
    evaluate(
        "make_stacking (60)", ContactFrameAligner().fit_transform(s.contacts), s.target, 10, seed
    )
    s4 = make_stacking(n_samples=240, random_state=seed)
    evaluate(
        "make_stacking (240)", ContactFrameAligner().fit_transform(s4.contacts), s4.target, 10, seed
    )
    lift = make_lifting(n_samples=60, random_state=seed)
    obj = ContactFrameAligner(origin="metadata", origin_key="object_origin", axis="metadata")
    evaluate("make_lifting (60, object)", obj.fit_transform(lift.contacts), lift.target, 10, seed)


if __name__ == "__main__":
    main()
