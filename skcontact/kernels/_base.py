"""Shared machinery of the contact-set kernel transformers (fit / transform / cache).

How to subclass :class:`_SetKernelBase`
---------------------------------------
A kernel between contact sets is a transformer: ``fit(X)`` remembers the training sets,
``transform(X)`` returns ``K(X, X_train)`` of shape ``(n_samples, n_train)`` and
``fit_transform(X)`` the symmetric Gram matrix ``K(X, X)``. A subclass provides

* ``__init__`` storing its parameters only (scikit-learn rule). The base expects the
  attributes ``sigma_p``, ``sigma_n``, ``sigma0``, ``n_position_dims`` (used by
  :meth:`_sigma0_diag`), ``n_jobs`` and ``cache`` (bool: may the shared Gram cache be used);
* ``_set_statistics(self, X)`` -- hyperparameter-independent per-set statistics of a
  validated :class:`~skcontact.ContactSets` (e.g. means and covariances); any object. For
  the training sets it is computed on first use (``fit_statistics_``), for ``transform``
  inputs once per call, and not at all for calls served from the Gram cache;
* ``_effective_params(self, d)`` -- validates the hyperparameters for ``d`` features per
  contact and returns a hashable tuple of everything the kernel *values* depend on (not
  ``n_jobs``/``cache``). It is the cache key and is passed back to ``_compute_gram``. Raise
  ``ValueError`` for invalid values; it is called in ``fit``;
* ``_compute_gram(self, stats_X, stats_Y, params, *, n_jobs)`` -- the kernel matrix between
  two statistics objects; ``stats_Y is None`` means the symmetric Gram of ``stats_X``. It
  must be deterministic per pair -- a value may not depend on the other sets in the call or
  on the pair's position -- and exactly symmetric (``k(a, b)`` and ``k(b, a)`` bit for bit
  equal, e.g. by evaluating every pair in a canonical order), so that slices of a cached
  Gram of the whole dataset equal direct computations exactly. A subclass that cannot
  guarantee this sets the class attribute ``_exact_pairs = False``; the cache is then not
  used for it.

Everything else -- input validation, fitted attributes, tags, the cache across folds and
hyperparameter settings, pickling without the cache -- comes from the base.
"""

from __future__ import annotations

import dataclasses

import numpy as np
from sklearn.base import BaseEstimator, TransformerMixin
from sklearn.utils._tags import InputTags
from sklearn.utils.validation import check_is_fitted

from .._contact_sets import ContactSets, check_contact_sets
from ._cache import GRAM_CACHE
from ._engine import take_rows_cols
from ._gaussian import build_sigma0

__all__ = ["ContactInputTags"]

# Compute the Gram matrix of a whole dataset (to slice folds from it) right away when it has
# at most this many times the kernel values of the current request; otherwise only once the
# values requested for the same dataset and setting add up to its size.
_ROOT_GRAM_FACTOR = 4.0


@dataclasses.dataclass(slots=True)
class ContactInputTags(InputTags):
    """Input tags of estimators that take contact sets.

    ``contact_sets=True`` says that ``X`` is a :class:`~skcontact.ContactSets`, a list of
    ``(n_i, d)`` arrays or a NaN-padded ``(n_samples, max_n, d)`` array, not a 2-D matrix.
    """

    contact_sets: bool = True


def contact_input_tags(tags):
    """Replace ``tags.input_tags`` by :class:`ContactInputTags` for contact-set input."""
    fields = {f.name: getattr(tags.input_tags, f.name) for f in dataclasses.fields(InputTags)}
    fields.update(two_d_array=False, three_d_array=True, pairwise=False, allow_nan=False)
    tags.input_tags = ContactInputTags(**fields, contact_sets=True)
    return tags


