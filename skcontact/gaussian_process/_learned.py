"""Kernel logistic regression whose kernel hyperparameters are learned, not grid-searched."""

from __future__ import annotations

from typing import ClassVar

from sklearn.base import BaseEstimator, ClassifierMixin, _fit_context
from sklearn.gaussian_process.kernels import Kernel
from sklearn.utils._param_validation import StrOptions
from sklearn.utils.validation import check_is_fitted

from .._estimator import CachedParamNamesMixin
from ..kernels._base import contact_input_tags
from ..linear_model import KernelLogisticRegression
from ._input import to_contact_sets
from ._kernels import BhattacharyyaGPKernel
from ._transformer import as_kernel_transformer
from ._tuning import TUNING_CONSTRAINTS, tune_kernel_hyperparameters

__all__ = ["LearnedKernelLogisticRegression"]


class LearnedKernelLogisticRegression(ClassifierMixin, CachedParamNamesMixin, BaseEstimator):
    """Kernel logistic regression with kernel hyperparameters learned by gradient ascent.

    ``fit`` first sets the hyperparameters of ``kernel`` (and ``C`` with ``learn_C=True``) by
    maximising the Laplace log-marginal likelihood of the corresponding Gaussian-process
    classifier with prior covariance ``C * kernel`` (see :func:`tune_kernel_hyperparameters`:
    L-BFGS-B with analytic gradients), then fits
    :class:`~skcontact.linear_model.KernelLogisticRegression` with the learned kernel and
    ``C``. One fit costs a few dozen Gram matrices and Laplace approximations instead of one
    grid search over every combination, which matters most for the ARD structure (one
    standard deviation per dimension: ``2**6 = 64`` grid settings in the paper, a 6-D
    continuous search here).

    Parameters
    ----------
    kernel : sklearn.gaussian_process.kernels.Kernel, default=None
        Kernel with the initial hyperparameters; ``None`` means
        ``BhattacharyyaGPKernel()`` (ISO). Use ``BhattacharyyaGPKernel(sigma0=...)`` for ARD,
        ``BhattacharyyaGPKernel() * ContactCountGPKernel()`` for the composite. The learned
        kernel is converted by :func:`as_kernel_transformer` for the final classifier.
    C : float, default=1.0
        Inverse regularisation strength (the initial value when ``learn_C``).
    learn_C : bool, default=True
        Learn ``C`` as the GP amplitude.
    C_bounds : pair of float, default=(1e-2, 1e3)
        Bounds of ``C``.
    n_restarts : int, default=0
        Extra optimiser runs from random starting points.
    max_iter : int, default=100
        L-BFGS-B iterations per run.
    fit_intercept : bool, default=True
        Passed to :class:`~skcontact.linear_model.KernelLogisticRegression`.
    class_weight : dict or "balanced", default=None
        Passed to :class:`~skcontact.linear_model.KernelLogisticRegression` (the likelihood
        objective is unweighted).
    random_state : int, RandomState instance or None, default=None
        Draws the restarts' starting points.

    Attributes
    ----------
    kernel_ : sklearn.gaussian_process.kernels.Kernel
        The kernel with the learned hyperparameters.
    C_ : float
        The learned (or given) ``C``.
    log_marginal_likelihood_value_ : float
        The objective at the learned hyperparameters.
    initial_log_marginal_likelihood_ : float
        The objective at the initial ones.
    estimator_ : KernelLogisticRegression
        The final classifier (its ``kernel_`` is the fitted kernel transformer).
    classes_ : ndarray of shape (n_classes,)
        Class labels.

    See Also
    --------
    BhattacharyyaGPKernel, tune_kernel_hyperparameters

    Examples
    --------
    >>> import numpy as np
    >>> from skcontact.gaussian_process import (
    ...     BhattacharyyaGPKernel, LearnedKernelLogisticRegression)
    >>> rng = np.random.default_rng(0)
    >>> X = [rng.normal(loc=c, scale=0.3, size=(4, 2)) for c in (0, 1) * 10]
    >>> y = np.array([0, 1] * 10)
    >>> clf = LearnedKernelLogisticRegression(BhattacharyyaGPKernel(sigma0=[1.0, 1.0]))
    >>> clf.fit(X, y).score(X, y)
    1.0
    """

    _parameter_constraints: ClassVar[dict] = {
        "kernel": [Kernel, None],
        **TUNING_CONSTRAINTS,
        "fit_intercept": ["boolean"],
        "class_weight": [dict, StrOptions({"balanced"}), None],
    }

    def __init__(
        self,
        kernel=None,
        *,
        C=1.0,
        learn_C=True,
        C_bounds=(1e-2, 1e3),
        n_restarts=0,
        max_iter=100,
        fit_intercept=True,
        class_weight=None,
        random_state=None,
    ):
        self.kernel = kernel
        self.C = C
        self.learn_C = learn_C
        self.C_bounds = C_bounds
        self.n_restarts = n_restarts
        self.max_iter = max_iter
        self.fit_intercept = fit_intercept
        self.class_weight = class_weight
        self.random_state = random_state

    @_fit_context(prefer_skip_nested_validation=True)
    def fit(self, X, y):
        """Learn the hyperparameters, then fit the kernel logistic regression.

        Parameters
        ----------
        X : ContactSets, list of (n_i, d) arrays, or NaN-padded array
            Training contact sets.
        y : array-like of shape (n_samples,)
            Class labels.

        Returns
        -------
        self : LearnedKernelLogisticRegression
            The fitted classifier.
        """
        X = to_contact_sets(X)
        if len(X) == 0:
            raise ValueError("X holds no samples; at least one is required.")
        kernel = BhattacharyyaGPKernel() if self.kernel is None else self.kernel
        res = tune_kernel_hyperparameters(
            kernel,
            X,
            y,
            C=self.C,
            learn_C=self.learn_C,
            C_bounds=self.C_bounds,
            n_restarts=self.n_restarts,
            max_iter=self.max_iter,
            random_state=self.random_state,
        )
        self.kernel_ = res.kernel
        self.C_ = res.C
        self.log_marginal_likelihood_value_ = res.log_marginal_likelihood
        self.initial_log_marginal_likelihood_ = res.initial_log_marginal_likelihood
        transformer = as_kernel_transformer(res.kernel)
        self.estimator_ = KernelLogisticRegression(
            C=self.C_,
            kernel=transformer,
            fit_intercept=self.fit_intercept,
            class_weight=self.class_weight,
        ).fit(X, y)
        self.classes_ = self.estimator_.classes_
        return self

    def decision_function(self, X):
        """Decision values of the fitted kernel logistic regression.

        Parameters
        ----------
        X : contact sets
            Samples.

        Returns
        -------
        ndarray of shape (n_samples,) or (n_samples, n_classes)
            Decision values.
        """
        check_is_fitted(self, "estimator_")
        return self.estimator_.decision_function(to_contact_sets(X))

    def predict_proba(self, X):
        """Class probabilities.

        Parameters
        ----------
        X : contact sets
            Samples.

        Returns
        -------
        ndarray of shape (n_samples, n_classes)
            Probabilities.
        """
        check_is_fitted(self, "estimator_")
        return self.estimator_.predict_proba(to_contact_sets(X))

    def predict(self, X):
        """Predicted class labels.

        Parameters
        ----------
        X : contact sets
            Samples.

        Returns
        -------
        ndarray of shape (n_samples,)
            Labels.
        """
        check_is_fitted(self, "estimator_")
        return self.estimator_.predict(to_contact_sets(X))

    def __sklearn_tags__(self):
        tags = super().__sklearn_tags__()
        return contact_input_tags(tags)
