"""Shared scikit-learn plumbing of the library's estimators (layer 0: imports nothing of ours).

* :class:`CachedParamNamesMixin` -- constructor parameter names looked up once per class.
* :class:`ContactTags` / :func:`get_contact_tags` -- what a skcontact transformer declares
  about its output, so that search shortcuts (``skcontact.model_selection``) and other
  estimators rely on a declared tag instead of ``isinstance`` tests and private hooks. An
  estimator declares its tags by defining ``__skcontact_tags__(self) -> ContactTags``
  (computed from its current parameters, never frozen in ``__init__``).
* :func:`is_kernel` -- the one test for "this parameter value is a kernel transformer object".
"""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["CachedParamNamesMixin", "ContactTags", "get_contact_tags", "is_kernel"]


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


@dataclass(frozen=True)
class ContactTags:
    """Declared behaviour of a skcontact transformer, read by :func:`get_contact_tags`.

    Parameters
    ----------
    set_kernel : bool, default=False
        A kernel between contact sets: ``fit(X)`` keeps the training sets and
        ``transform(Y)`` returns the Gram rows ``K(Y, X)``.
    exact_pairs : bool, default=False
        Every Gram value depends only on its pair of inputs and is bitwise deterministic and
        symmetric, so ``fit(X[a]).transform(X[b])`` equals ``fit_transform(X)[b][:, a]``
        exactly and a search may compute one Gram matrix and slice it for every fold.
    rowwise : bool, default=False
        Output row ``i`` depends only on input row ``i`` and on the parameters, not on the
        rows seen in ``fit`` (a bag of contacts with a given dictionary), so a search may
        transform the whole dataset once.
    feature_kernel : bool, default=False
        A kernel on fixed-length feature rows (e.g. exponential chi-squared on bag-of-contacts
        features) with ``exact_pairs`` semantics on those rows.
    """

    set_kernel: bool = False
    exact_pairs: bool = False
    rowwise: bool = False
    feature_kernel: bool = False


def get_contact_tags(estimator):
    """The :class:`ContactTags` an estimator declares (all False when it declares none).

    Parameters
    ----------
    estimator : object
        Any estimator; skcontact's declare their tags with ``__skcontact_tags__``.

    Returns
    -------
    tags : ContactTags
        The declared tags.

    Examples
    --------
    >>> from sklearn.preprocessing import StandardScaler
    >>> from skcontact._estimator import get_contact_tags
    >>> get_contact_tags(StandardScaler()).set_kernel
    False
    """
    declare = getattr(estimator, "__skcontact_tags__", None)
    if isinstance(estimator, type) or not callable(declare):
        return ContactTags()
    return declare()


def is_kernel(value):
    """Whether ``value`` is a kernel transformer object (fit + transform), not a string or class.

    Parameters
    ----------
    value : object
        A ``kernel`` parameter value.

    Returns
    -------
    is_kernel : bool
        True for an estimator instance with callable ``fit`` and ``transform``.
    """
    return (
        not isinstance(value, (str, type))
        and callable(getattr(value, "fit", None))
        and callable(getattr(value, "transform", None))
    )
