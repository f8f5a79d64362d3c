"""Benchmark of SpectralContactClustering's ``n_clusters="auto"`` heuristic.

Times the paper's setting (1500 clusterings with kappa drawn from 2..10) on

* 25 samples (the paper's clustering experiment: five interaction types, five samples each),
  against two naive references run in the same process:

  - ``naive``: per trial a general (non-symmetric) eigendecomposition of ``L = I - D^-1 K``
    with ``numpy.linalg.eig``, ``sklearn.cluster.KMeans(n_init=1)`` on the eigenvectors and
    the score as a Python double loop over all pairs;
  - ``sklearn``: ``sklearn.cluster.SpectralClustering(affinity="precomputed", n_init=1)``
    re-run per trial, scored with a vectorised NumPy expression;

* 2000 samples with planted clusters (target: under 30 s), against ``sklearn`` run on a
  few trials and extrapolated linearly to all trials (marked as such).

Run::

    /work/venv/bin/python benchmarks/bench_cluster.py

Timings are wall-clock seconds of one run; the first call of the fast path (numba
compilation or cache loading) is timed separately and excluded.
"""

import argparse
import time

import numpy as np
from sklearn.cluster import KMeans, SpectralClustering
from sklearn.metrics import adjusted_rand_score

from skcontact.cluster import SpectralContactClustering


def planted_affinity(sizes, seed, within=(0.55, 1.0), between=(0.0, 0.35)):
    rng = np.random.RandomState(seed)
    y = np.repeat(np.arange(len(sizes)), sizes)
    n = y.size
    same = y[:, None] == y[None, :]
    K = np.where(same, rng.uniform(*within, (n, n)), rng.uniform(*between, (n, n)))
    K = np.triu(K, 1)
    K = K + K.T
    np.fill_diagonal(K, 1.0)
    perm = rng.permutation(n)
    return K[np.ix_(perm, perm)], y[perm]


def naive_auto(K, n_trials, low, high, seed):
    """Per-trial general eigendecomposition + sklearn KMeans + Python double-loop score."""
    rng = np.random.RandomState(seed)
    n = K.shape[0]
    best = (-np.inf, None)
    for _ in range(n_trials):
        kappa = rng.randint(low, high + 1)
        L = np.eye(n) - K / K.sum(axis=1)[:, None]
        w, V = np.linalg.eig(L)
        E = V[:, np.argsort(w.real)[:kappa]].real
        labels = KMeans(kappa, n_init=1, random_state=rng.randint(2**31 - 1)).fit(E).labels_
        score = 0.0
        for i in range(n):
            for j in range(n):
                score += K[i, j] if labels[i] == labels[j] else 1.0 - K[i, j]
        if score > best[0]:
            best = (score, labels)
    return best


def sklearn_auto(K, n_trials, low, high, seed):
    """sklearn SpectralClustering re-run per trial, vectorised score."""
    rng = np.random.RandomState(seed)
    best = (-np.inf, None)
    for _ in range(n_trials):
        kappa = rng.randint(low, high + 1)
        model = SpectralClustering(
            kappa, affinity="precomputed", n_init=1, random_state=rng.randint(2**31 - 1)
        )
        labels = model.fit_predict(K)
        same = labels[:, None] == labels[None, :]
        score = float(np.where(same, K, 1.0 - K).sum())
        if score > best[0]:
            best = (score, labels)
    return best


def timed(func, *args):
    start = time.perf_counter()
    out = func(*args)
    return time.perf_counter() - start, out


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--trials", type=int, default=1500)
    parser.add_argument("--large-n", type=int, default=2000)
    parser.add_argument("--large-ref-trials", type=int, default=3)
    parser.add_argument("--n-jobs", type=int, default=None)
    args = parser.parse_args()
    low, high = 2, 10
    rows = []

    def fast(K):
        model = SpectralContactClustering(
            n_trials=args.trials, n_clusters_range=(low, high), random_state=0, n_jobs=args.n_jobs
        )
        model.fit(K)
        return model.score_, model.labels_

    # ---- warm-up (numba compilation / cache load), excluded from the table
    K_warm, _ = planted_affinity([3, 3], seed=1)
    t_warm, _ = timed(fast, K_warm)

    # ---- small case: the paper's 25 samples
    K, y = planted_affinity([5] * 5, seed=0)
    t_fast, (s_fast, l_fast) = timed(fast, K)
    t_naive, (s_naive, l_naive) = timed(naive_auto, K, args.trials, low, high, 0)
    t_skl, (s_skl, l_skl) = timed(sklearn_auto, K, args.trials, low, high, 0)
    for name, t, s, lab in [
        ("skcontact", t_fast, s_fast, l_fast),
        ("naive", t_naive, s_naive, l_naive),
        ("sklearn", t_skl, s_skl, l_skl),
    ]:
        rows.append(("n=25", name, t, t / t_fast, lab.max() + 1, adjusted_rand_score(y, lab), s))

    # ---- large case
    n_large = args.large_n
    sizes = np.full(6, n_large // 6)
    sizes[: n_large - sizes.sum()] += 1
    K, y = planted_affinity(sizes, seed=0)
    t_big, (s_big, l_big) = timed(fast, K)
    rows.append(
        (
            f"n={n_large}",
            "skcontact",
            t_big,
            1.0,
            l_big.max() + 1,
            adjusted_rand_score(y, l_big),
            s_big,
        )
    )
    if args.large_ref_trials > 0:
        t_ref, (s_ref, l_ref) = timed(sklearn_auto, K, args.large_ref_trials, low, high, 0)
        t_ext = t_ref * args.trials / args.large_ref_trials
        rows.append(
            (
                f"n={n_large}",
                f"sklearn ({args.large_ref_trials} trials, extrapolated)",
                t_ext,
                t_ext / t_big,
                l_ref.max() + 1,
                adjusted_rand_score(y, l_ref),
                s_ref,
            )
        )

    print(f"{args.trials} trials, kappa ~ U{{{low}..{high}}}; warm-up (excluded): {t_warm:.2f} s")
    header = f"{'case':<8} {'method':<38} {'time [s]':>9} {'x fast':>8} {'kappa':>6} {'ARI':>6} {'score':>14}"
    print(header)
    print("-" * len(header))
    for case, name, t, ratio, kappa, ari, score in rows:
        print(f"{case:<8} {name:<38} {t:9.3f} {ratio:8.1f} {kappa:6d} {ari:6.3f} {score:14.3f}")


if __name__ == "__main__":
    main()
