"""How the kernel learners get their kernel values (layer 0: imports nothing above it).

KernelLogisticRegression, SpectralContactClustering, ContactNystroem and the learned
Gaussian-process classifier all take a ``kernel`` that may be a kernel transformer object
(``fit(X)`` keeps the training samples, ``transform(Y)`` returns ``K(Y, X)``). The three things
they do with such an object live here, once:

* :func:`fit_kernel_gram` -- clone it, fit it on the training samples and return the checked
  training Gram matrix;
* :func:`kernel_rows` -- the checked Gram rows ``K(X, X_train)`` of new samples;
* :func:`inherit_input_tags` -- an estimator whose ``kernel`` is an object accepts what that
  kernel accepts (contact sets, NaN-padded arrays, ...), so it takes the kernel's input tags.

:func:`reject_bool_params` keeps ``True``/``False`` out of integer parameters, which
scikit-learn's ``Interval(numbers.Integral, ...)`` constraint lets through.
"""

from __future__ import annotations

import dataclasses

import numpy as np
from sklearn.base import clone
from sklearn.utils import get_tags
from sklearn.utils._param_validation import InvalidParameterError

from ._estimator import is_kernel

__all__ = ["fit_kernel_gram", "inherit_input_tags", "kernel_rows", "reject_bool_params"]


def _first_non_finite(K):
    i, j = (int(v) for v in np.argwhere(~np.isfinite(K))[0])
    return i, j


def fit_kernel_gram(kernel, X, *, params=None):
    """Fit a clone of a kernel transformer on ``X`` and return it with its training Gram.

    Parameters
    ----------
    kernel : object
        A kernel transformer (``fit`` and ``transform``); it is cloned (deep-copied when it is
        not a scikit-learn estimator), never modified.
    X : object
        The training samples, passed to the kernel unchanged.
    params : dict, optional
        Parameters set on the clone before fitting.

    Returns
    -------
    fitted : object
        The fitted clone.
    K : ndarray of shape (n_train, n_train)
        The training Gram matrix (float64, finite).

    Raises
    ------
    ValueError
        When the kernel returns a non-square matrix, a matrix whose size is not the number of
        samples, or a non-finite value (naming the sample).
    """
    fitted = clone(kernel, safe=False)
    if params:
        fitted.set_params(**params)
    if callable(getattr(fitted, "fit_transform", None)):
        K = fitted.fit_transform(X)
    else:
        K = fitted.fit(X).transform(X)
    K = np.asarray(K, dtype=np.float64)
    name = type(kernel).__name__
    if K.ndim != 2 or K.shape[0] != K.shape[1]:
        raise ValueError(
            f"The kernel object {name} returned an array of shape {K.shape} for the training "
            "data; expected a square Gram matrix."
        )
    try:
        n_samples = len(X)
    except TypeError:  # no length: the Gram matrix defines the number of samples
        n_samples = K.shape[0]
    if K.shape[0] != n_samples:
        raise ValueError(
            f"The kernel object {name} returned a {K.shape} matrix for {n_samples} samples; a "
            "kernel transformer must return the square Gram matrix of its input."
        )
    if not np.isfinite(K).all():
        i, j = _first_non_finite(K)
        raise ValueError(
            f"The kernel object {name} returned a non-finite value for training sample {i}: "
            f"K[{i}, {j}] = {K[i, j]}. Check the kernel's hyperparameters and the input scale."
        )
    return fitted, K


def kernel_rows(fitted, X, n_train, *, first_sample=0):
    """The Gram rows ``K(X, X_train)`` of a fitted kernel transformer, checked.

    Parameters
    ----------
    fitted : object
        A kernel transformer fitted on ``n_train`` samples.
    X : object
        New samples, passed to ``fitted.transform`` unchanged.
    n_train : int
        Number of training samples (columns expected).
    first_sample : int, default=0
        Index of ``X[0]`` in the caller's input (for the error message of a row block).

    Returns
    -------
    K : ndarray of shape (n_samples, n_train)
        Finite float64 Gram rows.

    Raises
    ------
    ValueError
        When the shape is wrong or a value is not finite (naming the sample).
    """
    K = np.asarray(fitted.transform(X), dtype=np.float64)
    name = type(fitted).__name__
    if K.ndim != 2 or K.shape[1] != n_train:
        raise ValueError(
            f"The kernel object {name} returned an array of shape {K.shape}; expected "
            f"(n_samples, {n_train})."
        )
    if not np.isfinite(K).all():
        i, j = _first_non_finite(K)
        raise ValueError(
            f"The kernel object {name} returned a non-finite value for sample "
            f"{first_sample + i}: K[{i}, {j}] = {K[i, j]}. Check the input scale."
        )
    return K


def inherit_input_tags(tags, kernel):
    """Give ``tags`` the input tags of ``kernel`` when it is a kernel object.

    Parameters
    ----------
    tags : sklearn.utils.Tags
        The estimator's tags (modified in place).
    kernel : object
        The estimator's ``kernel`` parameter.

    Returns
    -------
    tags : sklearn.utils.Tags
        ``tags`` with ``input_tags`` copied from the kernel (``pairwise=False``: the estimator
        takes samples, not a Gram matrix). Unchanged when ``kernel`` is not an object or
        declares no scikit-learn tags.
    """
    if not is_kernel(kernel):
        return tags
    try:
        kernel_input = get_tags(kernel).input_tags
    except Exception:  # a duck-typed kernel that is not a scikit-learn estimator
        return tags
    tags.input_tags = dataclasses.replace(kernel_input, pairwise=False)
    return tags


def reject_bool_params(estimator, names):
    """Raise if one of the named integer parameters is a bool.

    Parameters
    ----------
    estimator : object
        The estimator whose parameters are checked.
    names : iterable of str
        Parameter names constrained to integers.

    Raises
    ------
    InvalidParameterError
        (a ``ValueError`` and ``TypeError``) naming the parameter.
    """
    for name in names:
        value = getattr(estimator, name)
        if isinstance(value, (bool, np.bool_)):
            raise InvalidParameterError(
                f"The {name!r} parameter of {type(estimator).__name__} must be an int, got the "
                f"bool {value!r}."
            )
