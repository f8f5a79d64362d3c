"""Command-line interface: ``skcontact reproduce EXPERIMENT``."""

from __future__ import annotations

import argparse
import sys
import time

from .experiments import EXPERIMENTS, REQUIRES, run_experiment


def build_parser():
    """Return the argument parser of the ``skcontact`` command.

    Returns
    -------
    argparse.ArgumentParser
        The parser with the ``reproduce`` sub-command.

    Examples
    --------
    >>> from skcontact.cli import build_parser
    >>> args = build_parser().parse_args(["reproduce", "stacking", "--quick"])
    >>> args.experiment, args.quick
    ('stacking', True)
    """
    parser = argparse.ArgumentParser(
        prog="skcontact",
        description="Learning contact distributions for robot manipulation (Kroemer et al. 2018).",
    )
    sub = parser.add_subparsers(dest="command", required=True)
    rep = sub.add_parser(
        "reproduce",
        help="re-run an experiment of the paper on the built-in physically labelled datasets",
        description=(
            "Re-run an experiment of the paper on skcontact's built-in datasets, print the "
            "results beside the paper's figures, and write a JSON results file and PNG figures."
        ),
    )
    rep.add_argument("experiment", choices=[*EXPERIMENTS, "all"], help="which experiment to run")
    rep.add_argument(
        "--quick", action="store_true", help="small sizes and grids: a first look in a few minutes"
    )
    rep.add_argument(
        "--n-jobs", type=int, default=1, help="parallel jobs (default 1; -1 = all cores)"
    )
    rep.add_argument(
        "--random-state", type=int, default=0, help="seed of data and protocol (default 0)"
    )
    rep.add_argument("--output", default="skcontact_results", help="folder for results and figures")
    rep.add_argument("--no-progress", action="store_true", help="hide progress bars")
    return parser


def main(argv=None):
    """Entry point of the ``skcontact`` console script.

    Parameters
    ----------
    argv : list of str, default=None
        Arguments (defaults to ``sys.argv[1:]``).

    Returns
    -------
    int
        Exit status.

    Examples
    --------
    Run from a shell as ``skcontact reproduce stacking --quick`` or
    ``python -m skcontact reproduce all --quick --output results``; from Python:

    >>> from skcontact.cli import main
    >>> main(["reproduce", "--help"])  # doctest: +SKIP
    """
    args = build_parser().parse_args(argv)
    names = list(EXPERIMENTS) if args.experiment == "all" else [args.experiment]
    if args.experiment == "all":
        from ._optional import is_available

        skipped = [n for n in names if n in REQUIRES and not is_available(REQUIRES[n])]
        names = [n for n in names if n not in skipped]
        for n in skipped:
            print(f"Skipping {n}: needs the optional package {REQUIRES[n]!r}.")
    start = time.perf_counter()
    for name in names:
        result = run_experiment(
            name,
            quick=args.quick,
            n_jobs=args.n_jobs,
            random_state=args.random_state,
            output_dir=args.output,
            progress=False if args.no_progress else None,
        )
        path = result.write_json(args.output)
        print(result.render())
        print(f"Results: {path}\n", flush=True)
    print(f"Done in {time.perf_counter() - start:.1f} s; outputs in {args.output}/")
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
