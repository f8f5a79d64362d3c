"""The paper's experiments, each a function returning an :class:`ExperimentResult`.

Each experiment module defines ``run(*, quick=False, n_jobs=None, random_state=0,
output_dir="skcontact_results", progress=None)``. ``skcontact reproduce NAME`` calls it, prints
the result tables beside the paper's figures and writes the JSON results and PNG figures.
"""

from importlib import import_module
from inspect import signature

from .._progress import progress_label
from ._report import ExperimentResult

__all__ = ["EXPERIMENTS", "REQUIRES", "ExperimentResult", "experiment_header", "run_experiment"]

#: Experiment name -> module (imported lazily, so ``skcontact --help`` stays fast).
EXPERIMENTS = {
    "grasping": "skcontact.experiments.grasping",
    "lifting": "skcontact.experiments.lifting",
    "stacking": "skcontact.experiments.stacking",
    "clustering": "skcontact.experiments.clustering",
    "timing": "skcontact.experiments.timing",
    "towers": "skcontact.experiments.towers",
    "grasp-selection": "skcontact.experiments.grasp_selection",
}

#: Experiments that need an optional package (``reproduce all`` skips them without it).
REQUIRES = {"grasp-selection": "dm_control"}


def run_experiment(name, **options):
    """Run one experiment of the paper.

    Parameters
    ----------
    name : str
        One of :data:`EXPERIMENTS`.
    **options
        ``quick``, ``n_jobs``, ``random_state``, ``output_dir``, ``progress`` and, for
        grasping, lifting and stacking, ``beyond_paper``.

    Returns
    -------
    ExperimentResult
        Tables, reference figures, data and figure paths.
    """
    module = _module(name)
    if (
        options.get("beyond_paper") is None
        or "beyond_paper" not in signature(module.run).parameters
    ):
        options.pop("beyond_paper", None)  # only the experiments with beyond-paper rows take it
    with progress_label(name):
        return module.run(**options)


def experiment_header(name, *, quick=False):
    """The lines printed when an experiment starts: its dataset and its expected work.

    Parameters
    ----------
    name : str
        One of :data:`EXPERIMENTS`.
    quick : bool, default=False
        Whether the quick settings will be used.

    Returns
    -------
    str
        Two lines: ``=== NAME: starting, expected work: ...`` and ``Dataset: ...`` (what the
        dataset is and why the numbers may differ from the paper's).

    Examples
    --------
    >>> from skcontact.experiments import experiment_header
    >>> print(experiment_header("stacking", quick=True).splitlines()[0])
    === stacking: starting (quick), expected work: 5 methods x 2 sizes x 3 folds x 3 resamples = 90 classifiers (each after its inner grid search)
    """
    module = _module(name)
    mode = "quick" if quick else "full"
    return (
        f"=== {name}: starting ({mode}), expected work: {module.expected_work(quick)}\n"
        f"Dataset: {module.DATASET}"
    )


def _module(name):
    if name not in EXPERIMENTS:
        raise ValueError(f"Unknown experiment {name!r}; choose from {sorted(EXPERIMENTS)}.")
    return import_module(EXPERIMENTS[name])
