"""Kernel algebra on contact-set kernel transformers: products, sums and scaled kernels.

Positive semi-definite kernels are closed under elementwise products (Schur product theorem),
sums and multiplication by non-negative constants, so basic contact kernels can be combined
into kernels over several contact sets or extra information (Kroemer et al., 2018,
Section 2.3; Schoelkopf and Smola, 2001). The composites here are transformers like their
parts: ``fit(X)`` fits (clones of) both parts on ``X``, ``transform(X)`` returns the
elementwise product or sum of the parts' ``K(X, X_train)``. ``X`` is handed to the parts
unchanged, so views of one dataset keep their provenance and every part slices its own
cached Gram matrix across folds and hyperparameter settings.

Parameters of the parts are nested as in scikit-learn's Gaussian-process kernels:
``ProductKernel(k1, k2)`` exposes ``k1__sigma_p``, ``k2__gamma``, ... to ``get_params``,
``set_params``, :func:`~sklearn.base.clone` and
:class:`~sklearn.model_selection.GridSearchCV`. :class:`KernelOperatorsMixin` provides the
operators ``k1 * k2``, ``k1 + k2``, ``2.0 * k1`` and ``k1 + 0.5``.
"""

from __future__ import annotations

import numbers
from typing import ClassVar

import numpy as np
from sklearn.base import BaseEstimator, TransformerMixin, _fit_context, clone
from sklearn.utils import get_tags
from sklearn.utils._param_validation import HasMethods, Interval
from sklearn.utils.validation import _num_samples, check_is_fitted

from .._estimator import CachedParamNamesMixin, ContactTags, get_contact_tags, is_kernel

__all__ = [
    "ConstantKernel",
    "KernelOperatorsMixin",
    "ProductKernel",
    "ScaledKernel",
    "SumKernel",
]


def _is_scalar(value):
    return isinstance(value, numbers.Real) and not isinstance(value, bool)


# A finite, non-negative weight or constant (a negative one would break positive
# semi-definiteness).
_WEIGHT = [Interval(numbers.Real, 0, np.inf, closed="left")]
_KERNEL = [HasMethods(["fit", "transform"])]


def _check_part(kernel, name):
    # HasMethods accepts a class with fit/transform too; refuse it with a clear message.
    if isinstance(kernel, type):
        raise TypeError(f"{name} must be a kernel instance, got the class {kernel.__name__}.")
    if not is_kernel(kernel):
        raise TypeError(
            f"{name} must be a kernel transformer with fit(X) and transform(X) returning Gram "
            f"rows; got {type(kernel).__name__}."
        )


def combined_contact_tags(parts):
    """The :class:`~skcontact._estimator.ContactTags` of a combination of kernels.

    A product, sum or scaling of kernels is a set kernel, exact per pair, when every part
    is: its values are elementwise combinations of the parts' values.
    """
    tags = [get_contact_tags(part) for part in parts]
    set_kernel = bool(tags) and all(t.set_kernel for t in tags)
    return ContactTags(
        set_kernel=set_kernel, exact_pairs=set_kernel and all(t.exact_pairs for t in tags)
    )


def _fit_gram(kernel, X):
    """Fit ``kernel`` on ``X`` and return its training Gram matrix as a float array."""
    if hasattr(kernel, "fit_transform"):
        K = kernel.fit_transform(X)
    else:
        K = kernel.fit(X).transform(X)
    return np.asarray(K, dtype=np.float64)


def _check_shapes(K1, K2, owner):
    if K1.shape != K2.shape:
        raise ValueError(
            f"{owner}: the parts returned kernel matrices of different shapes {K1.shape} and "
            f"{K2.shape}."
        )


def _input_tags_from(tags, kernel):
    try:
        part = get_tags(kernel)
    except Exception:  # not a scikit-learn estimator: keep the defaults
        return tags
    tags.input_tags = part.input_tags
    return tags


