"""Shared helpers of the dataset generators: data home, Bunch assembly, contact detection."""

from __future__ import annotations

import numbers
import os
import shutil
from pathlib import Path

import numpy as np
from scipy.spatial import cKDTree
from sklearn.utils import Bunch
from sklearn.utils._param_validation import Interval, StrOptions

from .._contact_sets import ContactSets

__all__ = ["clear_data_home", "get_data_home"]

#: Default distance (metres) under which a point of the primary object counts as touching the
#: secondary object: 4 mm, i.e. 0.8 times the default 5 mm sampling pitch of the models, so that
#: a point lying on the other object's surface always has a sample of it within reach, while
#: points one grid row away from the touching face mostly do not.
DEFAULT_CONTACT_THRESHOLD = 0.004

#: Contacts need facing surfaces: the normals of the touching points must be at least 120
#: degrees apart (dot product <= -0.5). This keeps the face that rests on a support and drops
#: the side faces that merely pass close to it.
DEFAULT_MAX_NORMAL_DOT = -0.5


def get_data_home(data_home=None):
    """Return the folder where skcontact stores cached datasets and results.

    The folder is ``data_home`` if given, else the ``SKCONTACT_DATA`` environment variable,
    else ``~/skcontact_data``. It is created if it does not exist.

    Parameters
    ----------
    data_home : str or path-like, default=None
        Explicit folder.

    Returns
    -------
    str
        The folder's path.

    Examples
    --------
    >>> import tempfile
    >>> from skcontact.datasets import get_data_home
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     get_data_home(tmp) == tmp
    True
    """
    if data_home is None:
        data_home = os.environ.get("SKCONTACT_DATA", Path("~") / "skcontact_data")
    path = Path(data_home).expanduser()
    path.mkdir(parents=True, exist_ok=True)
    return str(path)


def clear_data_home(data_home=None):
    """Delete everything in the data home folder (see :func:`get_data_home`).

    Parameters
    ----------
    data_home : str or path-like, default=None
        Explicit folder.

    Examples
    --------
    >>> import os, tempfile
    >>> from skcontact.datasets import clear_data_home
    >>> tmp = tempfile.mkdtemp()
    >>> clear_data_home(tmp)
    >>> os.path.exists(tmp)
    False
    """
    shutil.rmtree(Path(get_data_home(data_home)), ignore_errors=True)


# Parameter constraints shared by the generators (scikit-learn's validate_params): every
# length, count and probability is checked at the call, with the parameter named.
_POSITIVE_INT = Interval(numbers.Integral, 1, None, closed="left")
_POSITIVE = Interval(numbers.Real, 0, None, closed="neither")  # finite and > 0
_NON_NEGATIVE = Interval(numbers.Real, 0, None, closed="left")  # finite and >= 0
_FRACTION = Interval(numbers.Real, 0, 1, closed="both")
_BACKEND = StrOptions({"analytic", "mujoco"})

#: The constraints of the parameters every point-cloud generator shares.
_CLOUD_CONSTRAINTS = {
    "random_state": ["random_state"],
    "return_X_y": ["boolean"],
    "return_scenes": ["boolean"],
    "point_spacing": [_POSITIVE],
    "noise": [_NON_NEGATIVE],
    "normal_noise": [_NON_NEGATIVE],
    "contact_threshold": [_POSITIVE],
}


def _check_non_negative_pair(pair, name):
    """A pair of finite non-negative numbers (``thresholds``, ``size_range``) as floats."""
    if len(pair) != 2:
        raise ValueError(f"{name} must be a pair of numbers, got {pair!r}.")
    for k, value in enumerate(pair):
        if not _NON_NEGATIVE.is_satisfied_by(value) or isinstance(value, bool):
            raise ValueError(f"{name}[{k}] must be a finite non-negative number, got {value!r}.")
    return float(pair[0]), float(pair[1])


