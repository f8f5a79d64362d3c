"""Contact sets in the forms the Gaussian-process code accepts (opaque objects or sets)."""

from __future__ import annotations

import numpy as np

from .._contact_sets import ContactSets, check_contact_sets

__all__ = ["as_gp_input", "to_contact_sets"]


class _GPContactSet:
    """One contact set as an opaque scalar object (an element of :func:`as_gp_input`).

    NumPy and scikit-learn's validation treat it as a single object, so a 1-D object array of
    them passes ``check_array(..., dtype=None, ensure_2d=False)``.
    """

    __slots__ = ("points",)

    def __init__(self, points):
        self.points = points

    def __getstate__(self):
        return self.points

    def __setstate__(self, state):
        self.points = state

    def __repr__(self):
        return f"<contact set: {self.points.shape[0]} contacts, d={self.points.shape[1]}>"


def as_gp_input(X):
    """Contact sets in the form :class:`~sklearn.gaussian_process.GaussianProcessClassifier` takes.

    Gaussian-process estimators validate ``X`` with :func:`sklearn.utils.check_array` even for
    kernels on generic objects, which rejects ragged sets. This returns a 1-D object array
    with one opaque element per set, which passes that validation and which
    :class:`BhattacharyyaGPKernel` (like every function here) accepts.

    Parameters
    ----------
    X : ContactSets, list of (n_i, d) arrays, or NaN-padded (n_samples, max_n, d) array
        Contact sets.

    Returns
    -------
    ndarray of object of shape (n_samples,)
        One element per set.

    Examples
    --------
    >>> import numpy as np
    >>> from skcontact.gaussian_process import as_gp_input
    >>> Xg = as_gp_input([np.zeros((2, 3)), np.ones((1, 3))])
    >>> Xg.shape, Xg.dtype
    ((2,), dtype('O'))
    """
    X = check_contact_sets(X)
    out = np.empty(len(X), dtype=object)
    for i, x in enumerate(X):
        out[i] = _GPContactSet(x)
    return out


def to_contact_sets(X, name="X", n_features=None):
    if isinstance(X, ContactSets):
        return check_contact_sets(X, n_features=n_features, name=name)
    if isinstance(X, np.ndarray) and X.dtype == object and X.ndim == 1:
        items = list(X)
    elif isinstance(X, list | tuple):
        items = list(X)
    else:
        return check_contact_sets(X, n_features=n_features, name=name)
    if items and all(isinstance(x, _GPContactSet) for x in items):
        width = items[0].points.shape[1]
        return check_contact_sets(
            [x.points for x in items], n_features=n_features or width, name=name
        )
    return check_contact_sets(items, n_features=n_features, name=name)
