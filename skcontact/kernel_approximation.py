"""Low-rank approximations of contact-set kernels for large datasets (Nystroem features).

An exact kernel method on ``n`` contact sets needs the ``n x n`` Gram matrix (20,000 sets:
3.2 GB in float64, a cubic-cost solver). :class:`ContactNystroem` maps every set to ``m``
features whose inner products approximate the kernel, so linear models
(:class:`~sklearn.linear_model.LogisticRegression`, :class:`~sklearn.svm.LinearSVC`,
``SGDClassifier``) handle 10^5-10^6 sets in time and memory linear in ``n``.
"""

from __future__ import annotations

import numbers
import warnings
from typing import ClassVar

import numpy as np
from scipy import linalg
from sklearn.base import (
    BaseEstimator,
    ClassNamePrefixFeaturesOutMixin,
    TransformerMixin,
    _fit_context,
)
from sklearn.utils import check_random_state
from sklearn.utils._param_validation import HasMethods, Interval
from sklearn.utils.validation import check_is_fitted

from ._contact_sets import ContactSets, check_contact_sets
from ._estimator import CachedParamNamesMixin
from ._kernel_input import fit_kernel_gram, kernel_rows, reject_bool_params
from .kernels._base import contact_input_tags
from .kernels._bhattacharyya import BhattacharyyaKernel
from .kernels._blocks import rows_per_block

__all__ = ["ContactNystroem"]


