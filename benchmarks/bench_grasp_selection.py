"""Closed-loop grasp selection with the Jaco hand: learned vs analytic epsilon vs random (+ oracle).

A Bhattacharyya-kernel logistic regression is trained on ``make_hand_grasping`` trials over
the training objects; on every held-out object (other shapes and sizes) ``--searches``
candidate sets of 10 approaches are closed once and lifted once each, and every rule picks
its first lift from the same candidates. Reported: the success rate of the first executed
lift per rule (mean ± standard error over searches), mean attempts to the first success with
a re-grasp budget of 3 (4 = none held), the decision time per candidate (contacts ->
score, excluding the simulation; goal < 5 ms for the learned rule) and the generation time
per trial (closing + lift-and-shake, measured on fresh trials without the cache).

Goals (issue #24): learned >= analytic and >= random + 25 points.

Run::

    python benchmarks/bench_grasp_selection.py [--train 400] [--searches 8] [--seed 0]
"""

import argparse
import time

import numpy as np

from skcontact.datasets import HELD_OUT_OBJECTS, TRAINING_OBJECTS, make_hand_grasping
from skcontact.experiments.grasp_selection import RULES, _rate, evaluate_selection, make_classifier


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--train", type=int, default=400, help="training trials")
    parser.add_argument("--searches", type=int, default=8, help="searches per held-out object")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args(argv)

    t0, c0 = time.perf_counter(), time.process_time()
    fresh = make_hand_grasping(n_samples=20, random_state=args.seed + 1000, cache=False)
    gen, gen_cpu = (time.perf_counter() - t0) / 20, (time.process_time() - c0) / 20
    train = make_hand_grasping(
        n_samples=args.train, objects=TRAINING_OBJECTS, random_state=args.seed
    )
    clf = make_classifier().fit(train.contacts, train.target)
    ev = evaluate_selection(
        clf, HELD_OUT_OBJECTS, n_searches=args.searches, random_state=args.seed + 1
    )
    n = len(ev["any_held"])
    print(
        f"training: {args.train} trials over {len(TRAINING_OBJECTS)} objects, "
        f"{100 * train.target.mean():.1f} % held; held-out: {len(HELD_OUT_OBJECTS)} objects x "
        f"{args.searches} searches = {n} searches of 10 candidates"
    )
    print(f"{'rule':>9}  {'first lift held (%)':>20}  {'attempts (<=3)':>15}  {'ms/candidate':>12}")
    rates = {}
    for rule in RULES:
        m, se = _rate(ev[rule]["first"])
        a, ase = _rate(ev[rule]["attempts"])
        ms = 1e3 * float(np.mean(ev[rule]["decision_s"]))
        rates[rule] = m
        print(f"{rule:>9}  {100 * m:12.1f} ± {100 * se:4.1f}  {a:8.2f} ± {ase:4.2f}  {ms:12.3f}")
    print(
        f"generation: {1e3 * gen:.0f} ms wall / {1e3 * gen_cpu:.0f} ms CPU per trial (20 fresh "
        f"trials incl. scene compilation), {1e3 * fresh.seconds_per_trial:.0f} ms per trial "
        "without compilation; "
        f"{1e3 * ev['trial_seconds']:.0f} ms per candidate closing + lift at evaluation"
    )
    print(
        f"learned - analytic = {100 * (rates['learned'] - rates['analytic']):+.1f} points, "
        f"learned - random = {100 * (rates['learned'] - rates['random']):+.1f} points "
        f"(goals: >= 0 and >= +25); fresh-trial balance {100 * fresh.target.mean():.0f} % held"
    )


if __name__ == "__main__":
    main()
