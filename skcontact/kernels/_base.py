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
  validated :class:`~skcontact.ContactSets` (e.g. means and covariances); any object. It may
  not depend on the constructor parameters: the statistics of a whole dataset, from which
  the Gram cache computes its entries, are computed once per kernel class and reused for
  every hyperparameter setting (and must not be modified by ``_compute_gram``). For the
  training sets it is computed on first use (``fit_statistics_``), for ``transform`` inputs
  once per call, and not at all for calls served from the Gram cache;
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
  used for it;
* ``_parameter_constraints`` -- scikit-learn's declaration of the valid parameter values,
  extending ``SIGMA0_CONSTRAINTS`` / ``COMMON_CONSTRAINTS`` of this module; ``fit`` checks
  them (through ``_fit_context``) whatever the input size, so ``_effective_params`` only
  checks what depends on the data (e.g. the length of ``sigma0`` against ``d``).

Optional:

* a ``dtype`` parameter (``numpy.float64`` or ``numpy.float32``): the dtype of the returned
  kernel matrices. Values are always computed in float64 and cast block by block, so a
  float32 result equals the float64 result cast. Without the parameter, float64;
* the class attribute ``_native_dtype = True`` when ``_compute_gram`` accepts a keyword
  ``dtype`` and returns that dtype itself (bounded temporaries); otherwise the base computes
  float32 matrices from float64 row blocks.

The base declares the kernel's :class:`~skcontact._estimator.ContactTags`
(``__skcontact_tags__``: ``set_kernel=True``, ``exact_pairs`` from ``_exact_pairs``; override
it when values depend on the training sets, as ``ContactMomentsKernel`` does) and provides
the public :meth:`_SetKernelBase.pairwise` (values with the current hyperparameters, no fit,
no cache); a kernel whose ``effective_params_`` depend on the training sets overrides
``_pairwise_params``.