class _SetKernelBase(TransformerMixin, BaseEstimator):
    """Base class of the kernels between contact sets (see the module docstring).

    Attributes (after ``fit``)
    --------------------------
    X_fit_ : ContactSets
        The training sets.
    fit_statistics_ : object
        ``_set_statistics(X_fit_)``.
    effective_params_ : tuple
        ``_effective_params(d)`` at fit time (the transform uses these).
    n_contact_features_ : int
        Number of features per contact ``d``.
    """

    # ------------------------------------------------------------------ subclass hooks
    def _set_statistics(self, X):
        raise TypeError(f"{type(self).__name__} must implement _set_statistics.")

    def _effective_params(self, d):
        raise TypeError(f"{type(self).__name__} must implement _effective_params.")

    def _compute_gram(self, stats_X, stats_Y, params, *, n_jobs):
        raise TypeError(f"{type(self).__name__} must implement _compute_gram.")

    # ------------------------------------------------------------------ helpers
    def _sigma0_diag(self, d):
        """Diagonal of Sigma0 (variances) from ``sigma_p``/``sigma_n``/``sigma0``."""
        return build_sigma0(d, self.sigma_p, self.sigma_n, self.sigma0, self.n_position_dims)

    # Whether _compute_gram is bitwise deterministic per pair and exactly symmetric (see the
    # module docstring); the Gram cache is used only then.
    _exact_pairs = True

    def _cache_enabled(self):
        return self._exact_pairs and bool(getattr(self, "cache", True)) and GRAM_CACHE.max_bytes > 0

    @property
    def fit_statistics_(self):
        """``_set_statistics(X_fit_)``, computed on first use."""
        check_is_fitted(self, "X_fit_")
        stats = getattr(self, "_cache_fit_statistics", None)
        if stats is None:
            stats = self._set_statistics(self.X_fit_)
            self._cache_fit_statistics = stats
        return stats

    @fit_statistics_.setter
    def fit_statistics_(self, value):
        self._cache_fit_statistics = value

    # ------------------------------------------------------------------ estimator API
    def fit(self, X, y=None):
        """Remember the training sets and their statistics.

        Parameters
        ----------
        X : ContactSets, list of (n_i, d) arrays, or NaN-padded (n_samples, max_n, d) array
            Training contact sets.
        y : None
            Ignored.

        Returns
        -------
        self : object
            The fitted kernel.
        """
        X = check_contact_sets(X, ensure_non_empty=True)
        d = X.n_features
        self.effective_params_ = self._effective_params(d)
        self.n_contact_features_ = d
        self.X_fit_ = X
        # Statistics of the training sets are computed when first needed: folds served from
        # the Gram cache never need them.
        self._cache_fit_statistics = None
        return self

    def transform(self, X):
        """Kernel values between ``X`` and the training sets.

        Parameters
        ----------
        X : ContactSets, list of (n_i, d) arrays, or NaN-padded (n_samples, max_n, d) array
            Contact sets with as many features per contact as the training sets.

        Returns
        -------
        K : ndarray of shape (n_samples, n_train)
            ``K[a, b] = k(X[a], X_train[b])``.
        """
        check_is_fitted(self, "X_fit_")
        X = check_contact_sets(X, n_features=self.n_contact_features_)
        if len(X) == 0:
            return np.empty((0, len(self.X_fit_)))
        if X.n_features != self.n_contact_features_:
            raise ValueError(
                f"X has contacts with {X.n_features} features, but the kernel was fitted on "
                f"{self.n_contact_features_}."
            )
        return self._kernel_matrix(X, symmetric=X is self.X_fit_)

    def fit_transform(self, X, y=None):
        """Fit on ``X`` and return its symmetric Gram matrix ``K(X, X)``.

        Parameters
        ----------
        X : ContactSets, list of (n_i, d) arrays, or NaN-padded (n_samples, max_n, d) array
            Training contact sets.
        y : None
            Ignored.

        Returns
        -------
        K : ndarray of shape (n_samples, n_samples)
            The Gram matrix (exactly symmetric, ones on the diagonal for normalised kernels).
        """
        self.fit(X, y)
        return self._kernel_matrix(self.X_fit_, symmetric=True)

    # ------------------------------------------------------------------ computation
    def _direct(self, X, symmetric):
        params = self.effective_params_
        if symmetric:
            return self._compute_gram(self.fit_statistics_, None, params, n_jobs=self.n_jobs)
        stats = self._set_statistics(X)
        return self._compute_gram(stats, self.fit_statistics_, params, n_jobs=self.n_jobs)

    def _kernel_matrix(self, X, symmetric):
        train = self.X_fit_
        if not (self._cache_enabled() and X.source == train.source):
            return self._direct(X, symmetric)
        root = X.root
        if len(root) != len(train.root) or root.n_features != train.n_features:
            return self._direct(X, symmetric)
        n_root = len(root)
        root_bytes = 8 * n_root * n_root
        if root_bytes > GRAM_CACHE.max_bytes:
            return self._direct(X, symmetric)
        key = (root.source, type(self).__module__, type(self).__qualname__, self.effective_params_)
        K_root = GRAM_CACHE.get(key)
        if K_root is None:
            n_x, n_t = len(X), len(train)
            requested = n_x * (n_x + 1) // 2 if symmetric else n_x * n_t
            root_pairs = n_root * (n_root + 1) // 2
            demand = GRAM_CACHE.add_demand(key, requested)
            if root_pairs > _ROOT_GRAM_FACTOR * requested and demand < root_pairs:
                return self._direct(X, symmetric)
            root_stats = self._set_statistics(root)
            K_root = self._compute_gram(
                root_stats, None, self.effective_params_, n_jobs=self.n_jobs
            )
            K_root.setflags(write=False)
            GRAM_CACHE.put(key, K_root)
        return take_rows_cols(K_root, X.root_rows, train.root_rows)

    # ------------------------------------------------------------------ sklearn plumbing
    def __sklearn_tags__(self):
        tags = super().__sklearn_tags__()
        tags.requires_fit = True
        tags.transformer_tags.preserves_dtype = ["float64"]
        return contact_input_tags(tags)

    def __getstate__(self):
        state = super().__getstate__()
        state = dict(state)
        # Never pickle caches; detach a training view from its (possibly large) root so the
        # pickle holds the training sets only. The copy gets a fresh source token, so an
        # unpickled kernel does not slice Gram matrices of a dataset it no longer knows.
        for key in [k for k in state if k.startswith("_cache")]:
            del state[key]
        X = state.get("X_fit_")
        if isinstance(X, ContactSets) and X.is_view:
            state["X_fit_"] = ContactSets(X.points, X.offsets, metadata=dict(X.metadata))
        return state