class KernelOperatorsMixin:
    """Operators ``*`` and ``+`` for kernel transformers.

    ``k1 * k2`` is :class:`ProductKernel` ``(k1, k2)``, ``k1 + k2`` is :class:`SumKernel`
    ``(k1, k2)``, ``w * k`` and ``k * w`` for a real ``w >= 0`` are :class:`ScaledKernel`
    ``(k, weight=w)``, and ``k + c`` / ``c + k`` add a :class:`ConstantKernel` ``(c)``
    (``0 + k`` is ``k`` itself, so that ``sum([k1, k2])`` works). The other operand may be
    any kernel transformer (an object with ``fit`` and ``transform`` returning Gram rows).

    Examples
    --------
    >>> from skcontact.kernels import BhattacharyyaKernel
    >>> from skcontact.kernels import ContactCountKernel
    >>> k = 2.0 * ContactCountKernel(gamma=0.5) * BhattacharyyaKernel(sigma_p=0.02)
    >>> type(k).__name__, k.get_params()["k1__weight"], k.get_params()["k2__sigma_p"]
    ('ProductKernel', 2.0, 0.02)
    """

    def __mul__(self, other):
        if _is_scalar(other):
            return ScaledKernel(self, weight=other)
        if is_kernel(other):
            return ProductKernel(self, other)
        return NotImplemented

    def __rmul__(self, other):
        if _is_scalar(other):
            return ScaledKernel(self, weight=other)
        if is_kernel(other):
            return ProductKernel(other, self)
        return NotImplemented

    def __add__(self, other):
        if _is_scalar(other):
            return SumKernel(self, ConstantKernel(value=other))
        if is_kernel(other):
            return SumKernel(self, other)
        return NotImplemented

    def __radd__(self, other):
        if _is_scalar(other):
            if other == 0:
                return self
            return SumKernel(ConstantKernel(value=other), self)
        if is_kernel(other):
            return SumKernel(other, self)
        return NotImplemented


class ConstantKernel(KernelOperatorsMixin, TransformerMixin, CachedParamNamesMixin, BaseEstimator):
    """Constant kernel ``k(X_i, X_j) = value`` for any samples.

    Added to another kernel it acts like a bias term (``k + c``). It accepts any input with
    a length (contact sets, multi-channel samples, arrays).

    Parameters
    ----------
    value : float, default=1.0
        The kernel value (finite, non-negative).

    Attributes
    ----------
    n_fit_ : int
        Number of training samples.
    value_ : float
        The validated value.

    Examples
    --------
    >>> import numpy as np
    >>> from skcontact.kernels import ConstantKernel
    >>> ConstantKernel(0.5).fit([np.zeros((1, 3))] * 2).transform([np.zeros((2, 3))])
    array([[0.5, 0.5]])
    """

    _parameter_constraints: ClassVar[dict] = {"value": _WEIGHT}

    def __init__(self, value=1.0):
        self.value = value

    def __skcontact_tags__(self):
        """Declared behaviour: a kernel, exact per pair (every value is ``value``).

        Returns
        -------
        tags : ContactTags
            ``set_kernel=True``, ``exact_pairs=True``.
        """
        return ContactTags(set_kernel=True, exact_pairs=True)

    @_fit_context(prefer_skip_nested_validation=True)
    def fit(self, X, y=None):
        """Remember the number of training samples.

        Parameters
        ----------
        X : sized object
            Training samples (only their number is used).
        y : None
            Ignored.

        Returns
        -------
        self : ConstantKernel
            The fitted kernel.
        """
        self.value_ = float(self.value)
        self.n_fit_ = _num_samples(X)
        return self

    def transform(self, X):
        """Return the constant matrix of shape ``(n_samples, n_train)``.

        Parameters
        ----------
        X : sized object
            Samples.

        Returns
        -------
        K : ndarray of shape (n_samples, n_train)
            Filled with ``value``.
        """
        check_is_fitted(self, "n_fit_")
        return np.full((_num_samples(X), self.n_fit_), self.value_)

    def fit_transform(self, X, y=None):
        """Fit and return the constant ``(n_samples, n_samples)`` Gram matrix.

        Parameters
        ----------
        X : sized object
            Training samples.
        y : None
            Ignored.

        Returns
        -------
        K : ndarray of shape (n_samples, n_samples)
            Filled with ``value``.
        """
        return self.fit(X).transform(X)

    def __sklearn_tags__(self):
        tags = super().__sklearn_tags__()
        tags.requires_fit = True
        tags.input_tags.two_d_array = False
        return tags


