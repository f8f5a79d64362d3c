"""Fit time of KernelLogisticRegression on a precomputed Gram matrix (one BLAS thread).

Compared in the same run with

* ``LogisticRegression``: scikit-learn's L2 logistic regression fitted on the Gram rows used as
  features (the usual stand-in for kernel logistic regression), and
* ``textbook IRLS``: the direct Newton method on (theta, theta_0) that forms the Hessian
  ``C K W K + K`` and solves it by LU each iteration (the reference the fast dual solver
  replaces; it also checks the fitted probabilities).

Targets: <= 1 ms at n = 100 and <= 0.15 s at n = 1000.

A second table shows that fits scale over threads (the compiled Newton solver releases the
GIL): the same 2 M independent problems (n = 100, 240, 1000) are fitted serially and on a
``ThreadPoolExecutor`` with 2 threads, with the compiled solver and with the previous pure
Python solver (``reference_newton_binary`` below, also the reference of the tests), and the
per-fit time of both solvers is compared. Target: 2 threads >= 1.6x serial at n = 240 on a
quiet 2-core machine.

Run::

    python benchmarks/bench_klr.py [--repeats-scale 1.0] [--threads-m 50] [--skip-threads]
    python benchmarks/bench_klr.py --threads-only [--threads-sizes 240]
"""

import argparse
import time
import warnings
from concurrent.futures import ThreadPoolExecutor

import numpy as np
from scipy.linalg import lapack, solve
from scipy.special import expit
from sklearn.linear_model import LogisticRegression
from sklearn.metrics.pairwise import rbf_kernel
from threadpoolctl import threadpool_limits

from skcontact.linear_model import KernelLogisticRegression
from skcontact.linear_model._blas import small_problem_blas_limit
from skcontact.linear_model._newton import (
    _ARMIJO,
    _CHORD_RATE,
    _CHORD_START,
    _FLAT,
    _MAX_HALVINGS,
    _fill_system,
    _newton_weights,
    _objective,
    _residual,
    _slope,
    _symmetrize,
    newton_binary,
)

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


# --------------------------------------------------------------------------------------------
# the previous solver (Python loop over scipy LAPACK calls), the reference
# --------------------------------------------------------------------------------------------
def _reference_newton_direction(K, f, b, y, sqrt_s, C, fit_intercept, work):
    """Full Newton step from decision values f (intercept b): the new iterate (a, K a, b').

    Returns ``None`` if the Newton system is not positive definite, else
    ``(a, K a, b', factor)`` where ``factor = (U, S, B^{-1} S, S . B^{-1} S)`` is kept for
    chord steps (``None`` when no valid factor is available). See :func:`newton_binary`.
    """
    S, ct = _newton_weights(f, y, sqrt_s, C)
    _fill_system(K, S, C, work)
    # ``work.T`` is a Fortran-ordered view whose upper triangle is the lower triangle of work.
    U, info = lapack.dpotrf(work.T, lower=0, clean=0, overwrite_a=1)
    if info != 0:
        return None
    if fit_intercept:
        rhs = np.empty((S.shape[0], 2), order="F")
        rhs[:, 0] = ct
        rhs[:, 1] = S
        sol, _ = lapack.dpotrs(U, rhs, lower=0, overwrite_b=1)
        x1 = sol[:, 0]
        x2 = sol[:, 1]
        denom = S @ x2
        if denom > 0:
            beta = (S @ x1) / denom
            factor = (U, S, x2.copy(), denom)
        else:  # all weights underflowed: keep the intercept
            beta = C * b
            factor = None
        u = x1 - beta * x2
        b_new = beta / C
    else:
        u, _ = lapack.dpotrs(U, ct, lower=0, overwrite_b=1)
        b_new = 0.0
        factor = (U, S, None, None)
    a = S * u
    return a, K @ a, b_new, factor


