"""How the cost of contact-set kernels grows: N, d, contacts per set, threads, Nystroem.

Sections (each prints a table):

1. Gram time against N (64 .. 20,000 sets, d = 6, 3-5 contacts), 1 thread, with a vectorised
   NumPy reference (batched ``slogdet``/``solve`` of all pair matrices of a row) timed in the
   same run up to N = 1024 and the ratio to it. N = 20,000 would be 3.2 GB in float64: it is
   computed with ``dtype=np.float32`` (1.6 GB, values computed in float64 and cast) and also
   streamed with ``iter_gram_blocks`` (row blocks of 2,000 rows, float32, reduced to row sums
   on the fly: memory of one block, twice the pair evaluations).
2. Gram time against d (3, 6, 9).
3. Contacts per set (3 .. 300): the moments (O(total contacts)) timed separately from the
   kernel on the moments, whose cost does not depend on the number of contacts.
4. 1 vs 2 threads.
5. GridSearchCV (Bhattacharyya -> KernelLogisticRegression, 3 x 3 grid, 3 folds),
   ``n_jobs=1`` vs ``n_jobs=2`` (loky processes), identical scores checked.
6. Nystroem vs exact: accuracy on ``make_grasping`` (held-out third; exact = Bhattacharyya +
   KernelLogisticRegression, Nystroem = ContactNystroem + LogisticRegression, same C), and
   time / memory on 20,000 synthetic sets (the exact classifier is infeasible there: an
   IRLS or SVM solve on a 20,000 x 20,000 Gram matrix; its Gram alone is section 1).

Usage::

    python benchmarks/bench_scale.py           # full run (about 3-5 minutes)
    python benchmarks/bench_scale.py --quick   # small sizes (under a minute)

Peak memory is measured with ``tracemalloc`` (NumPy allocations made from Python; arrays
allocated inside compiled loops are small per-task buffers). Wall-clock times depend on the
machine's load; the numbers quoted with this script were taken on a shared 2-core machine.
"""

from __future__ import annotations

import argparse
import os
import time
import tracemalloc

import numpy as np

from skcontact import ContactSets
from skcontact.kernel_approximation import ContactNystroem
from skcontact.kernels import BhattacharyyaKernel, build_sigma0, clear_cache, set_moments
from skcontact.kernels._blocks import iter_gram_blocks

SIGMA_P, SIGMA_N, REG = 0.01, 0.1, 1e-6


def make_sets(n, d=6, contacts=(3, 5), seed=0, two_classes=False):
    """Random contact sets (positions in metres, unit normals); optional two classes."""
    rng = np.random.default_rng(seed)
    labels = rng.integers(0, 2, size=n)
    lo, hi = contacts
    counts = rng.integers(lo, hi + 1, size=n)
    total = int(counts.sum())
    p = min(d, 3)
    pos = rng.normal(scale=0.02, size=(total, p))
    offsets = np.r_[0, np.cumsum(counts)]
    set_of = np.repeat(np.arange(n), counts)
    pos += rng.normal(scale=0.02, size=(n, p))[set_of]
    if two_classes:
        pos[:, 0] += 0.012 * labels[set_of]
    cols = [pos]
    if d > 3:
        nor = rng.normal(size=(total, d - 3))
        if two_classes and d - 3 >= 1:
            nor[:, -1] += 1.5 * labels[set_of]
        nor /= np.linalg.norm(nor, axis=1, keepdims=True)
        cols.append(nor)
    X = ContactSets(np.hstack(cols), offsets)
    return (X, labels) if two_classes else X


def numpy_gram(X):
    """Vectorised NumPy reference: per row, batched slogdet/solve over all pair matrices."""
    d = X.n_features
    means, covs, _ = set_moments(X)
    covs = covs + np.diag(build_sigma0(d, SIGMA_P, SIGMA_N) + REG)
    logdet = np.linalg.slogdet(covs)[1]
    n = len(X)
    K = np.empty((n, n))
    for i in range(n):
        S = 0.5 * (covs[i] + covs[i:])
        dm = means[i] - means[i:]
        q = np.einsum("ij,ij->i", dm, np.linalg.solve(S, dm[..., None])[..., 0])
        db = q / 8 + 0.5 * (np.linalg.slogdet(S)[1] - 0.5 * (logdet[i] + logdet[i:]))
        K[i, i:] = np.exp(-db)
        K[i:, i] = K[i, i:]
    return K


