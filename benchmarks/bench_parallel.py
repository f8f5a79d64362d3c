"""Parallel grid searches: GridSearchCV serial vs ``n_jobs=2``, and ContactGridSearchCV.

The grid is the paper's ISO grid (36 settings of ``sigma_p`` x ``sigma_n``,
``skcontact.experiments._common.iso_param_grid``) over
``make_pipeline(BhattacharyyaKernel(), KernelLogisticRegression())`` with ``StratifiedKFold(5)``
on ``make_grasping(n_samples=N, random_state=0)``. Every measurement runs in a FRESH Python
process (as a user's script does), which times

* ``first``: the first search of the process (numba's on-disk cache loaded, loky workers
  started and importing scikit-learn for ``GridSearchCV(n_jobs=2)``),
* ``repeat (cached)``: a second search in the same process, the kernel cache kept,
* ``repeat (cleared)``: a third search after ``skcontact.kernels.clear_cache()`` in the
  parent (loky workers keep their own caches), so it measures Gram computations and fits.

Goal (issue #22): with ``n_jobs=2`` the first search is at least as fast as serial
``GridSearchCV`` at N = 100 and >= 1.4x faster at N = 300; the repeated search >= 1.6x faster.
``ContactGridSearchCV`` meets it by computing each setting's Gram matrix once and fitting on
threads (no worker process); plain ``GridSearchCV(n_jobs=2)`` cannot meet it at small N, because
each loky worker imports scikit-learn (seconds) before its first fit.

All ``mean_test_score`` arrays are asserted equal. The datasets are simulated once and stored in
``--data-dir`` (simulation is slow and not what is measured).

Run::

    python benchmarks/bench_parallel.py [--sizes 100 300 1000] [--rounds 1]
"""

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time

import numpy as np

METHODS = {
    "GridSearchCV serial": ("sklearn", None),
    "GridSearchCV n_jobs=2 (loky)": ("sklearn", 2),
    "ContactGridSearchCV serial": ("contact", None),
    "ContactGridSearchCV n_jobs=2": ("contact", 2),
}
KEYS = ("first", "repeat_cached", "repeat_cleared")


def _data_path(data_dir, n):
    return os.path.join(data_dir, f"grasping_{n}")


def ensure_data(data_dir, n):
    """Simulate ``make_grasping(n_samples=n, random_state=0)`` once and store it."""
    path = _data_path(data_dir, n)
    if not os.path.exists(path + ".y.npy"):
        from skcontact.datasets import make_grasping

        start = time.perf_counter()
        X, y = make_grasping(n_samples=n, random_state=0, return_X_y=True)
        X.save(path + ".npz")
        np.save(path + ".y.npy", y)
        print(f"simulated N={n} in {time.perf_counter() - start:.0f} s -> {path}.*", flush=True)
    return path


def worker(path, kind, n_jobs):
    """One fresh process: three searches, their wall times and scores as JSON on stdout."""
    from sklearn.model_selection import GridSearchCV, StratifiedKFold
    from sklearn.pipeline import make_pipeline

    from skcontact import ContactSets
    from skcontact.experiments._common import iso_param_grid
    from skcontact.kernels import BhattacharyyaKernel, clear_cache
    from skcontact.linear_model import KernelLogisticRegression
    from skcontact.model_selection import ContactGridSearchCV

    X = ContactSets.load(path + ".npz")
    y = np.load(path + ".y.npy")
    search_cls = GridSearchCV if kind == "sklearn" else ContactGridSearchCV

    def search():
        pipe = make_pipeline(BhattacharyyaKernel(), KernelLogisticRegression())
        grid = iso_param_grid("bhattacharyyakernel")
        cv = StratifiedKFold(5)
        start = time.perf_counter()
        fitted = search_cls(pipe, grid, cv=cv, n_jobs=n_jobs).fit(X, y)
        return time.perf_counter() - start, fitted.cv_results_["mean_test_score"]

    first, scores = search()
    cached, scores_cached = search()
    clear_cache()
    cleared, scores_cleared = search()
    assert np.array_equal(scores, scores_cached) and np.array_equal(scores, scores_cleared)
    out = {"first": first, "repeat_cached": cached, "repeat_cleared": cleared}
    print(json.dumps({**out, "mean_test_score": scores.tolist()}))


def measure(path, kind, n_jobs):
    """Run :func:`worker` in a fresh interpreter and parse its JSON line."""
    cmd = [sys.executable, os.path.abspath(__file__), "--worker", path, kind, str(n_jobs)]
    done = subprocess.run(cmd, capture_output=True, text=True, check=False)
    if done.returncode != 0:
        raise RuntimeError(f"worker {kind} n_jobs={n_jobs} failed:\n{done.stderr}")
    return json.loads(done.stdout.strip().splitlines()[-1])


def main():
    """Measure every method at every size and print the table."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", type=int, nargs="+", default=[100, 300, 1000])
    parser.add_argument("--rounds", type=int, default=1, help="fresh processes per cell (min)")
    parser.add_argument(
        "--data-dir", default=os.path.join(tempfile.gettempdir(), "skcontact_bench_parallel")
    )
    parser.add_argument("--worker", nargs=3, metavar=("PATH", "KIND", "N_JOBS"))
    args = parser.parse_args()
    if args.worker:
        path, kind, n_jobs = args.worker
        worker(path, kind, None if n_jobs == "None" else int(n_jobs))
        return
    os.makedirs(args.data_dir, exist_ok=True)
    print(f"{os.cpu_count()} CPUs; each cell: min over {args.rounds} fresh process(es); seconds")
    for n in args.sizes:
        path = ensure_data(args.data_dir, n)
        times, scores = {}, {}
        for name, (kind, n_jobs) in METHODS.items():
            runs = [measure(path, kind, n_jobs) for _ in range(args.rounds)]
            times[name] = {k: min(r[k] for r in runs) for k in KEYS}
            scores[name] = np.asarray(runs[0]["mean_test_score"])
        reference = scores["GridSearchCV serial"]
        for name, s in scores.items():
            np.testing.assert_array_equal(s, reference, err_msg=name)
        base = times["GridSearchCV serial"]
        print(f"\nN = {n} (36 settings x 5 folds; all mean_test_score arrays equal)")
        header = f"{'method':30s}" + "".join(f"{k:>16s}{'speed-up':>10s}" for k in KEYS)
        print(header)
        for name, t in times.items():
            cells = "".join(f"{t[k]:16.2f}{base[k] / t[k]:9.2f}x" for k in KEYS)
            print(f"{name:30s}{cells}")
        serial, par = times["ContactGridSearchCV serial"], times["ContactGridSearchCV n_jobs=2"]
        ratios = "  ".join(f"{k} {serial[k] / par[k]:.2f}x" for k in KEYS)
        print(f"ContactGridSearchCV n_jobs=2 vs its serial: {ratios}")


if __name__ == "__main__":
    main()