def _reference_chord_direction(K, factor, f, y, s, C, theta):
    """Simplified-Newton step (d_theta, K d_theta, d_b) with a frozen factorisation.

    With the factor of the current point this is exactly the Newton step.
    """
    U, S, x2, denom = factor
    r, gamma = _residual(f, y, s, C, theta)
    x1, _ = lapack.dpotrs(U, C * (S * (K @ r)), lower=0, overwrite_b=1)
    if x2 is not None:
        beta = (S @ x1 - gamma) / denom
        u = x1 - beta * x2
        d_b = beta / C
    else:
        u = x1
        d_b = 0.0
    d_theta = S * u - r
    return d_theta, K @ d_theta, d_b


def reference_newton_binary(K, y, s, C, fit_intercept, tol, max_iter, work):
    """The previous (pure Python + scipy LAPACK) ``newton_binary``: same algorithm, GIL held.

    Kept here (and used by tests/test_linear_model.py) as the reference the compiled solver
    must reproduce to solver tolerance.
    """
    n = K.shape[0]
    sqrt_s = np.sqrt(s)
    theta = np.zeros(n)
    k_theta = np.zeros(n)
    if fit_intercept:
        w_pos = s[y > 0].sum()
        w_neg = s[y < 0].sum()
        b = float(np.log(w_pos / w_neg))
    else:
        b = 0.0
    f = np.full(n, b)
    obj = _objective(f, y, s, C, theta, k_theta)
    status = "max_iter"
    n_iter = 0
    # factorisation available for chord steps: (U, S, B^{-1} S, denominator)
    factor = None
    prev_step = np.inf
    while n_iter < max_iter:
        if factor is not None and prev_step <= _CHORD_START:
            d_theta, d_k_theta, d_b = _reference_chord_direction(K, factor, f, y, s, C, theta)
            d_f = d_k_theta + d_b
            step = np.abs(d_f).max()
            if step <= tol or step <= _CHORD_RATE * prev_step:
                slope = _slope(f, y, s, C, d_f, k_theta, d_theta)
                theta_t = theta + d_theta
                k_theta_t = k_theta + d_k_theta
                f_t = f + d_f
                obj_t = _objective(f_t, y, s, C, theta_t, k_theta_t)
                if step <= tol or (slope < 0 and obj_t <= obj + _ARMIJO * slope):
                    n_iter += 1
                    theta, k_theta, f, obj = theta_t, k_theta_t, f_t, obj_t
                    b += d_b
                    prev_step = step
                    if step <= tol:
                        status = "converged"
                        break
                    continue
            # the chord step was not good enough: refactorise at the current point
        n_iter += 1
        newton = _reference_newton_direction(K, f, b, y, sqrt_s, C, fit_intercept, work)
        if newton is None:
            status = "not_pd"
            break
        a, k_a, b_new, factor = newton
        f_new = k_a + b_new
        d_f = f_new - f
        step = np.abs(d_f).max()
        if step <= tol:
            theta, k_theta, b, f = a, k_a, b_new, f_new
            status = "converged"
            break
        d_theta = a - theta
        d_k_theta = k_a - k_theta
        slope = _slope(f, y, s, C, d_f, k_theta, d_theta)
        if slope >= 0:
            # Not a descent direction: the objective is flat to machine precision.
            status = "converged"
            break
        t = 1.0
        accepted = False
        for _ in range(_MAX_HALVINGS):
            f_t = f + t * d_f
            theta_t = theta + t * d_theta
            k_theta_t = k_theta + t * d_k_theta
            obj_t = _objective(f_t, y, s, C, theta_t, k_theta_t)
            if obj_t <= obj + _ARMIJO * t * slope or obj_t - obj <= _FLAT * abs(obj):
                accepted = True
                break
            t *= 0.5
        if not accepted:
            status = "line_search"
            break
        theta, k_theta, f, obj = theta_t, k_theta_t, f_t, obj_t
        b = b + t * (b_new - b)
        prev_step = step if t == 1.0 else np.inf
    return theta, b, n_iter, status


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
    parser.add_argument(
        "--threads-m", type=int, default=50, help="M: 2 M problems per size in the threads table"
    )
    parser.add_argument("--skip-threads", action="store_true", help="only the first table")
    parser.add_argument("--threads-only", action="store_true", help="only the threads table")
    parser.add_argument(
        "--threads-sizes",
        type=int,
        nargs="+",
        default=[100, 240, 1000],
        help="n of the threads table",
    )
    args = parser.parse_args(argv)
    if args.threads_only:
        threads_table(args.C, args.threads_m, args.threads_sizes)
        return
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
    if not args.skip_threads:
        print()
        threads_table(C, args.threads_m, args.threads_sizes)