def timed(func, repeat=1):
    best = np.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        result = func()
        best = min(best, time.perf_counter() - t0)
    return best, result


def peak_memory(func):
    tracemalloc.start()
    try:
        result = func()
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    return peak, result


def mb(nbytes):
    return f"{nbytes / 2**20:,.0f} MB"


def kernel(**kw):
    return BhattacharyyaKernel(sigma_p=SIGMA_P, sigma_n=SIGMA_N, reg_covar=REG, cache=False, **kw)


def table(title, header, rows):
    print(f"\n## {title}")
    widths = [max(len(str(h)), *(len(str(r[i])) for r in rows)) for i, h in enumerate(header)]
    print("  ".join(str(h).rjust(w) for h, w in zip(header, widths)))
    for r in rows:
        print("  ".join(str(v).rjust(w) for v, w in zip(r, widths)))


def section_n(sizes, ref_max, stream):
    rows = []
    for n in sizes:
        X = make_sets(n, seed=n)
        pairs = n * (n + 1) // 2
        big = 8 * n * n > 2**30
        dtype = np.float32 if big else np.float64
        t, K = timed(
            lambda X=X, dt=dtype: kernel(n_jobs=1, dtype=dt).fit_transform(X), 1 if big else 3
        )
        ref, ratio = "-", "-"
        if n <= ref_max:
            t_ref, K_ref = timed(lambda X=X: numpy_gram(X))
            err = np.abs(K - K_ref).max()
            assert err < 1e-10, err
            ref, ratio = f"{t_ref:.3f}", f"{t_ref / t:.0f}x"
        rows.append(
            [
                n,
                f"{pairs:,}",
                np.dtype(dtype).name,
                mb(K.nbytes),
                f"{t:.3f}",
                f"{t / pairs * 1000000000.0:.0f}",
                ref,
                ratio,
            ]
        )
        del K
    table(
        "Gram time against N (d=6, 3-5 contacts/set, 1 thread; numpy = vectorised reference)",
        ["N", "pairs", "dtype", "output", "engine s", "ns/pair", "numpy s", "speedup"],
        rows,
    )
    if stream:
        n = sizes[-1]
        X = make_sets(n, seed=n)

        def run():
            sums = np.zeros(n)
            for rows_, block in iter_gram_blocks(
                kernel(n_jobs=2), X, block_rows=2000, dtype=np.float32
            ):
                sums[rows_] = block.sum(axis=1, dtype=np.float64)
            return sums

        t, peak = timed(lambda: peak_memory(run))
        print(
            f"streamed {n:,} x {n:,} (iter_gram_blocks, 2,000-row float32 blocks, 2 threads, "
            f"full rows = {n * n:,} pair evaluations): {t:.1f} s, peak traced memory "
            f"{mb(peak[0])} (float32 output would be {mb(4 * n * n)})"
        )


def section_d(n):
    rows = []
    base = None
    for d in (3, 6, 9):
        X = make_sets(n, d=d, seed=d)
        kern = kernel(n_jobs=1)
        kern.fit_transform(X[:70])  # compile / load the d-specific loops
        t, _ = timed(lambda k=kern, X=X: k.fit_transform(X), 3)
        base = base or t
        pairs = n * (n + 1) // 2
        rows.append([d, n, f"{t:.3f}", f"{t / pairs * 1e9:.0f}", f"{t / base:.2f}"])
    table("Gram time against d (1 thread)", ["d", "N", "s", "ns/pair", "vs d=3"], rows)


def section_contacts(n, counts):
    rows = []
    kern = kernel(n_jobs=1).fit(make_sets(10))
    params = kern._effective_params(6)
    for c in counts:
        X = make_sets(n, contacts=(c, c), seed=c)
        t_mom, stats = timed(lambda X=X: set_moments(X), 3)
        t_ker, _ = timed(lambda s=stats: kern._compute_gram(s, None, params, n_jobs=1), 3)
        rows.append(
            [c, f"{n * c:,}", f"{t_mom * 1e3:.1f}", f"{t_ker * 1e3:.1f}", f"{t_mom / t_ker:.3f}"]
        )
    table(
        f"Contacts per set (N={n}, d=6, 1 thread): moments vs kernel on the moments",
        ["contacts", "total", "moments ms", "kernel ms", "moments/kernel"],
        rows,
    )