class ContactNystroem(
    ClassNamePrefixFeaturesOutMixin, TransformerMixin, CachedParamNamesMixin, BaseEstimator
):
    """Nystroem features of a contact-set kernel: ``K(X, landmarks) K_mm^(-1/2)``.

    ``fit`` draws ``n_components`` landmark sets at random from the training sets, computes
    their Gram matrix ``K_mm`` and its pseudo-inverse square root (eigendecomposition,
    eigenvalues below ``m * eps * max(eigenvalue)`` dropped), as
    :class:`sklearn.kernel_approximation.Nystroem` does for vector data. ``transform`` maps
    sets to ``F = K(X, landmarks) K_mm^(-1/2)``, so that
    ``F_a . F_b = K_aL K_mm^+ K_Lb ~ k(X_a, X_b)`` -- exact when the landmarks are all
    training sets. A linear model on ``F`` then approximates the kernel machine at a cost
    of ``O(n m)`` kernel evaluations and ``O(n m)`` memory instead of ``O(n^2)``.

    Parameters
    ----------
    kernel : kernel transformer, default=BhattacharyyaKernel()
        A contact-set kernel with ``fit``/``transform`` returning ``K(X, X_fit)`` (e.g.
        :class:`~skcontact.kernels.BhattacharyyaKernel`,
        :class:`~skcontact.kernels.NormalizedExpectedLikelihoodKernel`); a clone is fitted
        on the landmarks. Its parameters are tunable as ``kernel__sigma_p`` etc. It must be
        positive semi-definite for the features to be meaningful.
    n_components : int, default=100
        Number of landmark sets ``m`` (and of output features). Values above the number of
        training sets are reduced to it, with a warning.
    random_state : int, RandomState instance or None, default=None
        Draw of the landmarks.

    Attributes
    ----------
    components_ : ContactSets
        The landmark sets (a copy, detached from the training dataset).
    component_indices_ : ndarray of shape (n_components_,)
        Positions of the landmarks in the training sets.
    kernel_ : kernel transformer
        The kernel fitted on the landmarks.
    normalization_ : ndarray of shape (n_components_, n_components_)
        ``K_mm^(-1/2)`` (pseudo-inverse square root, symmetric).
    n_components_ : int
        Number of landmarks actually used.
    n_contact_features_ : int
        Number of features per contact ``d``.

    See Also
    --------
    sklearn.kernel_approximation.Nystroem : The same approximation for vector data.
    skcontact.kernels.iter_gram_blocks : Stream the exact Gram matrix in blocks.

    Notes
    -----
    Memory: ``transform`` works on row blocks bounded by scikit-learn's ``working_memory``;
    the output is ``n x m`` float64. Kernel evaluations inside a block use the kernel's
    ``n_jobs`` and the active :func:`joblib.parallel_config` backend.

    References
    ----------
    .. [1] C. Williams, M. Seeger, "Using the Nystroem method to speed up kernel machines",
       NIPS 2001.

    Examples
    --------
    >>> import numpy as np
    >>> from sklearn.linear_model import LogisticRegression
    >>> from sklearn.pipeline import make_pipeline
    >>> from skcontact.kernels import BhattacharyyaKernel
    >>> from skcontact.kernel_approximation import ContactNystroem
    >>> rng = np.random.default_rng(0)
    >>> X = [rng.normal(loc=3 * (i % 2), size=(5, 3)) for i in range(40)]
    >>> y = np.arange(40) % 2
    >>> feats = ContactNystroem(BhattacharyyaKernel(sigma_p=1.0), n_components=10,
    ...                         random_state=0)
    >>> feats.fit_transform(X).shape
    (40, 10)
    >>> clf = make_pipeline(feats, LogisticRegression()).fit(X, y)
    >>> float(clf.score(X, y))
    1.0
    >>> float(clf.set_params(contactnystroem__kernel__sigma_p=0.5).fit(X, y).score(X, y))
    1.0
    """

    _parameter_constraints: ClassVar[dict] = {
        "kernel": [HasMethods(["fit", "transform"])],
        "n_components": [Interval(numbers.Integral, 1, None, closed="left")],
        "random_state": ["random_state"],
    }

    def __init__(self, kernel=BhattacharyyaKernel(), n_components=100, random_state=None):  # noqa: B008
        self.kernel = kernel
        self.n_components = n_components
        self.random_state = random_state

    @_fit_context(prefer_skip_nested_validation=True)
    def fit(self, X, y=None):
        """Draw the landmarks and compute ``K_mm^(-1/2)``.

        Parameters
        ----------
        X : ContactSets, list of (n_i, d) arrays, or NaN-padded (n_samples, max_n, d) array
            Training contact sets.
        y : None
            Ignored.

        Returns
        -------
        self : object
            The fitted transformer.
        """
        reject_bool_params(self, ("n_components",))
        X = check_contact_sets(X, ensure_non_empty=True)
        m = int(self.n_components)
        n = len(X)
        if m > n:
            warnings.warn(
                f"n_components={m} is larger than the number of training sets ({n}); using "
                f"n_components={n} (the exact kernel, at full cost).",
                UserWarning,
                stacklevel=2,
            )
            m = n
        rng = check_random_state(self.random_state)
        indices = rng.permutation(n)[:m].astype(np.int64)
        chosen = X.take(indices)
        # A detached copy: the kernel must not slice cached Gram matrices of the training
        # dataset (which would cost O(n^2)), and pickles hold the landmarks only.
        landmarks = ContactSets(chosen.points, chosen.offsets, metadata=dict(chosen.metadata))
        kernel, K_mm = fit_kernel_gram(self.kernel, landmarks)
        K_mm = 0.5 * (K_mm + K_mm.T)
        w, V = linalg.eigh(K_mm)
        cutoff = m * np.finfo(np.float64).eps * max(float(w.max()), 0.0)
        keep = w > cutoff
        inv_sqrt = np.zeros_like(w)
        inv_sqrt[keep] = 1.0 / np.sqrt(w[keep])
        self.normalization_ = (V * inv_sqrt) @ V.T
        self.components_ = landmarks
        self.component_indices_ = indices
        self.kernel_ = kernel
        self.n_components_ = m
        self.n_contact_features_ = X.n_features
        return self

    def transform(self, X):
        """Nystroem features ``K(X, landmarks) K_mm^(-1/2)``.

        Parameters
        ----------
        X : ContactSets, list of (n_i, d) arrays, or NaN-padded (n_samples, max_n, d) array
            Contact sets with as many features per contact as the training sets.

        Returns
        -------
        F : ndarray of shape (n_samples, n_components_)
            The features (float64).
        """
        check_is_fitted(self, "normalization_")
        X = check_contact_sets(X, n_features=self.n_contact_features_)
        n, m = len(X), self.n_components_
        out = np.empty((n, m))
        if n == 0:
            return out
        if X.n_features != self.n_contact_features_:
            raise ValueError(
                f"X has contacts with {X.n_features} features, but ContactNystroem was fitted on "
                f"{self.n_contact_features_}."
            )
        block = rows_per_block(24 * m, n)
        for r0 in range(0, n, block):
            r1 = min(r0 + block, n)
            K = kernel_rows(self.kernel_, X.take(np.arange(r0, r1)), m, first_sample=r0)
            np.matmul(K, self.normalization_, out=out[r0:r1])
        return out

    @property
    def _n_features_out(self):
        return self.n_components_

    def __sklearn_tags__(self):
        tags = super().__sklearn_tags__()
        tags.requires_fit = True
        tags.transformer_tags.preserves_dtype = ["float64"]
        return contact_input_tags(tags)