def _solver_problem(K, y):
    """Symmetrised Gram, labels in {-1, +1} and unit weights, as KernelLogisticRegression."""
    return _symmetrize(K)[0], np.where(y == 1, 1.0, -1.0), np.ones(K.shape[0])


def _fit_with(solver, K, y, s, C):
    """One binary fit as ``KernelLogisticRegression._solve`` runs it; the decision values."""
    n = K.shape[0]
    with small_problem_blas_limit(n):
        theta, b, _, status = solver(K, y, s, C, True, 1e-6, 100, np.empty((n, n)))
    assert status == "converged", status
    return K @ theta + b


def _wall(fn, items, n_threads):
    t0 = time.perf_counter()
    if n_threads == 1:
        out = [fn(item) for item in items]
    else:
        with ThreadPoolExecutor(n_threads) as pool:
            out = list(pool.map(fn, items))
    return time.perf_counter() - t0, out


def threads_table(C, m, sizes=(100, 240, 1000)):
    """Serial vs 2 threads over 2 m independent fits, compiled and previous solver."""
    print(
        f"Threads: 2 M independent fits (M = {m}; M / 5 at n = 1000), serial vs "
        f"ThreadPoolExecutor(2), 1 BLAS thread each, C = {C}"
    )
    header = (
        f"{'n':>5} {'fits':>5} {'fit.serial[s]':>13} {'fit.2thr[s]':>11} {'ratio':>6} "
        f"{'new/fit[ms]':>11} {'old/fit[ms]':>11} {'old/new':>7} {'old 2thr':>8} "
        f"{'max|df|':>8}"
    )
    print(header)
    print("-" * len(header))
    with threadpool_limits(limits=1):
        for n in sizes:
            count = 2 * (m if n < 1000 else max(1, m // 5))
            problems = [make_problem(n, seed=k) for k in range(count)]
            klr = KernelLogisticRegression(C=C)
            klr.fit(*problems[0])  # warm-up (numba, caches)
            t1, _ = _wall(lambda p: KernelLogisticRegression(C=C).fit(*p), problems, 1)
            t2, _ = _wall(lambda p: KernelLogisticRegression(C=C).fit(*p), problems, 2)
            prepared = [_solver_problem(K, y) for K, y in problems]
            t_new, f_new = _wall(lambda p: _fit_with(newton_binary, *p, C), prepared, 1)
            t_old, f_old = _wall(lambda p: _fit_with(reference_newton_binary, *p, C), prepared, 1)
            t_old2, _ = _wall(lambda p: _fit_with(reference_newton_binary, *p, C), prepared, 2)
            df = max(float(np.abs(a - b).max()) for a, b in zip(f_new, f_old))
            print(
                f"{n:>5} {count:>5} {t1:>13.3f} {t2:>11.3f} {t1 / t2:>6.2f} "
                f"{t_new / count * 1e3:>11.3f} {t_old / count * 1e3:>11.3f} "
                f"{t_old / t_new:>7.2f} {t_old / t_old2:>8.2f} {df:>8.1e}"
            )
    print(
        "ratio = fit.serial / fit.2thr (KernelLogisticRegression.fit, goal >= 1.6 at n = 240); "
        "old 2thr = the same ratio with the previous solver; max|df| = largest difference "
        "of the training decision values between the two solvers"
    )


if __name__ == "__main__":
    main()