def section_threads(n):
    X = make_sets(n, seed=1)
    rows, ref = [], None
    for n_jobs in (1, 2):
        best = (np.inf, 0.0)
        for _ in range(3):
            c0, t0 = time.process_time(), time.perf_counter()
            K = kernel(n_jobs=n_jobs).fit_transform(X)
            best = min(best, (time.perf_counter() - t0, time.process_time() - c0))
        ref = K if ref is None else ref
        assert np.array_equal(K, ref)
        rows.append(
            [
                n_jobs,
                f"{best[0]:.3f}",
                f"{best[1]:.3f}",
                f"{float(rows[0][1]) / best[0] if rows else 1.0:.2f}x",
            ]
        )
    table(
        f"Threads (N={n}, d=6, symmetric Gram, best of 3; identical results; cpu = process CPU "
        "time: about 2x wall when both cores were free)",
        ["threads", "wall s", "cpu s", "speedup"],
        rows,
    )


def section_grid_search(n):
    from sklearn.model_selection import GridSearchCV, StratifiedKFold
    from sklearn.pipeline import make_pipeline

    from skcontact.linear_model import KernelLogisticRegression

    X, y = make_sets(n, seed=2, two_classes=True)
    pipe = make_pipeline(
        BhattacharyyaKernel(sigma_n=SIGMA_N), KernelLogisticRegression(kernel="precomputed")
    )
    grid = {
        "bhattacharyyakernel__sigma_p": [0.005, 0.01, 0.02],
        "kernellogisticregression__C": [0.1, 1.0, 10.0],
    }
    cv = StratifiedKFold(3, shuffle=True, random_state=0)
    # Start the loky workers (and load the compiled loops there) before timing, on another
    # dataset (the workers' Gram caches must not hold the timed dataset's matrices).
    # The main process is warmed up the same way (first fits load compiled code).
    Xw, yw = make_sets(60, seed=99, two_classes=True)
    t_start, _ = timed(lambda: GridSearchCV(pipe, grid, cv=cv, n_jobs=2).fit(Xw, yw))
    GridSearchCV(pipe, grid, cv=cv, n_jobs=1).fit(Xw, yw)
    best = {}
    for n_jobs in (1, 2, 1, 2):
        clear_cache()  # this process's cache; each new search gets fresh dataset tokens below
        Xc = ContactSets(X.points, X.offsets)  # new source token: no worker cache reuse
        t, search = timed(
            lambda j=n_jobs, Z=Xc: GridSearchCV(pipe, grid, cv=cv, n_jobs=j).fit(Z, y)
        )
        scores = search.cv_results_["mean_test_score"]
        if n_jobs in best:
            assert np.array_equal(best[n_jobs][1], scores)
        best[n_jobs] = (min(t, best.get(n_jobs, (np.inf,))[0]), scores)
    assert np.array_equal(best[1][1], best[2][1])
    results = [(j, best[j][0], best[j][1]) for j in (1, 2)]
    t1 = results[0][1]
    table(
        f"GridSearchCV (N={n}, 3x3 grid, 3 folds = 27 fits; loky processes, warm, best of 2; "
        "identical scores)",
        ["n_jobs", "s", "speedup"],
        [[j, f"{t:.2f}", f"{t1 / t:.2f}x"] for j, t, _ in results],
    )
    print(f"(starting the 2 loky workers and a first small search took {t_start:.1f} s)")