class _BinaryKernelOperator(
    KernelOperatorsMixin, TransformerMixin, CachedParamNamesMixin, BaseEstimator
):
    """Shared fit / transform of :class:`ProductKernel` and :class:`SumKernel`."""

    _parameter_constraints: ClassVar[dict] = {"k1": _KERNEL, "k2": _KERNEL}

    def __init__(self, k1, k2):
        self.k1 = k1
        self.k2 = k2

    def __skcontact_tags__(self):
        """Declared behaviour: combined from the parts' (see :func:`combined_contact_tags`).

        Returns
        -------
        tags : ContactTags
            A set kernel, exact per pair, when both parts are.
        """
        return combined_contact_tags([self.k1, self.k2])

    def _combine(self, K1, K2):
        raise TypeError(f"{type(self).__name__} must implement _combine.")

    @_fit_context(prefer_skip_nested_validation=True)
    def fit(self, X, y=None):
        """Fit clones of both parts on ``X``.

        Parameters
        ----------
        X : contact sets or whatever the parts accept
            Training samples, passed unchanged to both parts.
        y : None
            Ignored.

        Returns
        -------
        self : object
            The fitted kernel.
        """
        _check_part(self.k1, "k1")
        _check_part(self.k2, "k2")
        self.k1_ = clone(self.k1, safe=False).fit(X)
        self.k2_ = clone(self.k2, safe=False).fit(X)
        return self

    def transform(self, X):
        """Combine the parts' kernel values between ``X`` and the training samples.

        Parameters
        ----------
        X : contact sets or whatever the parts accept
            Samples, passed unchanged to both parts.

        Returns
        -------
        K : ndarray of shape (n_samples, n_train)
            The combined kernel values.
        """
        check_is_fitted(self, ("k1_", "k2_"))
        K1 = np.asarray(self.k1_.transform(X), dtype=np.float64)
        K2 = np.asarray(self.k2_.transform(X), dtype=np.float64)
        _check_shapes(K1, K2, type(self).__name__)
        return self._combine(K1, K2)

    def fit_transform(self, X, y=None):
        """Fit both parts on ``X`` and return the combined training Gram matrix.

        Parameters
        ----------
        X : contact sets or whatever the parts accept
            Training samples.
        y : None
            Ignored.

        Returns
        -------
        K : ndarray of shape (n_samples, n_samples)
            The combined Gram matrix.
        """
        self._validate_params()
        _check_part(self.k1, "k1")
        _check_part(self.k2, "k2")
        k1 = clone(self.k1, safe=False)
        k2 = clone(self.k2, safe=False)
        K1 = _fit_gram(k1, X)
        K2 = _fit_gram(k2, X)
        self.k1_, self.k2_ = k1, k2
        _check_shapes(K1, K2, type(self).__name__)
        return self._combine(K1, K2)

    def __sklearn_tags__(self):
        tags = super().__sklearn_tags__()
        tags.requires_fit = True
        tags.transformer_tags.preserves_dtype = ["float64"]
        return _input_tags_from(tags, self.k1)

    def __repr__(self, N_CHAR_MAX=700):
        sign = " * " if isinstance(self, ProductKernel) else " + "
        return f"({self.k1!r}{sign}{self.k2!r})"


class ProductKernel(_BinaryKernelOperator):
    """Elementwise product of two kernels, ``k(X_i, X_j) = k1(X_i, X_j) * k2(X_i, X_j)``.

    The product of two positive semi-definite kernels is positive semi-definite (Schur
    product theorem). Typically used as "similar contact distributions *and* a similar
    number of contacts" (``BhattacharyyaKernel() * ContactCountKernel()``) or to combine the
    kernels of several contact sets of one scene.

    Parameters
    ----------
    k1 : kernel transformer
        First factor (an object with ``fit(X)`` and ``transform(X)`` returning Gram rows, e.g.
        :class:`~skcontact.BhattacharyyaKernel`). Its parameters are ``k1__<name>``.
    k2 : kernel transformer
        Second factor, parameters ``k2__<name>``.

    Attributes
    ----------
    k1_, k2_ : kernel transformers
        The fitted clones of ``k1`` and ``k2``.

    See Also
    --------
    SumKernel, ScaledKernel, KernelOperatorsMixin

    Examples
    --------
    >>> import numpy as np
    >>> from skcontact.kernels import BhattacharyyaKernel
    >>> from skcontact.kernels import ProductKernel
    >>> from skcontact.kernels import ContactCountKernel
    >>> rng = np.random.default_rng(0)
    >>> X = [rng.normal(size=(n, 6)) for n in (2, 5, 3)]
    >>> k = ProductKernel(BhattacharyyaKernel(sigma_p=0.5), ContactCountKernel(gamma=2.0))
    >>> K = k.fit_transform(X)
    >>> K1 = BhattacharyyaKernel(sigma_p=0.5).fit_transform(X)
    >>> K2 = ContactCountKernel(gamma=2.0).fit_transform(X)
    >>> bool(np.allclose(K, K1 * K2)), k.set_params(k2__gamma=0.5).k2.gamma
    (True, 0.5)
    """

    def _combine(self, K1, K2):
        return K1 * K2


