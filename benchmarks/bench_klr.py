"""Fit time of KernelLogisticRegression on a precomputed Gram matrix (one BLAS thread).

Compared in the same run with

* ``LogisticRegression``: scikit-learn's L2 logistic regression fitted on the Gram rows used as
  features (the usual stand-in for kernel logistic regression), and
* ``textbook IRLS``: the direct Newton method on (theta, theta_0) that forms the Hessian
  ``C K W K + K`` and solves it by LU each iteration (the reference the fast dual solver
  replaces; it also checks the fitted probabilities).

Targets: <= 1 ms at n = 100 and <= 0.15 s at n = 1000.

Run::

    python benchmarks/bench_klr.py [--repeats-scale 1.0]
"""

import argparse
import time
import warnings

import numpy as np
from scipy.linalg import solve
from scipy.special import expit
from sklearn.linear_model import LogisticRegression
from sklearn.metrics.pairwise import rbf_kernel
from threadpoolctl import threadpool_limits

from skcontact.linear_model import KernelLogisticRegression

TARGETS = {100: 1e-3, 1000: 0.15}


def make_problem(n, seed=0):
    """An RBF Gram matrix on clustered 5-D data with labels depending non-linearly on X."""
    rng = np.random.default_rng(seed)
    centres = rng.normal(size=(8, 5)) * 2.0
    X = centres[rng.integers(0, 8, size=n)] + rng.normal(size=(n, 5))
    score = np.sin(X[:, 0]) + 0.5 * X[:, 1] * X[:, 2] - 0.2 * X[:, 3]
    y = (score + 0.5 * rng.normal(size=n) > np.median(score)).astype(int)
    return rbf_kernel(X, gamma=0.1), y


def textbook_irls(K, y, C, tol=1e-6, max_iter=100):
    """Newton on (theta, b) with the full (n+1) x (n+1) Hessian (forms K W K)."""
    n = K.shape[0]
    Kj = K + 1e-8 * np.eye(n)  # the Hessian is singular with K without jitter
    theta = np.zeros(n)
    b = 0.0
    ones = np.ones(n)
    for _ in range(max_iter):
        f = Kj @ theta + b
        p = expit(f)
        w = p * (1 - p)
        r = C * (p - y)
        grad = np.concatenate([Kj @ (r + theta), [r.sum()]])
        KW = Kj * (C * w)
        H = np.empty((n + 1, n + 1))
        H[:n, :n] = KW @ Kj + Kj
        H[:n, n] = KW @ ones
        H[n, :n] = H[:n, n]
        H[n, n] = C * w.sum()
        step = solve(H, grad, assume_a="sym")
        theta -= step[:n]
        b -= step[n]
        if np.abs(Kj @ step[:n] + step[n]).max() <= tol:
            break
    return expit(K @ theta + b)


def median_time(fn, repeats):
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return float(np.median(times))


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats-scale", type=float, default=1.0)
    parser.add_argument("--C", type=float, default=1.0)
    args = parser.parse_args(argv)
    C = args.C
    rows = []
    with threadpool_limits(limits=1):
        for n, repeats in [(30, 200), (100, 100), (1000, 7)]:
            repeats = max(3, int(repeats * args.repeats_scale))
            K, y = make_problem(n)
            klr = KernelLogisticRegression(C=C)
            klr.fit(K, y)  # warm-up (numba, caches)
            t_klr = median_time(lambda K=K, y=y, klr=klr: klr.fit(K, y), repeats)
            lr = LogisticRegression(C=C, max_iter=1000)
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                t_lr = median_time(lambda K=K, y=y, lr=lr: lr.fit(K, y), repeats)
            ref_repeats = max(3, repeats // 10) if n >= 1000 else repeats
            p_ref = textbook_irls(K, y, C)
            t_ref = median_time(lambda K=K, y=y: textbook_irls(K, y, C), ref_repeats)
            dp = np.abs(klr.predict_proba(K)[:, 1] - p_ref).max()
            rows.append((n, t_klr, int(klr.n_iter_[0]), t_lr, t_ref, dp))

    print("KernelLogisticRegression fit time, precomputed RBF Gram, 1 BLAS thread, C =", C)
    header = (
        f"{'n':>5} {'KLR [ms]':>10} {'iters':>5} {'LogReg [ms]':>12} {'LogReg/KLR':>10} "
        f"{'IRLS [ms]':>10} {'IRLS/KLR':>9} {'max|dp|':>9} {'target':>9}"
    )
    print(header)
    print("-" * len(header))
    for n, t_klr, it, t_lr, t_ref, dp in rows:
        target = TARGETS.get(n)
        verdict = "" if target is None else ("ok" if t_klr <= target else "MISSED")
        tgt = "" if target is None else f"{target * 1e3:g} ms {verdict}"
        print(
            f"{n:>5} {t_klr * 1e3:>10.3f} {it:>5} {t_lr * 1e3:>12.3f} {t_lr / t_klr:>10.1f} "
            f"{t_ref * 1e3:>10.3f} {t_ref / t_klr:>9.1f} {dp:>9.1e} {tgt:>9}"
        )


if __name__ == "__main__":
    main()
