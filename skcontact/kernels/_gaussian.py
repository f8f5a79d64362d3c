"""Gaussian fits of contact sets and the structures of the hyperparameter covariance Sigma0.

Each contact set ``X_i`` (``n_i`` contacts in ``R^d``) is summarised by its mean ``mu_i`` and
its biased covariance ``C_i = (1/n_i) sum_k (x_ik - mu_i)(x_ik - mu_i)^T``. The kernels add a
diagonal hyperparameter covariance ``Sigma0`` to ``C_i`` (paper, Section 2.3). Three
structures of ``Sigma0`` are used in the paper (Section 3.3):

* **ISO** -- one standard deviation ``sigma_p`` for the position dimensions (the first
  ``n_position_dims``) and one, ``sigma_n``, for the remaining (normal or force) dimensions;
* **ARD** -- one standard deviation per dimension (``sigma0``);
* **Zero** -- ``Sigma0 = 0`` (``sigma_p = sigma_n = 0``).

All are given as standard deviations; :func:`build_sigma0` returns the diagonal of ``Sigma0``
(the variances).
"""

from __future__ import annotations

import itertools
import numbers

import numpy as np

__all__ = [
    "PAPER_ISO_NORMAL",
    "PAPER_ISO_POSITION",
    "ard_grid",
    "build_sigma0",
    "iso_grid",
    "set_moments",
]

#: The paper's ISO grid for the grasping and lifting experiments (Section 3.1), in metres.
PAPER_ISO_POSITION = (0.005, 0.01, 0.025, 0.05, 0.10, 0.15)
#: The paper's ISO grid for the normal dimensions (grasping and lifting experiments).
PAPER_ISO_NORMAL = (0.05, 0.1, 0.25, 0.5, 1.0, 1.5)
# The stacking experiment's ISO grid (Section 3.3.1) starts at zero.
_STACKING_ISO_POSITION = (0.0, 0.005, 0.01, 0.025, 0.05, 0.10)
_STACKING_ISO_NORMAL = (0.0, 0.05, 0.1, 0.25, 0.5, 1.0)


def _check_std(value, name):
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise TypeError(f"{name} must be a real number, got {type(value).__name__}.")
    value = float(value)
    if not np.isfinite(value) or value < 0:
        raise ValueError(f"{name} must be a finite, non-negative standard deviation; got {value}.")
    return value


def build_sigma0(d, sigma_p=0.01, sigma_n=0.1, sigma0=None, n_position_dims=3):
    """Return the diagonal of the hyperparameter covariance ``Sigma0``.

    Parameters
    ----------
    d : int
        Number of features per contact.
    sigma_p : float, default=0.01
        Standard deviation added to the first ``n_position_dims`` dimensions (ISO structure;
        metres when positions are in metres).
    sigma_n : float, default=0.1
        Standard deviation added to the remaining dimensions (normals or forces).
    sigma0 : float or array-like of shape (d,), default=None
        Per-dimension standard deviations (ARD structure). When given it overrides
        ``sigma_p`` and ``sigma_n``; a scalar is used for every dimension.
    n_position_dims : int, default=3
        Number of leading position dimensions. When ``d`` is smaller, all ``d`` dimensions
        are position dimensions (``d = 3`` means positions only).

    Returns
    -------
    ndarray of shape (d,)
        The variances ``diag(Sigma0)``.

    Raises
    ------
    ValueError
        If a standard deviation is negative or not finite, ``sigma0`` does not have ``d``
        entries, or ``n_position_dims`` is negative.

    Examples
    --------
    >>> from skcontact.kernels import build_sigma0
    >>> build_sigma0(6, sigma_p=0.1, sigma_n=1.0).tolist()
    [0.010000000000000002, 0.010000000000000002, 0.010000000000000002, 1.0, 1.0, 1.0]
    >>> build_sigma0(2, sigma0=[0.0, 2.0]).tolist()
    [0.0, 4.0]
    """
    d = int(d)
    if sigma0 is not None:
        s = np.asarray(sigma0, dtype=np.float64)
        if s.ndim == 0:
            s = np.full(d, float(s))
        if s.ndim != 1 or s.shape[0] != d:
            raise ValueError(
                f"sigma0 must have one standard deviation per feature ({d}), got shape "
                f"{np.shape(sigma0)}."
            )
        if not np.all(np.isfinite(s)) or np.any(s < 0):
            raise ValueError(
                f"sigma0 must hold finite, non-negative standard deviations; got {s.tolist()}."
            )
        return s * s
    sp = _check_std(sigma_p, "sigma_p")
    sn = _check_std(sigma_n, "sigma_n")
    if (
        isinstance(n_position_dims, bool)
        or not isinstance(n_position_dims, numbers.Integral)
        or n_position_dims < 0
    ):
        raise ValueError(
            f"n_position_dims must be a non-negative integer, got {n_position_dims!r}."
        )
    n_pos = min(int(n_position_dims), d)
    out = np.full(d, sn * sn)
    out[:n_pos] = sp * sp
    return out