class SumKernel(_BinaryKernelOperator):
    """Elementwise sum of two kernels, ``k(X_i, X_j) = k1(X_i, X_j) + k2(X_i, X_j)``.

    Sums of positive semi-definite kernels are positive semi-definite. A sum says "similar
    in one respect *or* the other"; weight the parts with :class:`ScaledKernel`.

    Parameters
    ----------
    k1 : kernel transformer
        First term (parameters ``k1__<name>``).
    k2 : kernel transformer
        Second term (parameters ``k2__<name>``).

    Attributes
    ----------
    k1_, k2_ : kernel transformers
        The fitted clones of ``k1`` and ``k2``.

    See Also
    --------
    ProductKernel, ScaledKernel

    Examples
    --------
    >>> import numpy as np
    >>> from skcontact.kernels import BhattacharyyaKernel
    >>> from skcontact.kernels import ScaledKernel, SumKernel
    >>> X = [np.zeros((1, 3)), np.ones((2, 3))]
    >>> k = SumKernel(BhattacharyyaKernel(), ScaledKernel(BhattacharyyaKernel(), weight=0.5))
    >>> k.fit_transform(X).diagonal()
    array([1.5, 1.5])
    """

    def _combine(self, K1, K2):
        return K1 + K2


class ScaledKernel(KernelOperatorsMixin, TransformerMixin, CachedParamNamesMixin, BaseEstimator):
    """A kernel multiplied by a non-negative weight, ``k(X_i, X_j) = weight * k0(X_i, X_j)``.

    Parameters
    ----------
    kernel : kernel transformer
        The scaled kernel (parameters ``kernel__<name>``).
    weight : float, default=1.0
        Finite, non-negative factor (tunable as ``weight``).

    Attributes
    ----------
    kernel_ : kernel transformer
        The fitted clone of ``kernel``.

    Examples
    --------
    >>> import numpy as np
    >>> from skcontact.kernels import BhattacharyyaKernel
    >>> from skcontact.kernels import ScaledKernel
    >>> k = ScaledKernel(BhattacharyyaKernel(), weight=3.0)
    >>> k.fit_transform([np.zeros((1, 3)), np.ones((1, 3))]).diagonal()
    array([3., 3.])
    """

    _parameter_constraints: ClassVar[dict] = {"kernel": _KERNEL, "weight": _WEIGHT}

    def __init__(self, kernel, weight=1.0):
        self.kernel = kernel
        self.weight = weight

    def __skcontact_tags__(self):
        """Declared behaviour: the scaled kernel's (see :func:`combined_contact_tags`).

        Returns
        -------
        tags : ContactTags
            A set kernel, exact per pair, when ``kernel`` is.
        """
        return combined_contact_tags([self.kernel])

    @_fit_context(prefer_skip_nested_validation=True)
    def fit(self, X, y=None):
        """Fit a clone of ``kernel`` on ``X``.

        Parameters
        ----------
        X : contact sets or whatever the kernel accepts
            Training samples.
        y : None
            Ignored.

        Returns
        -------
        self : ScaledKernel
            The fitted kernel.
        """
        _check_part(self.kernel, "kernel")
        self.weight_ = float(self.weight)
        self.kernel_ = clone(self.kernel, safe=False).fit(X)
        return self

    def transform(self, X):
        """Scaled kernel values between ``X`` and the training samples.

        Parameters
        ----------
        X : contact sets or whatever the kernel accepts
            Samples.

        Returns
        -------
        K : ndarray of shape (n_samples, n_train)
            ``weight * K0(X, X_train)``.
        """
        check_is_fitted(self, "kernel_")
        return self.weight_ * np.asarray(self.kernel_.transform(X), dtype=np.float64)

    def fit_transform(self, X, y=None):
        """Fit on ``X`` and return the scaled training Gram matrix.

        Parameters
        ----------
        X : contact sets or whatever the kernel accepts
            Training samples.
        y : None
            Ignored.

        Returns
        -------
        K : ndarray of shape (n_samples, n_samples)
            ``weight * K0(X, X)``.
        """
        self._validate_params()
        _check_part(self.kernel, "kernel")
        weight = float(self.weight)
        kernel = clone(self.kernel, safe=False)
        K = _fit_gram(kernel, X)
        self.weight_, self.kernel_ = weight, kernel
        return weight * K

    def __sklearn_tags__(self):
        tags = super().__sklearn_tags__()
        tags.requires_fit = True
        tags.transformer_tags.preserves_dtype = ["float64"]
        return _input_tags_from(tags, self.kernel)

    def __repr__(self, N_CHAR_MAX=700):
        return f"{self.weight!r} * {self.kernel!r}"
