"""The paper's experiments, each a function returning an :class:`ExperimentResult`.

Each experiment module defines ``run(*, quick=False, n_jobs=None, random_state=0,
output_dir="skcontact_results", progress=None)``. ``skcontact reproduce NAME`` calls it, prints
the result tables beside the paper's figures and writes the JSON results and PNG figures.
"""

from importlib import import_module

from ._report import ExperimentResult

__all__ = ["EXPERIMENTS", "REQUIRES", "ExperimentResult", "run_experiment"]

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
        ``quick``, ``n_jobs``, ``random_state``, ``output_dir``, ``progress``.

    Returns
    -------
    ExperimentResult
        Tables, reference figures, data and figure paths.
    """
    if name not in EXPERIMENTS:
        raise ValueError(f"Unknown experiment {name!r}; choose from {sorted(EXPERIMENTS)}.")
    return import_module(EXPERIMENTS[name]).run(**options)