def section_nystroem_accuracy(n_grasps, components):
    from sklearn.linear_model import LogisticRegression
    from sklearn.model_selection import train_test_split
    from sklearn.pipeline import make_pipeline

    from skcontact.datasets import make_grasping
    from skcontact.linear_model import KernelLogisticRegression

    t_data, (X, y) = timed(lambda: make_grasping(n_grasps, random_state=0, return_X_y=True))
    idx_tr, idx_te = train_test_split(
        np.arange(len(y)), test_size=1 / 3, random_state=0, stratify=y
    )
    Xtr, Xte, ytr, yte = X[idx_tr], X[idx_te], y[idx_tr], y[idx_te]
    base = BhattacharyyaKernel(sigma_p=0.02, sigma_n=0.3, cache=False)
    rows = []
    exact = make_pipeline(base, KernelLogisticRegression(C=10.0, kernel="precomputed"))
    t_fit, _ = timed(lambda: exact.fit(Xtr, ytr))
    t_pred, acc = timed(lambda: exact.score(Xte, yte))
    n_tr = len(ytr)
    rows.append(["exact", f"{acc:.3f}", "-", f"{t_fit:.2f}", f"{t_pred:.2f}", mb(8 * n_tr * n_tr)])
    for m in components:
        approx = make_pipeline(
            ContactNystroem(base, n_components=m, random_state=0),
            LogisticRegression(C=10.0, max_iter=2000),
        )
        t_fit, _ = timed(lambda a=approx: a.fit(Xtr, ytr))
        t_pred, acc_m = timed(lambda a=approx: a.score(Xte, yte))
        rows.append(
            [
                f"m={m}",
                f"{acc_m:.3f}",
                f"{acc_m - acc:+.3f}",
                f"{t_fit:.2f}",
                f"{t_pred:.2f}",
                mb(8 * n_tr * m),
            ]
        )
    table(
        f"Nystroem vs exact on make_grasping (N={n_grasps}: {n_tr} train / {len(yte)} test, "
        f"generated in {t_data:.0f} s; sigma_p=0.02, sigma_n=0.3, C=10)",
        ["model", "accuracy", "vs exact", "fit s", "predict s", "train features"],
        rows,
    )


def section_nystroem_scale(n, components):
    from sklearn.linear_model import LogisticRegression

    X, y = make_sets(n, seed=3, two_classes=True)
    n_tr = int(0.75 * n)
    Xtr, Xte, ytr, yte = X[:n_tr], X[n_tr:], y[:n_tr], y[n_tr:]
    rows = []
    for m in components:
        ny = ContactNystroem(kernel(n_jobs=2), n_components=m, random_state=0)
        t_feat, (peak, F) = timed(lambda t=ny: peak_memory(lambda: t.fit_transform(Xtr)))
        clf = LogisticRegression(C=10.0, max_iter=2000)
        t_lr, _ = timed(lambda c=clf, F=F: c.fit(F, ytr))
        t_te, F_te = timed(lambda t=ny: t.transform(Xte))
        acc = clf.score(F_te, yte)
        rows.append([m, f"{t_feat:.2f}", f"{t_lr:.2f}", f"{t_te:.2f}", mb(peak), f"{acc:.3f}"])
    exact_bytes = 8 * n_tr * n_tr
    table(
        f"Nystroem at scale ({n:,} synthetic two-class sets, {n_tr:,} train; 2 threads). "
        f"Exact: train Gram alone {mb(exact_bytes)} in float64 + an O(N^3) solve",
        ["m", "features s", "LogReg fit s", "test features s", "peak memory", "accuracy"],
        rows,
    )


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--quick", action="store_true", help="small sizes (under a minute)")
    args = parser.parse_args(argv)
    q = args.quick
    print(f"bench_scale ({'quick' if q else 'full'}); cores visible: {os.cpu_count()}")
    print("The machine is shared with other jobs: wall-clock times are indicative only.")
    # Warm up the compiled loops (numba's on-disk cache) so that timings exclude loading.
    for d in (3, 6, 9):
        kernel().fit_transform(make_sets(70, d=d))
    section_n([64, 256, 1024] if q else [64, 256, 1024, 4096, 20000], 256 if q else 1024, not q)
    section_d(600 if q else 2000)
    section_contacts(500 if q else 2000, (3, 30, 300) if q else (3, 10, 30, 100, 300))
    section_threads(1500 if q else 5000)
    section_grid_search(150 if q else 400)
    section_nystroem_accuracy(300 if q else 2400, (25, 100) if q else (25, 50, 100, 200, 400))
    section_nystroem_scale(4000 if q else 20000, (50, 100) if q else (50, 100, 200))


if __name__ == "__main__":
    main()
