"""Timing of the paper's four contact-set representations and of the fused NEL engine.

Part 1 repeats the paper's timing study (Kroemer et al., 2018, Section 3.1.3): the time from
receiving the contact vectors to the kernel values (Bhattacharyya, NEL, Exp chi2) or the
feature values (BoF) for 64 and 128 sets, averaged over the 36 settings of the ISO grid
(sigma_p in {0.5, ..., 15} cm, sigma_n in {0.05, ..., 1.5}), printed beside the paper's
Matlab numbers (1.8 GHz Core i7 MacBook Air), plus N = 2000 on a subset of the grid. As in
the paper the BoF dictionary (k-means) is given, i.e. not timed; Exp chi2 includes the BoF
features. Gram caching is off, so every setting is computed from scratch.

Part 2 measures the per-point-pair cost of the fused, compiled NEL engine on random sets
(d = 6, 3..30 contacts per set) against two NumPy implementations run on the same data:
one vectorised over the full ``P x P`` matrix of point pairs and one naive loop over pairs
of sets.

Run::

    python benchmarks/bench_baselines.py          # full
    python benchmarks/bench_baselines.py --quick  # smaller sizes, fewer settings

Timings are wall-clock medians on whatever machine runs this (a shared, loaded machine
gives noisy numbers); numba compilation is excluded by a warm-up call.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from skcontact import ContactSets
from skcontact.kernels import (
    BagOfContacts,
    ExpChi2Kernel,
    NormalizedExpectedLikelihoodKernel,
    iso_grid,
)

try:  # the paper's kernel, if available in this checkout
    from skcontact.kernels import BhattacharyyaKernel
except ImportError:  # pragma: no cover - depends on the checkout
    BhattacharyyaKernel = None

PAPER_SECONDS = {  # Section 3.1.3: (64 samples, 128 samples)
    "Bhat": (0.187, 0.693),
    "NEL": (0.215, 0.837),
    "Exp chi2": (0.050, 0.142),
    "BoF": (0.029, 0.056),
}


def make_sets(n, rng, low=3, high=30):
    """Random grasp-like sets: positions in metres (~5 cm spread), unit normals."""
    sets = []
    for _ in range(n):
        m = int(rng.integers(low, high + 1))
        pos = rng.normal(scale=0.05, size=(m, 3))
        nor = rng.normal(size=(m, 3))
        nor /= np.linalg.norm(nor, axis=1, keepdims=True)
        sets.append(np.hstack([pos, nor]))
    return sets


def _timed(func, repeat=1):
    best = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        func()
        best.append(time.perf_counter() - t0)
    return float(np.median(best))


def _settings(n_settings):
    grid = iso_grid()
    pairs = [(p, q) for p in grid["sigma_p"] for q in grid["sigma_n"]]
    if n_settings >= len(pairs):
        return pairs
    idx = np.linspace(0, len(pairs) - 1, n_settings).round().astype(int)
    return [pairs[i] for i in idx]


def time_representations(sets, settings, dictionary_sets, repeat):
    """Mean (over settings) seconds per representation for one list of sets."""
    totals = {"Bhat": [], "NEL": [], "Exp chi2": [], "BoF": []}
    for sp, sn in settings:
        if BhattacharyyaKernel is not None:
            bhat = BhattacharyyaKernel(sigma_p=sp, sigma_n=sn, cache=False)
            totals["Bhat"].append(_timed(lambda k=bhat: k.fit_transform(sets), repeat))
        nel = NormalizedExpectedLikelihoodKernel(sigma_p=sp, sigma_n=sn, cache=False)
        totals["NEL"].append(_timed(lambda k=nel: k.fit_transform(sets), repeat))
        # The dictionary is given (fitted beforehand, not timed), as in the paper.
        bof = BagOfContacts(64, sigma_p=sp, sigma_n=sn, random_state=0).fit(dictionary_sets)
        totals["BoF"].append(_timed(lambda b=bof: b.transform(sets), repeat))
        chi = ExpChi2Kernel(gamma=2.0)
        totals["Exp chi2"].append(
            _timed(lambda b=bof, c=chi: c.fit_transform(b.transform(sets)), repeat)
        )
    return {k: float(np.mean(v)) if v else float("nan") for k, v in totals.items()}


def part1(quick, rng):
    print("Part 1 - time to compute the values for N sets (mean over ISO grid settings)")
    print("  d = 6, 3..30 contacts per set; BoF: 64 words, dictionary given; gamma = 2")
    dictionary_sets = make_sets(200, rng)
    sizes = [(64, 36), (128, 36), (2000, 2 if quick else 6)]
    # Warm-up (numba compilation, k-means import paths).
    time_representations(make_sets(8, rng), _settings(1), dictionary_sets, 1)
    results = {}
    for n, n_settings in sizes:
        sets = make_sets(n, rng)
        repeat = 3 if n <= 128 else 1
        results[n] = time_representations(sets, _settings(n_settings), dictionary_sets, repeat)
    header = (
        f"  {'method':<9}"
        + "".join(f"{f'N={n} ({k} set.)':>22}" for n, k in sizes)
        + f"{'paper N=64':>12}{'paper N=128':>13}{'paper/ours 64':>15}{'paper/ours 128':>16}"
    )
    print(header)
    for name in ("Bhat", "NEL", "Exp chi2", "BoF"):
        row = f"  {name:<9}"
        for n, _ in sizes:
            row += f"{results[n][name]:>21.4f}s"
        p64, p128 = PAPER_SECONDS[name]
        row += f"{p64:>11.3f}s{p128:>12.3f}s"
        row += f"{p64 / results[64][name]:>14.1f}x{p128 / results[128][name]:>15.1f}x"
        print(row)
    if BhattacharyyaKernel is None:
        print("  (BhattacharyyaKernel not available in this checkout: Bhat row is NaN)")
    print("  Paper: Matlab on a 1.8 GHz Core i7 MacBook Air (4 GB). Ours: this machine.")
    print()


def _whiten(sets, sigma_p, sigma_n):
    scale = 0.5 / np.array([sigma_p] * 3 + [sigma_n] * 3)
    return [s * scale for s in sets]


def nel_numpy_matrix(sets, sigma_p, sigma_n):
    """NumPy reference: all P x P point-pair values, then block sums (O(P^2) memory)."""
    Z = np.concatenate(_whiten(sets, sigma_p, sigma_n))
    counts = np.array([len(s) for s in sets])
    starts = np.concatenate([[0], np.cumsum(counts)[:-1]])
    sq = np.sum(Z * Z, axis=1)
    D = sq[:, None] + sq[None, :] - 2.0 * (Z @ Z.T)
    np.maximum(D, 0.0, out=D)
    np.exp(-D, out=D)
    R = np.add.reduceat(np.add.reduceat(D, starts, axis=0), starts, axis=1)
    d = np.sqrt(np.diag(R))
    return R / d[:, None] / d[None, :]


def nel_numpy_loop(sets, sigma_p, sigma_n):
    """Naive NumPy reference: one small dense block per pair of sets (upper triangle)."""
    Z = _whiten(sets, sigma_p, sigma_n)
    n = len(Z)
    R = np.empty((n, n))
    for i in range(n):
        for j in range(i, n):
            diff = Z[i][:, None, :] - Z[j][None, :, :]
            R[i, j] = R[j, i] = np.exp(-np.einsum("abk,abk->ab", diff, diff)).sum()
    d = np.sqrt(np.diag(R))
    return R / d[:, None] / d[None, :]


def part2(quick, rng):
    n = 150 if quick else 300
    sets = make_sets(n, rng)
    counts = np.array([len(s) for s in sets])
    total = int(counts.sum())
    upper_pairs = int((counts.sum() ** 2 + np.sum(counts**2)) // 2)  # sum_{i <= j} n_i n_j
    full_pairs = total * total
    sp, sn = 0.025, 0.25
    print(f"Part 2 - NEL per-point-pair cost: N = {n} sets, {total} contacts, d = 6")
    cs = ContactSets.from_list(sets)
    rows = []
    kern = NormalizedExpectedLikelihoodKernel(sigma_p=sp, sigma_n=sn, cache=False)
    kern.fit_transform(cs[:4])  # warm-up
    t = _timed(lambda: kern.fit_transform(cs), 3)
    rows.append(("fused numba engine (serial)", t, upper_pairs))
    if not quick:
        # Threads start above 16e6 point pairs: time a larger problem with 1 and 2 threads.
        big = ContactSets.from_list(make_sets(1000, rng))
        bc = big.counts
        big_pairs = int((bc.sum() ** 2 + np.sum(bc**2)) // 2)
        for n_jobs in (1, 2):
            k = NormalizedExpectedLikelihoodKernel(
                sigma_p=sp, sigma_n=sn, n_jobs=n_jobs, cache=False
            )
            t = _timed(lambda k=k: k.fit_transform(big), 1)
            rows.append((f"fused, N=1000 sets, n_jobs={n_jobs}", t, big_pairs))
    K_fast = NormalizedExpectedLikelihoodKernel(sigma_p=sp, sigma_n=sn, cache=False).fit_transform(
        cs
    )
    t = _timed(lambda: nel_numpy_matrix(sets, sp, sn), 1 if not quick else 2)
    rows.append(("NumPy, full P x P matrix", t, full_pairs))
    K_mat = nel_numpy_matrix(sets, sp, sn)
    n_loop = n if quick else n // 2
    loop_sets = sets[:n_loop]
    lc = np.array([len(s) for s in loop_sets])
    loop_pairs = int((lc.sum() ** 2 + np.sum(lc**2)) // 2)
    t_loop = _timed(lambda: nel_numpy_loop(loop_sets, sp, sn), 1)
    rows.append((f"NumPy, loop over set pairs (N={n_loop})", t_loop, loop_pairs))
    K_loop = nel_numpy_loop(loop_sets, sp, sn)
    base = rows[0][1] / rows[0][2]
    print(f"  {'implementation':<40}{'time':>10}{'point pairs':>14}{'ns/pair':>10}{'vs fused':>10}")
    for name, t, pairs in rows:
        ns = t / pairs * 1e9
        print(f"  {name:<40}{t:>9.3f}s{pairs:>14.3g}{ns:>10.2f}{ns / (base * 1e9):>9.1f}x")
    err = max(
        np.abs(K_fast - K_mat).max(),
        np.abs(K_fast[:n_loop, :n_loop] - K_loop).max(),
    )
    print(f"  max |K_fused - K_numpy| = {err:.2e}; target <= 4 ns per point pair (serial)")
    print("  ns/pair: wall time / point pairs the implementation evaluates (the fused engine")
    print("  and the loop evaluate the upper triangle of set pairs, the P x P version all).")


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--quick", action="store_true", help="smaller sizes, fewer settings")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    rng = np.random.default_rng(args.seed)
    print("Note: wall-clock timings on a possibly shared, loaded machine.\n")
    part1(args.quick, rng)
    part2(args.quick, rng)


if __name__ == "__main__":
    main()
