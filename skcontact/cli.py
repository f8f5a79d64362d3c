"""Command-line interface: ``skcontact reproduce EXPERIMENT``.

Arguments are checked before any computation: a bad one ends the command at once with a
one-line message and exit status 2 (the sub-command's usage first, as argparse does).
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time

from . import __version__
from .experiments import EXPERIMENTS, REQUIRES, experiment_header, run_experiment

__all__ = ["build_parser", "main"]

#: Seeds are passed to numpy's legacy seeding, which takes 0 <= seed < 2**32.
_MAX_SEED = 2**32 - 1


def _seed(text):
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be an integer, got {text!r}") from None
    if not 0 <= value <= _MAX_SEED:
        raise argparse.ArgumentTypeError(f"must be between 0 and {_MAX_SEED}, got {value}")
    return value


def _n_jobs(text):
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be an integer, got {text!r}") from None
    if value == 0:
        raise argparse.ArgumentTypeError("must be a positive number of jobs or -1 (all cores)")
    return value


def _check_output_dir(path):
    """Why ``path`` cannot receive the results (``None`` when it can), without side effects.

    The folder may not exist yet: then its nearest existing parent must be a writable folder.
    """
    path = os.path.abspath(path)
    if os.path.exists(path):
        if not os.path.isdir(path):
            return f"{path} exists and is not a folder; choose a folder for the results"
        probe = path
    else:
        probe = os.path.dirname(path)
        while not os.path.exists(probe):
            probe = os.path.dirname(probe)
        if not os.path.isdir(probe):
            return f"cannot create {path}: {probe} is not a folder"
    try:
        with tempfile.TemporaryFile(dir=probe):
            pass
    except OSError as exc:
        what = "write to" if probe == path else f"create {path} in"
        return f"cannot {what} {probe}: {exc.strerror or exc}"
    return None


class _Parser(argparse.ArgumentParser):
    """An ArgumentParser whose errors are one line after the usage, with exit status 2."""

    def error(self, message):
        self.print_usage(sys.stderr)
        self.exit(2, f"{self.prog}: error: {message}\n")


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
    parser = _Parser(
        prog="skcontact",
        description="Learning contact distributions for robot manipulation (Kroemer et al. 2018).",
    )
    parser.add_argument("--version", action="version", version=f"skcontact {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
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
        "--n-jobs",
        type=_n_jobs,
        default=1,
        metavar="N",
        help="parallel jobs (default 1; -1 = all cores)",
    )
    rep.add_argument(
        "--random-state",
        type=_seed,
        default=0,
        metavar="SEED",
        help=f"seed of data and protocol, 0 to {_MAX_SEED} (default 0)",
    )
    rep.add_argument(
        "--output",
        default="skcontact_results",
        metavar="DIR",
        help="folder for results and figures",
    )
    rep.add_argument("--no-progress", action="store_true", help="hide progress reports")
    rep.add_argument(
        "--beyond-paper",
        action="store_true",
        help=(
            "also run the recommended classifier and the summary-feature SVM in the full "
            "protocol (always on with --quick; multiplies the full run time)"
        ),
    )
    rep.set_defaults(parser=rep)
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
        Exit status (0; a bad argument exits with status 2 before any computation).

    Examples
    --------
    Run from a shell as ``skcontact reproduce stacking --quick`` or
    ``python -m skcontact reproduce all --quick --output results``; from Python:

    >>> from skcontact.cli import main
    >>> main(["reproduce", "--help"])  # doctest: +SKIP
    """
    parser = build_parser()
    args, extra = parser.parse_known_args(argv)
    if extra:
        # A misspelt option of a sub-command: show that sub-command's usage, not the top one.
        args.parser.error(f"unrecognized arguments: {' '.join(extra)}")
    problem = _check_output_dir(args.output)
    if problem is not None:
        args.parser.error(f"argument --output: {problem}")
    names = list(EXPERIMENTS) if args.experiment == "all" else [args.experiment]
    if args.experiment == "all":
        from ._optional import is_available

        skipped = [n for n in names if n in REQUIRES and not is_available(REQUIRES[n])]
        names = [n for n in names if n not in skipped]
        for n in skipped:
            print(f"Skipping {n}: needs the optional package {REQUIRES[n]!r}.")
    start = time.perf_counter()
    for name in names:
        print(experiment_header(name, quick=args.quick), flush=True)
        result = run_experiment(
            name,
            quick=args.quick,
            n_jobs=args.n_jobs,
            random_state=args.random_state,
            output_dir=args.output,
            progress=False if args.no_progress else True,
            beyond_paper=True if args.beyond_paper else None,
        )
        path = result.write_json(args.output)
        print(result.render())
        print(f"Results: {path}\n", flush=True)
    print(f"Done in {time.perf_counter() - start:.1f} s; outputs in {args.output}/")
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