Everything else -- input validation, fitted attributes, tags, the cache across folds and
hyperparameter settings, pickling without the cache, memory-bounded row blocks -- comes from
the base. ``transform`` works on row blocks of ``X`` whose float64 temporaries stay below
scikit-learn's ``working_memory`` (:func:`sklearn.config_context`, 1024 MiB by default);
because values are deterministic per pair, blocking never changes a result.
"""

from __future__ import annotations

import dataclasses
import numbers
from typing import ClassVar

import numpy as np
from sklearn.base import BaseEstimator, TransformerMixin, _fit_context
from sklearn.utils._param_validation import Interval
from sklearn.utils._tags import InputTags
from sklearn.utils.validation import check_is_fitted

from .._cache import GRAM_CACHE, SET_STATISTICS
from .._contact_sets import ContactSets, check_contact_sets
from .._estimator import CachedParamNamesMixin, ContactTags
from ._blocks import rows_per_block
from ._compose import KernelOperatorsMixin
from ._engine import take_rows_cols
from ._gaussian import build_sigma0

__all__ = ["ContactInputTags"]

# Parameters that every set kernel of the library validates alike (scikit-learn's convention:
# checked at fit, whatever the input size). Standard deviations and variances are finite.
_NONNEGATIVE = Interval(numbers.Real, 0, np.inf, closed="left")
N_JOBS_CONSTRAINT = [
    Interval(numbers.Integral, None, -1, closed="right"),
    Interval(numbers.Integral, 1, None, closed="left"),
    None,
]
SIGMA0_CONSTRAINTS = {
    "sigma_p": [_NONNEGATIVE],
    "sigma_n": [_NONNEGATIVE],
    "sigma0": ["array-like", _NONNEGATIVE, None],
    "n_position_dims": [Interval(numbers.Integral, 0, None, closed="left")],
}
COMMON_CONSTRAINTS = {
    "n_jobs": N_JOBS_CONSTRAINT,
    "cache": ["boolean"],
    # Resolved (and refused unless float64 or float32) by _output_dtype, which accepts every
    # spelling numpy does (np.float32, "float32", np.dtype("float32")).
    "dtype": "no_validation",
}


def _read_only(stats):
    """Mark the arrays of shared statistics (an array or a tuple of arrays) read-only."""
    for array in stats if isinstance(stats, tuple) else (stats,):
        if isinstance(array, np.ndarray):
            array.setflags(write=False)
    return stats


# Compute the Gram matrix of a whole dataset (to slice folds from it) right away when it has
# at most this many times the kernel values of the current request; otherwise only once the
# values requested for the same dataset and setting add up to its size.
_ROOT_GRAM_FACTOR = 4.0

# A kernel's _compute_gram may hold a few temporaries the size of its result (the NEL kernel:
# raw sums, normalised values, a transposed recomputation); row blocks are sized so that this
# many float64 arrays of a block fit scikit-learn's ``working_memory``.
_TEMPORARIES = 4
_F64 = np.dtype(np.float64)
_F32 = np.dtype(np.float32)


@dataclasses.dataclass(slots=True)
class ContactInputTags(InputTags):
    """Input tags of estimators that take contact sets.

    ``contact_sets=True`` says that ``X`` is a :class:`~skcontact.ContactSets`, a list of
    ``(n_i, d)`` arrays or a NaN-padded ``(n_samples, max_n, d)`` array, not a 2-D matrix.
    """

    contact_sets: bool = True


# Parameter settings of set kernels that passed scikit-learn's validation (see
# _SetKernelBase._validate_params); bounded, and only ever holds hashable settings.
_VALID_SETTINGS = {}

# Tags are built several times per fit inside GridSearchCV; look the field names up once.
_INPUT_TAG_FIELDS = tuple(f.name for f in dataclasses.fields(InputTags))


def contact_input_tags(tags):
    """Replace ``tags.input_tags`` by :class:`ContactInputTags` for contact-set input."""
    fields = {name: getattr(tags.input_tags, name) for name in _INPUT_TAG_FIELDS}
    fields.update(two_d_array=False, three_d_array=True, pairwise=False, allow_nan=False)
    tags.input_tags = ContactInputTags(**fields, contact_sets=True)
    return tags


class _SetKernelBase(KernelOperatorsMixin, TransformerMixin, CachedParamNamesMixin, BaseEstimator):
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

    # Subclasses extend this with their own parameters (see SIGMA0_CONSTRAINTS).
    _parameter_constraints: ClassVar[dict] = dict(COMMON_CONSTRAINTS)

    def _validate_params(self):
        """scikit-learn's parameter validation, remembered for hashable parameter values.

        A grid search fits a kernel hundreds of times with a few settings; validating the
        same values again costs about as much as slicing a cached Gram block, so settings
        that passed once (keyed by class, names, types and values) are not checked again.
        Unhashable values (e.g. a ``sigma0`` list) are validated every time.
        """
        try:
            key = (
                type(self),
                tuple((k, type(v), v) for k, v in self.get_params(deep=False).items()),
            )
            known = key in _VALID_SETTINGS
        except TypeError:
            key, known = None, False
        if known:
            return
        super()._validate_params()
        if key is not None:
            if len(_VALID_SETTINGS) >= 4096:
                _VALID_SETTINGS.clear()
            _VALID_SETTINGS[key] = True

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

    # Whether _compute_gram accepts ``dtype=`` and returns that dtype (see the module docstring).
    _native_dtype = False

    def _output_dtype(self):
        """The validated ``dtype`` parameter (float64 when the kernel has none)."""
        dtype = getattr(self, "dtype", np.float64)
        # The common spellings, resolved without numpy's parsing (transform calls this once
        # per call, and a control loop calls transform for one set at a time).
        if dtype is np.float64:
            return _F64
        if dtype is np.float32:
            return _F32
        try:
            resolved = None if dtype is None else np.dtype(dtype)
        except TypeError:
            resolved = None
        if resolved is None or resolved.name not in ("float64", "float32"):
            raise ValueError(f"dtype must be numpy.float64 or numpy.float32, got {dtype!r}.")
        return resolved

    def _cache_enabled(self):
        return self._exact_pairs and bool(getattr(self, "cache", True)) and GRAM_CACHE.max_bytes > 0

    @property
    def fit_statistics_(self):
        """``_set_statistics(X_fit_)``, computed on first use."""
        if not hasattr(self, "X_fit_"):
            check_is_fitted(self, "X_fit_")  # raises NotFittedError
        stats = getattr(self, "_cache_fit_statistics", None)
        if stats is None:
            stats = self._set_statistics(self.X_fit_)
            self._cache_fit_statistics = stats
        return stats

    @fit_statistics_.setter
    def fit_statistics_(self, value):
        self._cache_fit_statistics = value

    # ------------------------------------------------------------------ estimator API
    @_fit_context(prefer_skip_nested_validation=True)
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
        self._output_dtype()
        self.n_contact_features_ = d
        self.X_fit_ = X
        # Statistics of the training sets are computed when first needed: folds served from
        # the Gram cache never need them.
        self._cache_fit_statistics = None
        self._cache_prepared_fit = None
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
        if not hasattr(self, "X_fit_"):
            check_is_fitted(self, "X_fit_")  # raises NotFittedError
        X = check_contact_sets(X, n_features=self.n_contact_features_)
        if len(X) == 0:
            return np.empty((0, len(self.X_fit_)), dtype=self._output_dtype())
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

    def pairwise(self, X, Y=None):
        """Kernel values ``K(X, Y)`` with the current hyperparameters (no fit, no cache).

        Equal, bit for bit, to ``clone(self).fit(Y).transform(X)`` (``fit_transform(X)`` when
        ``Y`` is None), without storing anything on the kernel or in the caches. Kernels whose
        values depend on the training sets (e.g. a standardisation fitted on them) take them
        from ``Y``.

        Parameters
        ----------
        X : ContactSets, list of (n_i, d) arrays, or NaN-padded (n_samples, max_n, d) array
            Left contact sets.
        Y : same types as X, default=None
            Right contact sets (the "training" side); ``None`` means ``X`` (the symmetric
            Gram matrix).

        Returns
        -------
        K : ndarray of shape (n_samples_X, n_samples_Y)
            ``K[a, b] = k(X[a], Y[b])``, in the kernel's ``dtype``.

        Examples
        --------
        >>> import numpy as np
        >>> from skcontact.kernels import BhattacharyyaKernel
        >>> X = [np.zeros((1, 2)), np.array([[0.0, 0.0], [1.0, 0.0]])]
        >>> BhattacharyyaKernel(sigma0=[1.0, 1.0]).pairwise(X).round(3)
        array([[1.  , 0.97],
               [0.97, 1.  ]])
        """
        self._validate_params()
        X = check_contact_sets(X)
        if Y is None:
            Y_sets = X
        else:
            Y_sets = check_contact_sets(Y, n_features=X.n_features if len(X) else None, name="Y")
        dtype = self._output_dtype()
        if len(X) == 0 or len(Y_sets) == 0:
            return np.empty((len(X), len(Y_sets)), dtype=dtype)
        if Y_sets.n_features != X.n_features:
            raise ValueError(
                f"Y has contacts with {Y_sets.n_features} features, X with {X.n_features}; "
                "they must agree."
            )
        stats_Y = self._set_statistics(Y_sets)
        params = self._pairwise_params(stats_Y, X.n_features)
        stats_X = stats_Y if Y is None else self._set_statistics(X)
        return self._gram_with(stats_X, None if Y is None else stats_Y, params, dtype)

    def _pairwise_params(self, stats_Y, d):
        """The ``_effective_params`` a fit on the sets of ``stats_Y`` would give."""
        return self._effective_params(d)

    def __skcontact_tags__(self):
        """Declared behaviour: a set kernel, exact per pair when ``_exact_pairs`` says so.

        Returns
        -------
        tags : ContactTags
            ``set_kernel=True`` and ``exact_pairs``.
        """
        return ContactTags(set_kernel=True, exact_pairs=bool(self._exact_pairs))

    # ------------------------------------------------------------------ computation
    def _gram(self, stats_X, stats_Y, dtype):
        """``_compute_gram`` with the fitted parameters in ``dtype``."""
        return self._gram_with(stats_X, stats_Y, self.effective_params_, dtype)

    def _gram_with(self, stats_X, stats_Y, params, dtype):
        """``_compute_gram`` in ``dtype`` (natively, or computed in float64 and cast)."""
        if self._native_dtype:
            return self._compute_gram(stats_X, stats_Y, params, n_jobs=self.n_jobs, dtype=dtype)
        K = self._compute_gram(stats_X, stats_Y, params, n_jobs=self.n_jobs)
        return K if K.dtype == dtype else K.astype(dtype)

    def _direct(self, X, symmetric, dtype=np.float64):
        dtype = np.dtype(dtype)
        if symmetric:
            if dtype == np.float64 or self._native_dtype or not self._exact_pairs:
                return self._gram(self.fit_statistics_, None, dtype)
            return self._blocked_symmetric(self.X_fit_, dtype)
        n_x, n_t = len(X), len(self.X_fit_)
        block = rows_per_block(_TEMPORARIES * 8 * n_t, n_x)
        if block >= n_x or not self._exact_pairs:
            return self._gram(self._set_statistics(X), self.fit_statistics_, dtype)
        # Row blocks whose float64 temporaries (up to _TEMPORARIES arrays of the block's size,
        # e.g. raw sums and normalised values) stay below ``working_memory``. Values are
        # deterministic per pair, so the result equals the one-block computation exactly.
        fit_stats = self.fit_statistics_
        out = np.empty((n_x, n_t), dtype=dtype)
        for r0 in range(0, n_x, block):
            r1 = min(r0 + block, n_x)
            stats = self._set_statistics(X.take(np.arange(r0, r1)))
            out[r0:r1] = self._gram(stats, fit_stats, dtype if self._native_dtype else _F64)
        return out

    def _blocked_symmetric(self, X, dtype):
        """Symmetric Gram in ``dtype`` from float64 blocks ``K(X[r0:r1], X[r0:])``.

        Exact-pair kernels give cross blocks of views of one dataset equal to the slices of
        the symmetric Gram, so the blocks assemble to the float64 Gram cast to ``dtype``.
        Blocks are narrow (at most ``n / 32`` rows or 64) so that the diagonal sub-blocks,
        evaluated in full, add little work.
        """
        n = len(X)
        block = min(rows_per_block(_TEMPORARIES * 8 * n, n), max(64, -(-n // 32)))
        out = np.empty((n, n), dtype=dtype)
        for r0 in range(0, n, block):
            r1 = min(r0 + block, n)
            rows = self._set_statistics(X.take(np.arange(r0, r1)))
            cols = self._set_statistics(X.take(np.arange(r0, n)))
            K = self._gram(rows, cols, _F64)
            out[r0:r1, r0:] = K
            out[r1:, r0:r1] = K[:, r1 - r0 :].T
        return out

    def _root_statistics(self, root):
        """``_set_statistics(root)``, kept in the cache layer for the other settings of a search.

        Statistics do not depend on the hyperparameters, so a grid search over a dataset
        computes them once per kernel class, not once per setting. They live in
        :data:`skcontact._cache.SET_STATISTICS`, keyed weakly by the root (freed with the
        dataset, never written into it nor pickled), and are recomputed after
        :func:`~skcontact.kernels.clear_cache`.
        """
        key = (type(self).__module__, type(self).__qualname__)
        generation = SET_STATISTICS.generation
        stats = SET_STATISTICS.get(root, key)
        if stats is not None:
            return stats
        stats = _read_only(self._set_statistics(root))
        SET_STATISTICS.put(root, key, stats, generation)
        return stats

    @staticmethod
    def _slice_root(K_root, rows, cols, dtype):
        if dtype == np.float64:
            return take_rows_cols(K_root, rows, cols)
        out = np.empty((rows.size, cols.size), dtype=dtype)
        block = rows_per_block(8 * max(cols.size, 1), rows.size)
        for r0 in range(0, rows.size, block):
            out[r0 : r0 + block] = take_rows_cols(K_root, rows[r0 : r0 + block], cols)
        return out

    def _kernel_matrix(self, X, symmetric):
        dtype = self._output_dtype()
        train = self.X_fit_
        if not (self._cache_enabled() and X.source == train.source):
            return self._direct(X, symmetric, dtype)
        root = X.root
        if len(root) != len(train.root) or root.n_features != train.n_features:
            return self._direct(X, symmetric, dtype)
        n_root = len(root)
        root_bytes = 8 * n_root * n_root
        if root_bytes > GRAM_CACHE.max_bytes:
            return self._direct(X, symmetric, dtype)
        key = (root.source, type(self).__module__, type(self).__qualname__, self.effective_params_)
        K_root = GRAM_CACHE.get(key)
        if K_root is None:
            n_x, n_t = len(X), len(train)
            requested = n_x * (n_x + 1) // 2 if symmetric else n_x * n_t
            root_pairs = n_root * (n_root + 1) // 2
            demand = GRAM_CACHE.add_demand(key, requested)
            if root_pairs > _ROOT_GRAM_FACTOR * requested and demand < root_pairs:
                return self._direct(X, symmetric, dtype)
            root_stats = self._root_statistics(root)
            K_root = self._compute_gram(
                root_stats, None, self.effective_params_, n_jobs=self.n_jobs
            )
            K_root.setflags(write=False)
            GRAM_CACHE.put(key, K_root)
        return self._slice_root(K_root, X.root_rows, train.root_rows, dtype)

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
