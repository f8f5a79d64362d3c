"""Shared scikit-learn plumbing of the library's estimators."""

from __future__ import annotations

__all__ = ["CachedParamNamesMixin"]


class CachedParamNamesMixin:
    """Look up an estimator class's constructor parameter names once, not on every call.

    scikit-learn inspects the signature of ``__init__`` on every ``get_params``, and
    ``GridSearchCV``'s bookkeeping (``clone``, ``set_params``, tags) makes about a dozen such
    calls per fit for every step of a pipeline. The names of a class never change, so they
    are computed once per class (each subclass gets its own). Place the mixin before
    :class:`sklearn.base.BaseEstimator` in the bases.
    """

    @classmethod
    def _get_param_names(cls):
        names = cls.__dict__.get("_param_names")
        if names is None:
            names = tuple(super()._get_param_names())
            cls._param_names = names
        return list(names)
