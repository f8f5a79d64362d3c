"""Benchmark of the Bhattacharyya kernel engine against NumPy implementations.

For random contact sets (d = 6, 3..30 contacts each) it times, per unique pair
(``N (N + 1) / 2`` pairs of a symmetric Gram matrix, diagonal included):

* the compiled engine (``skcontact.kernels.bhattacharyya_kernel``), 1 and 2 threads;
* a naive per-pair NumPy loop, as users write it: the paper's ``C exp(-M/4)`` with
  ``np.linalg.inv``/``det`` for every pair (timed on a random subsample of pairs and
  extrapolated);
* a vectorised NumPy reference: per row, one batched Cholesky of all ``(Sigma_i + Sigma_j)/2``;

and checks that all agree. It prints the paper's Matlab timings (64 and 128 samples) beside
the engine's end-to-end times, the peak memory of a Gram computation relative to its output,
and the cost of a 36-setting x 5-fold ``GridSearchCV`` on N = 1000 relative to computing the
36 full Gram matrices once. The search is timed with a classifier whose fit, predict and
score cost next to nothing (the class of highest mean similarity, plain accuracy), so that
the ratio shows what the kernel (cached Gram matrices, sliced per fold) and GridSearchCV's
own bookkeeping add; ``SVC(kernel="precomputed")`` shows a real classifier's share. The
Gram matrices, the kernel calls and the cached search are timed as the best of three runs
(each search starts from an empty cache); the first search in a process can take longer on
a virtual machine, whose first touch of memory it has not used before is slow. A second
reference line computes the 36 Gram matrices and keeps them all, as the cache does: holding
288 MB of new memory costs time of its own (page faults), which the search pays too.

Usage::

    python benchmarks/bench_bhattacharyya.py          # full run (a few minutes)
    python benchmarks/bench_bhattacharyya.py --quick  # smaller sizes

Wall-clock numbers depend on the machine's load; ``cpu`` columns give the process CPU time
of single-threaded runs, which is less sensitive to other processes.
"""

from __future__ import annotations

import argparse
import time
import tracemalloc

import numpy as np

from skcontact import ContactSets
from skcontact.kernels import (
    BhattacharyyaKernel,
    bhattacharyya_kernel,
    build_sigma0,
    clear_cache,
    iso_grid,
    set_moments,
)

PAPER_MATLAB_SECONDS = {64: 0.187, 128: 0.693}
SIGMA_P, SIGMA_N, REG = 0.01, 0.1, 1e-6


def make_sets(n, d=6, seed=0):
    rng = np.random.default_rng(seed)
    sets = []
    for _ in range(n):
        k = int(rng.integers(3, 31))
        pos = rng.normal(scale=0.03, size=(k, 3)) + rng.normal(scale=0.02, size=3)
        nor = rng.normal(size=(k, d - 3))
        nor /= np.linalg.norm(nor, axis=1, keepdims=True)
        sets.append(np.c_[pos, nor])
    return ContactSets.from_list(sets)


def gaussians(X):
    mu, C, _ = set_moments(X)
    var = build_sigma0(X.n_features, SIGMA_P, SIGMA_N) + REG
    return mu, C + np.diag(var)


def naive_pair(mu_i, S_i, mu_j, S_j):
    """What a user writes: the paper's closed form with explicit inverses per pair."""
    d = mu_i.size
    Si_inv = np.linalg.inv(S_i)
    Sj_inv = np.linalg.inv(S_j)
    S_hat = np.linalg.inv(Si_inv + Sj_inv)
    mu_hat = Si_inv @ mu_i + Sj_inv @ mu_j
    C = (
        2.0 ** (d / 2)
        * np.sqrt(np.linalg.det(S_hat))
        * np.linalg.det(S_i) ** -0.25
        * np.linalg.det(S_j) ** -0.25
    )
    M = mu_i @ Si_inv @ mu_i + mu_j @ Sj_inv @ mu_j - mu_hat @ S_hat @ mu_hat
    return C * np.exp(-M / 4)