def iso_grid(position_values=None, normal_values=None, *, variant="grasping", prefix=""):
    """Return the paper's ISO hyperparameter grid as a ``GridSearchCV`` parameter grid.

    Parameters
    ----------
    position_values : sequence of float, default=None
        Values of ``sigma_p`` (metres). Defaults to the paper's grid for ``variant``.
    normal_values : sequence of float, default=None
        Values of ``sigma_n``. Defaults to the paper's grid for ``variant``.
    variant : {"grasping", "stacking"}, default="grasping"
        ``"grasping"`` (also used for lifting): ``sigma_p`` in {0.5, 1, 2.5, 5, 10, 15} cm and
        ``sigma_n`` in {0.05, 0.1, 0.25, 0.5, 1.0, 1.5}; ``"stacking"``: ``sigma_p`` in
        {0, 0.5, 1, 2.5, 5, 10} cm and ``sigma_n`` in {0, 0.05, 0.1, 0.25, 0.5, 1.0}.
    prefix : str, default=""
        Prepended to the parameter names, e.g. ``"bhattacharyyakernel__"`` in a pipeline.

    Returns
    -------
    dict
        ``{prefix + "sigma_p": [...], prefix + "sigma_n": [...]}`` (6 x 6 = 36 settings by
        default).

    Examples
    --------
    >>> from skcontact.kernels import iso_grid
    >>> grid = iso_grid(prefix="bhattacharyyakernel__")
    >>> sorted(grid), len(grid["bhattacharyyakernel__sigma_p"])
    (['bhattacharyyakernel__sigma_n', 'bhattacharyyakernel__sigma_p'], 6)
    """
    if variant == "grasping":
        pos, nor = PAPER_ISO_POSITION, PAPER_ISO_NORMAL
    elif variant == "stacking":
        pos, nor = _STACKING_ISO_POSITION, _STACKING_ISO_NORMAL
    else:
        raise ValueError(f"variant must be 'grasping' or 'stacking', got {variant!r}.")
    pos = pos if position_values is None else position_values
    nor = nor if normal_values is None else normal_values
    return {
        prefix + "sigma_p": [_check_std(v, "position value") for v in pos],
        prefix + "sigma_n": [_check_std(v, "normal value") for v in nor],
    }


def ard_grid(position_values=(0.0, 0.1), normal_values=(0.0, 1.0), d=6, n_position_dims=3):
    """Return the paper's ARD grid: every combination of per-dimension standard deviations.

    Each of the first ``n_position_dims`` dimensions takes a value of ``position_values``
    and each remaining dimension a value of ``normal_values`` -- by default {0, 10 cm} and
    {0, 1}, i.e. ``2**6 = 64`` settings for ``d = 6`` (paper, Section 3.3.1).

    Parameters
    ----------
    position_values : sequence of float, default=(0.0, 0.1)
        Candidate standard deviations of each position dimension (metres).
    normal_values : sequence of float, default=(0.0, 1.0)
        Candidate standard deviations of each remaining dimension.
    d : int, default=6
        Number of features per contact.
    n_position_dims : int, default=3
        Number of leading position dimensions (clipped to ``d``).

    Returns
    -------
    list of ndarray of shape (d,)
        The ``sigma0`` settings, usable as ``{"bhattacharyyakernel__sigma0": ard_grid()}``.

    Examples
    --------
    >>> from skcontact.kernels import ard_grid
    >>> grid = ard_grid()
    >>> len(grid), grid[-1].tolist()
    (64, [0.1, 0.1, 0.1, 1.0, 1.0, 1.0])
    """
    d = int(d)
    if d < 1:
        raise ValueError(f"d must be a positive integer, got {d}.")
    n_pos = min(max(int(n_position_dims), 0), d)
    pos = [_check_std(v, "position value") for v in position_values]
    nor = [_check_std(v, "normal value") for v in normal_values]
    choices = [pos] * n_pos + [nor] * (d - n_pos)
    return [np.array(c, dtype=np.float64) for c in itertools.product(*choices)]


def set_moments(X):
    """Mean and biased covariance of every contact set.

    Parameters
    ----------
    X : ContactSets
        Validated contact sets (see :func:`skcontact.utils.check_contact_sets`).

    Returns
    -------
    means : ndarray of shape (n_samples, d)
        ``mu_i``; zero for empty sets.
    covariances : ndarray of shape (n_samples, d, d)
        ``C_i = (1/n_i) sum_k (x_ik - mu_i)(x_ik - mu_i)^T`` (two-pass, exactly symmetric);
        zero for empty and one-contact sets.
    counts : ndarray of shape (n_samples,)
        ``n_i``.

    Examples
    --------
    >>> import numpy as np
    >>> from skcontact import ContactSets
    >>> from skcontact.kernels import set_moments
    >>> mu, C, n = set_moments(ContactSets.from_list([np.array([[0.0], [2.0]])]))
    >>> mu.tolist(), C.tolist(), n.tolist()
    ([[1.0]], [[[1.0]]], [2])
    """
    from ._engine import moments

    means, covs = moments(X.points, X.offsets)
    return means, covs, X.counts
