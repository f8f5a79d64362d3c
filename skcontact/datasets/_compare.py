"""Agreement between the analytic labels of the datasets and the MuJoCo backend's."""

from __future__ import annotations

import numpy as np
from sklearn.utils import Bunch

from ._lifting import make_lifting
from ._stacking import make_stacking

__all__ = ["compare_backends"]


def compare_backends(task="stacking", n_samples=60, *, random_state=0):
    """Measure how often the analytic labels agree with MuJoCo's on the same scenes.

    Parameters
    ----------
    task : {"stacking", "lifting"}, default="stacking"
        Which dataset to compare.
    n_samples : int, default=60
        Number of scenes.
    random_state : int, RandomState instance or None, default=0
        Seed of the scenes (shared by both backends).

    Returns
    -------
    Bunch
        ``agreement`` (fraction of equal labels), ``confusion`` (2 x 2 counts, rows analytic
        label 0/1, columns MuJoCo label 0/1), ``analytic`` and ``mujoco`` (the labels),
        ``data`` (the MuJoCo-labelled dataset's Bunch).

    Examples
    --------
    >>> from skcontact.datasets import compare_backends
    >>> res = compare_backends("stacking", n_samples=4, random_state=0)  # doctest: +SKIP
    >>> 0.0 <= res.agreement <= 1.0  # doctest: +SKIP
    True
    """
    if task == "stacking":
        make = make_stacking
    elif task == "lifting":
        make = make_lifting
    else:
        raise ValueError(f"task must be 'stacking' or 'lifting', got {task!r}.")
    data = make(n_samples, backend="mujoco", random_state=random_state)
    a = np.asarray(data.analytic_target)
    m = np.asarray(data.target)
    confusion = np.array([[np.sum((a == i) & (m == j)) for j in (0, 1)] for i in (0, 1)])
    return Bunch(
        agreement=float(np.mean(a == m)), confusion=confusion, analytic=a, mujoco=m, data=data
    )
