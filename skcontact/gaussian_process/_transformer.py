"""Gaussian-process kernels as contact-set kernel transformers (converter and wrapper)."""

from __future__ import annotations

from typing import ClassVar

import numpy as np
from sklearn.base import BaseEstimator, TransformerMixin, _fit_context
from sklearn.gaussian_process.kernels import ConstantKernel as GPConstantKernel
from sklearn.gaussian_process.kernels import Kernel
from sklearn.gaussian_process.kernels import Product as GPProduct
from sklearn.gaussian_process.kernels import Sum as GPSum
from sklearn.utils.validation import check_is_fitted

from .._estimator import CachedParamNamesMixin
from ..kernels._base import contact_input_tags
from ..kernels._compose import ConstantKernel, ProductKernel, SumKernel
from ._input import to_contact_sets
from ._kernels import BhattacharyyaGPKernel, ContactCountGPKernel

__all__ = ["GPKernelTransformer", "as_kernel_transformer"]


def as_kernel_transformer(kernel):
    """Turn a (learned) Gaussian-process kernel into a contact-set kernel transformer.

    :class:`BhattacharyyaGPKernel` becomes :class:`~skcontact.BhattacharyyaKernel`,
    :class:`ContactCountGPKernel` becomes :class:`~skcontact.kernels.ContactCountKernel`,
    scikit-learn's ``Product``, ``Sum`` and ``ConstantKernel`` become
    :class:`~skcontact.kernels.ProductKernel`, :class:`~skcontact.kernels.SumKernel` and
    :class:`~skcontact.kernels.ConstantKernel` of the converted parts (so the Gram caches of
    the skcontact kernels are used); any other kernel is wrapped in
    :class:`GPKernelTransformer`.

    Parameters
    ----------
    kernel : sklearn.gaussian_process.kernels.Kernel
        The kernel.

    Returns
    -------
    transformer : object
        A kernel transformer with the same values.

    Examples
    --------
    >>> from sklearn.gaussian_process.kernels import ConstantKernel
    >>> from skcontact.gaussian_process import BhattacharyyaGPKernel, as_kernel_transformer
    >>> as_kernel_transformer(ConstantKernel(2.0) * BhattacharyyaGPKernel(sigma_p=0.05))
    (ConstantKernel(value=2.0) * BhattacharyyaKernel(sigma_p=0.05))
    """
    if isinstance(kernel, BhattacharyyaGPKernel | ContactCountGPKernel):
        return kernel.to_transformer()
    if isinstance(kernel, GPProduct):
        return ProductKernel(as_kernel_transformer(kernel.k1), as_kernel_transformer(kernel.k2))
    if isinstance(kernel, GPSum):
        return SumKernel(as_kernel_transformer(kernel.k1), as_kernel_transformer(kernel.k2))
    if type(kernel) is GPConstantKernel:
        return ConstantKernel(value=float(kernel.constant_value))
    return GPKernelTransformer(kernel)


# --------------------------------------------------------------------------------------------
# Gaussian-process kernels as kernel transformers
# --------------------------------------------------------------------------------------------
class GPKernelTransformer(TransformerMixin, CachedParamNamesMixin, BaseEstimator):
    """Use a Gaussian-process kernel as a kernel transformer (``fit`` / ``transform``).

    ``fit(X)`` remembers the training samples, ``transform(X)`` returns
    ``kernel(X, X_train)`` and ``fit_transform(X)`` the symmetric ``kernel(X)``, so a
    (learned) :class:`sklearn.gaussian_process.kernels.Kernel` plugs into
    :class:`~skcontact.linear_model.KernelLogisticRegression` or a pipeline.

    Parameters
    ----------
    kernel : sklearn.gaussian_process.kernels.Kernel
        A kernel accepting the samples (e.g. :class:`BhattacharyyaGPKernel` or
        ``ConstantKernel() * BhattacharyyaGPKernel()`` on contact sets).

    Attributes
    ----------
    X_fit_ : object
        The training samples (validated :class:`~skcontact.ContactSets` for kernels on
        contact sets).

    Examples
    --------
    >>> import numpy as np
    >>> from skcontact.gaussian_process import BhattacharyyaGPKernel, GPKernelTransformer
    >>> X = [np.zeros((1, 3)), np.ones((2, 3))]
    >>> GPKernelTransformer(BhattacharyyaGPKernel(sigma_p=1.0)).fit_transform(X).shape
    (2, 2)
    """

    _parameter_constraints: ClassVar[dict] = {"kernel": [Kernel]}

    def __init__(self, kernel):
        self.kernel = kernel

    def _prepare(self, X):
        if getattr(self.kernel, "requires_vector_input", True):
            return X
        return to_contact_sets(X)

    @_fit_context(prefer_skip_nested_validation=True)
    def fit(self, X, y=None):
        """Remember the training samples.

        Parameters
        ----------
        X : contact sets or what the kernel accepts
            Training samples.
        y : None
            Ignored.

        Returns
        -------
        self : GPKernelTransformer
            The fitted transformer.
        """
        self.X_fit_ = self._prepare(X)
        return self

    def transform(self, X):
        """Kernel values between ``X`` and the training samples.

        Parameters
        ----------
        X : contact sets or what the kernel accepts
            Samples.

        Returns
        -------
        K : ndarray of shape (n_samples, n_train)
            ``kernel(X, X_train)``.
        """
        check_is_fitted(self, "X_fit_")
        return np.asarray(self.kernel(self._prepare(X), self.X_fit_), dtype=np.float64)

    def fit_transform(self, X, y=None):
        """Fit and return ``kernel(X)``.

        Parameters
        ----------
        X : contact sets or what the kernel accepts
            Training samples.
        y : None
            Ignored.

        Returns
        -------
        K : ndarray of shape (n_samples, n_samples)
            The training Gram matrix.
        """
        self.fit(X)
        return np.asarray(self.kernel(self.X_fit_), dtype=np.float64)

    def __sklearn_tags__(self):
        tags = super().__sklearn_tags__()
        tags.requires_fit = True
        if not getattr(self.kernel, "requires_vector_input", True):
            tags = contact_input_tags(tags)
        return tags