def _detect_contacts(primary, secondary, threshold, max_normal_dot=DEFAULT_MAX_NORMAL_DOT):
    """Rows of ``primary`` touching ``secondary``.

    A primary point is a contact if some secondary point lies within ``threshold`` of it with
    a roughly opposing normal (dot product at most ``max_normal_dot``): the two surfaces face
    each other there, which is what the paper's two point-cloud features (proximity and
    proximity-weighted normal alignment) let a trained extractor detect.
    """
    if primary.shape[0] == 0 or secondary.shape[0] == 0:
        return primary[:0].copy()
    tree = cKDTree(secondary[:, :3])
    neighbours = tree.query_ball_point(primary[:, :3], r=threshold)
    keep = np.zeros(primary.shape[0], dtype=bool)
    for j, idx in enumerate(neighbours):
        if idx:
            keep[j] = np.min(secondary[idx, 3:] @ primary[j, 3:]) <= max_normal_dot
    return primary[keep].copy()


def _finish(contacts, metadata, target, extra, descr, return_X_y):
    """Assemble the Bunch (or ``(X, y)``) returned by every generator."""
    X = ContactSets.from_list(contacts, metadata=metadata, n_features=6)
    y = np.asarray(target)
    if return_X_y:
        return X, y
    return Bunch(contacts=X, target=y, DESCR=descr, **extra)


def _summary_features(X, *, origin_key="origin", axis_key="axis", rotation_key=None):
    """Baseline features of contact sets: count, mean and covariance in an interaction frame.

    The frame is the paper's (Section 2.2): with ``rotation_key`` a given rotation
    (world-from-frame, axes as columns) about ``metadata[origin_key]``; otherwise the first
    axis is ``metadata[axis_key]``, the second the principal direction of the contacts'
    horizontal second moments about the origin (oriented towards their mean), the third
    their cross product. Used to measure how hard the datasets are (``DESCR`` and tests);
    empty sets give all-zero rows.

    Returns
    -------
    ndarray of shape (n_samples, 28)
        ``[count, mean (6), upper triangle of the covariance (21)]``.
    """
    iu = np.triu_indices(6)
    out = np.zeros((len(X), 1 + 6 + iu[0].size))
    for i, c in enumerate(X):
        if len(c) == 0:
            continue
        o = X.metadata[origin_key][i]
        if rotation_key is not None:
            R = X.metadata[rotation_key][i].T
        else:
            ax = X.metadata[axis_key][i] / np.linalg.norm(X.metadata[axis_key][i])
            p = c[:, :3] - o
            pp = p - np.outer(p @ ax, ax)
            _, v = np.linalg.eigh(pp.T @ pp / len(c))
            ay = v[:, -1]
            if (pp @ ay).sum() < 0:
                ay = -ay
            R = np.array([ax, ay, np.cross(ax, ay)])
        z = np.column_stack([(c[:, :3] - o) @ R.T, c[:, 3:] @ R.T])
        cov = np.cov(z.T, bias=True)
        out[i] = np.r_[len(c), z.mean(axis=0), cov[iu]]
    return out


def _difficulty(X, y, *, seeds=(0, 1, 2), **frame):
    """Cross-validated accuracy of three baselines: majority, count-only, summary RBF SVM."""
    from sklearn.dummy import DummyClassifier
    from sklearn.model_selection import GridSearchCV, StratifiedKFold, cross_val_score
    from sklearn.pipeline import make_pipeline
    from sklearn.preprocessing import StandardScaler
    from sklearn.svm import SVC

    F = _summary_features(X, **frame)
    svm = GridSearchCV(
        make_pipeline(StandardScaler(), SVC()),
        {"svc__C": [1, 10, 100], "svc__gamma": ["scale", 0.01, 0.1]},
        cv=3,
    )
    models = {
        "majority": (DummyClassifier(), F[:, :1]),
        "count": (make_pipeline(StandardScaler(), SVC()), F[:, :1]),
        "summary": (svm, F),
    }
    out = {}
    for name, (est, feats) in models.items():
        accs = [
            cross_val_score(
                est, feats, y, cv=StratifiedKFold(5, shuffle=True, random_state=s)
            ).mean()
            for s in seeds
        ]
        out[name] = float(np.mean(accs))
    return out