def numpy_rows(mu, S, rows):
    """Vectorised NumPy reference: rows of the Gram matrix via batched Cholesky."""
    L = np.linalg.cholesky(S)
    logdet = 2.0 * np.log(np.diagonal(L, axis1=1, axis2=2)).sum(axis=1)
    out = np.empty((len(rows), len(mu)))
    for a, i in enumerate(rows):
        P = 0.5 * (S[i] + S)
        Lp = np.linalg.cholesky(P)
        dm = (mu[i] - mu)[:, :, None]
        z = np.linalg.solve(Lp, dm)[:, :, 0]
        ld = 2.0 * np.log(np.diagonal(Lp, axis1=1, axis2=2)).sum(axis=1)
        out[a] = np.exp(-0.125 * (z * z).sum(axis=1) - 0.5 * (ld - 0.5 * (logdet[i] + logdet)))
    return out


def best_time(func, repeat):
    wall, cpu = np.inf, np.inf
    for _ in range(repeat):
        w0, c0 = time.perf_counter(), time.process_time()
        func()
        wall = min(wall, time.perf_counter() - w0)
        cpu = min(cpu, time.process_time() - c0)
    return wall, cpu


def bench_sizes(sizes, rng):
    print("\n== Gram matrix, d = 6, 3..30 contacts per set (ns per unique pair) ==")
    header = (
        f"{'N':>5} {'engine 1t':>10} {'(cpu)':>8} {'engine 2t':>10} {'naive loop':>11} "
        f"{'numpy vec':>10} {'naive/eng':>10} {'vec/eng':>8} {'max|diff|':>10}"
    )
    print(header)
    for n in sizes:
        X = make_sets(n, seed=n)
        pairs = n * (n + 1) / 2
        bhattacharyya_kernel(X, sigma_p=SIGMA_P, sigma_n=SIGMA_N)  # compile / warm up
        repeat = 5 if n <= 500 else 3
        w1, c1 = best_time(
            lambda X=X: bhattacharyya_kernel(X, sigma_p=SIGMA_P, sigma_n=SIGMA_N, n_jobs=1),
            repeat,
        )
        w2, _ = best_time(
            lambda X=X: bhattacharyya_kernel(X, sigma_p=SIGMA_P, sigma_n=SIGMA_N, n_jobs=2),
            repeat,
        )
        K = bhattacharyya_kernel(X, sigma_p=SIGMA_P, sigma_n=SIGMA_N)
        mu, S = gaussians(X)
        # Naive per-pair loop on a subsample of pairs, extrapolated.
        m = int(min(pairs, 1500))
        ii = rng.integers(0, n, size=m)
        jj = rng.integers(0, n, size=m)
        t0 = time.perf_counter()
        vals = [naive_pair(mu[i], S[i], mu[j], S[j]) for i, j in zip(ii, jj)]
        naive = (time.perf_counter() - t0) / m
        diff = np.abs(np.array(vals) - K[ii, jj]).max()
        # Vectorised reference on a subsample of rows (half the row's pairs are unique).
        rows = rng.choice(n, size=min(n, 40), replace=False)
        t0 = time.perf_counter()
        R = numpy_rows(mu, S, rows)
        vec = (time.perf_counter() - t0) / (len(rows) * n)
        diff = max(diff, np.abs(R - K[rows]).max())
        eng = w1 / pairs
        print(
            f"{n:>5} {eng * 1e9:>10.1f} {c1 / pairs * 1e9:>8.1f} {w2 / pairs * 1e9:>10.1f} "
            f"{naive * 1e9:>11.0f} {vec * 1e9:>10.0f} {naive / eng:>10.0f} {vec / eng:>8.1f} "
            f"{diff:>10.1e}"
        )


def bench_paper(rng):
    print("\n== End to end (moments + kernel), averaged over the 36 ISO settings ==")
    grid = iso_grid()
    settings = [(p, q) for p in grid["sigma_p"] for q in grid["sigma_n"]]
    print(f"{'N':>5} {'skcontact [s]':>14} {'paper Matlab [s]':>17} {'speed-up':>9}")
    for n, matlab in PAPER_MATLAB_SECONDS.items():
        X = make_sets(n, seed=7 * n).to_list()
        bhattacharyya_kernel(X)
        t0 = time.perf_counter()
        for p, q in settings:
            bhattacharyya_kernel(X, sigma_p=p, sigma_n=q)
        t = (time.perf_counter() - t0) / len(settings)
        print(f"{n:>5} {t:>14.5f} {matlab:>17.3f} {matlab / t:>9.0f}")


