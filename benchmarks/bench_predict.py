"""Online prediction latency of a fitted contact-set pipeline (one thread).

A robot choosing among candidate grasps or placements calls ``predict_proba`` of a fitted
pipeline on one or a few contact sets per control step. This script times that call for

* ``make_pipeline(ContactFrameAligner(), BhattacharyyaKernel(), KernelLogisticRegression())``
  ("aligner + kernel + KLR") and the same pipeline without the aligner ("kernel + KLR"),
* 1, 10 and 100 candidates, against 100, 1,000 and 10,000 training sets (d = 6: positions
  and unit normals, 3..30 contacts per set),

each through the pipeline's own ``predict_proba`` ("pipe") and through
:func:`skcontact.pipeline.online_predictor` ("online", the low-overhead path for control loops,
bitwise the same probabilities; checked here), beside the cost of the kernel values alone: the
*marginal* cost of one candidate's kernel row,
``(t(transform of 200 candidates) - t(transform of 1)) / 199`` with the fitted kernel, i.e.
what one more candidate adds inside a large ``transform`` once every fixed cost is paid. The
ratio ``predict_proba(1 candidate) / marginal`` is the fixed overhead of a call in units of
its kernel work. Goal: at most 5x for one candidate against 1,000 training sets (the last
lines say whether each path meets it).

Every time is the best of several batches of calls (``--repeats-scale`` scales their number),
after a warm-up call, with one BLAS thread and ``n_jobs=None``. The classifier on 10,000
training sets is fitted with ``max_iter=1`` (one Newton step, a few seconds instead of
minutes): the prediction path's cost does not depend on how well the weights are converged.

Run::

    python benchmarks/bench_predict.py [--sizes 100 1000 10000] [--repeats-scale 1.0]
"""

from __future__ import annotations

import argparse
import time
import warnings

import numpy as np
from sklearn.exceptions import ConvergenceWarning
from sklearn.pipeline import make_pipeline
from threadpoolctl import threadpool_limits

from skcontact import ContactSets
from skcontact.frames import ContactFrameAligner
from skcontact.kernels import BhattacharyyaKernel
from skcontact.linear_model import KernelLogisticRegression
from skcontact.pipeline import online_predictor

GOAL = 5.0


def make_sets(n, seed):
    """``n`` random contact sets (d = 6: positions in metres and unit normals) and labels."""
    rng = np.random.default_rng(seed)
    sets = []
    for _ in range(n):
        k = int(rng.integers(3, 31))
        pos = rng.normal(scale=0.05, size=(k, 3)) + rng.normal(scale=0.02, size=3)
        nrm = rng.normal(size=(k, 3))
        nrm /= np.linalg.norm(nrm, axis=1, keepdims=True)
        sets.append(np.hstack([pos, nrm]))
    X = ContactSets.from_list(sets)
    # A label that depends on the spread of the contacts (learnable, not trivial).
    spread = np.array([s[:, :3].std(axis=0).sum() for s in sets])
    y = (spread > np.median(spread)).astype(int)
    return X, sets, y


def best_time(func, n_calls, n_batches):
    """Best mean seconds per call over ``n_batches`` batches of ``n_calls`` calls."""
    func()  # warm-up (compilation, first touch of memory)
    best = np.inf
    for _ in range(n_batches):
        t0 = time.perf_counter()
        for _ in range(n_calls):
            func()
        best = min(best, (time.perf_counter() - t0) / n_calls)
    return best


def fit_pipeline(steps, X, y, n_train):
    klr = KernelLogisticRegression(C=1.0, max_iter=1 if n_train > 5000 else 100)
    pipe = make_pipeline(*steps, klr)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ConvergenceWarning)
        pipe.fit(X, y)
    return pipe


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--sizes", type=int, nargs="+", default=[100, 1000, 10000])
    parser.add_argument("--repeats-scale", type=float, default=1.0)
    args = parser.parse_args()
    scale = args.repeats_scale

    _, candidates, _ = make_sets(200, seed=1)
    print(f"predict_proba latency, one thread (goal: 1 candidate vs 1,000 <= {GOAL:g}x marginal)")
    header = (
        f"{'pipeline':<24}{'n_train':>8}{'marginal':>10}"
        + "".join(f"{f'{m} cand':>10}{'ratio':>7}{'online':>10}{'ratio':>7}" for m in (1, 10, 100))
        + f"{'per cand (100)':>16}"
    )
    print(header)
    print("-" * len(header))
    goal_rows = []
    with threadpool_limits(1):
        for n_train in args.sizes:
            X, _, y = make_sets(n_train, seed=0)
            for name, steps in (
                ("aligner + kernel + KLR", (ContactFrameAligner(), BhattacharyyaKernel())),
                ("kernel + KLR", (BhattacharyyaKernel(),)),
            ):
                pipe = fit_pipeline(steps, X, y, n_train)
                online = online_predictor(pipe)
                kernel = pipe[-2]
                # The kernel's input inside the pipeline (aligned sets for the first pipeline).
                inner = candidates
                if len(pipe) == 3:
                    inner = pipe[0].transform(candidates)
                calls = max(1, round(scale * 2e6 / (n_train * 200)))
                t200 = best_time(lambda k=kernel, c=inner: k.transform(c), calls, 5)
                inner1 = inner[:1] if isinstance(inner, list) else inner.take([0])
                t1 = best_time(lambda k=kernel, c=inner1: k.transform(c), calls * 20, 5)
                marginal = max((t200 - t1) / 199, 1e-12)
                row = f"{name:<24}{n_train:>8}{marginal * 1e6:>8.1f}us"
                for m in (1, 10, 100):
                    cand = candidates[:m]
                    if not np.array_equal(online.predict_proba(cand), pipe.predict_proba(cand)):
                        raise AssertionError("online_predictor differs from the pipeline")
                    n_calls = max(1, round(scale * 2e6 / (n_train * m + 2e3)))
                    # Alternate the two paths batch by batch so that both see the same load.
                    t_pipe, t_online = np.inf, np.inf
                    for _ in range(5):
                        t_pipe = min(
                            t_pipe, best_time(lambda c=cand, p=pipe: p.predict_proba(c), n_calls, 1)
                        )
                        t_online = min(
                            t_online,
                            best_time(lambda c=cand, o=online: o.predict_proba(c), n_calls, 1),
                        )
                    for t in (t_pipe, t_online):
                        row += f"{t * 1e6:>8.0f}us{t / (m * marginal):>6.1f}x"
                    if m == 1 and n_train == 1000:
                        goal_rows.append((name, t_pipe / marginal, t_online / marginal))
                row += f"{t_online / 100 * 1e6:>14.1f}us"
                print(row, flush=True)
    print(
        "ratio = predict_proba time / (candidates x marginal cost of one candidate's kernel "
        "row); 'online' is skcontact.pipeline.online_predictor(pipe).predict_proba; "
        "'per cand (100)' is its 100-candidate time per candidate."
    )
    for name, r_pipe, r_online in goal_rows:
        verdict = "met" if r_online <= GOAL else "NOT met"
        print(
            f"goal ({GOAL:g}x, 1 candidate vs 1,000), {name}: pipeline {r_pipe:.1f}x, "
            f"online {r_online:.1f}x -> {verdict}"
        )


if __name__ == "__main__":
    main()