def bench_memory(n):
    print(f"\n== Peak memory of one Gram computation, N = {n} ==")
    X = make_sets(n, seed=1)
    bhattacharyya_kernel(X)
    tracemalloc.start()
    K = bhattacharyya_kernel(X, sigma_p=SIGMA_P, sigma_n=SIGMA_N)
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    print(
        f"output {K.nbytes / 2**20:.1f} MiB, peak {peak / 2**20:.1f} MiB, ratio {peak / K.nbytes:.3f}"
    )


def bench_grid_search(n, n_jobs=1, repeat=3):
    from sklearn.base import BaseEstimator, ClassifierMixin
    from sklearn.model_selection import GridSearchCV, KFold
    from sklearn.pipeline import make_pipeline
    from sklearn.svm import SVC

    class MeanSim(ClassifierMixin, BaseEstimator):
        """Predicts the class of highest mean similarity (a classifier that costs ~nothing)."""

        def fit(self, K, y):
            self.classes_, codes = np.unique(y, return_inverse=True)
            weights = np.zeros((len(y), len(self.classes_)))
            weights[np.arange(len(y)), codes] = 1.0
            self.weights_ = weights / weights.sum(axis=0)
            return self

        def predict(self, K):
            return self.classes_[(K @ self.weights_).argmax(axis=1)]

        def score(self, K, y):
            # Plain accuracy, without the target-type checks of sklearn.metrics.accuracy_score.
            return float(np.mean(self.predict(K) == y))

    print(f"\n== GridSearchCV, 36 ISO settings x 5 folds, N = {n} ==")
    X = make_sets(n, seed=3)
    rng = np.random.default_rng(0)
    y = rng.integers(0, 2, size=n)
    grid = iso_grid(prefix="bhattacharyyakernel__")
    settings = [
        (p, q)
        for p in grid["bhattacharyyakernel__sigma_p"]
        for q in grid["bhattacharyyakernel__sigma_n"]
    ]
    bhattacharyya_kernel(X[:10])

    def all_grams(keep=False):
        kept = []
        t0 = time.perf_counter()
        for p, q in settings:
            K = bhattacharyya_kernel(X, sigma_p=p, sigma_n=q, n_jobs=n_jobs)
            if keep:
                kept.append(K)
        return time.perf_counter() - t0

    t_gram = min(all_grams() for _ in range(repeat))
    print(f"36 full Gram matrices once:           {t_gram:8.2f} s")
    t_kept = min(all_grams(keep=True) for _ in range(repeat))
    print(
        f"  the same, all 36 kept (as the cache keeps them): {t_kept:5.2f} s"
        "  (fresh memory for 288 MB; not the target's reference)"
    )
    cv = KFold(5, shuffle=True, random_state=0)
    folds = list(cv.split(np.zeros(n)))

    def kernel_calls():
        clear_cache()
        t0 = time.perf_counter()
        for p, q in settings:
            kern = BhattacharyyaKernel(sigma_p=p, sigma_n=q, n_jobs=n_jobs)
            for train, test in folds:
                kern.fit_transform(X[train])
                kern.transform(X[test])
        return time.perf_counter() - t0

    t = min(kernel_calls() for _ in range(repeat))
    label = "kernel calls of the search alone"
    print(f"{label:<54} {t:8.2f} s  ({t / t_gram:5.2f} x the Gram matrices)")

    def search(est, cache):
        clear_cache()
        pipe = make_pipeline(BhattacharyyaKernel(cache=cache, n_jobs=n_jobs), est)
        t0 = time.perf_counter()
        GridSearchCV(pipe, grid, cv=cv).fit(X, y)
        return time.perf_counter() - t0

    for name, est, cache, runs in (
        ("kernel-mean classifier", MeanSim(), True, repeat),
        ("kernel-mean classifier", MeanSim(), False, 1),
        ("SVC(precomputed)", SVC(kernel="precomputed"), True, 1),
    ):
        t = min(search(est, cache) for _ in range(runs))
        label = f"GridSearchCV, {name}, cache={cache}"
        print(f"{label:<54} {t:8.2f} s  ({t / t_gram:5.2f} x the Gram matrices)")


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="smaller sizes, fewer repeats")
    args = parser.parse_args(argv)
    rng = np.random.default_rng(0)
    sizes = [64, 128, 500] if args.quick else [64, 128, 500, 2000]
    bench_sizes(sizes, rng)
    bench_paper(rng)
    bench_memory(500 if args.quick else 2000)
    bench_grid_search(300 if args.quick else 1000)


if __name__ == "__main__":
    main()
