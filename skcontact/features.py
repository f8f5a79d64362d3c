"""Fixed-length summary features of contact sets, for any scikit-learn estimator."""

from __future__ import annotations

from typing import ClassVar

import numpy as np
from sklearn.base import BaseEstimator, TransformerMixin, _fit_context
from sklearn.utils._param_validation import StrOptions
from sklearn.utils.validation import check_is_fitted

from ._contact_sets import check_contact_sets
from ._estimator import CachedParamNamesMixin, ContactTags

__all__ = ["ContactSummaryFeatures"]


class ContactSummaryFeatures(TransformerMixin, CachedParamNamesMixin, BaseEstimator):
    """Summarise every contact set by its size, mean and covariance.

    Each set ``X_i`` of ``n_i`` contacts in ``R^d`` becomes one row

    ``[c(n_i), mu_i, triu(C_i)]``

    with ``c`` the count feature (see ``count``), ``mu_i`` the mean contact (``d`` values) and
    ``triu(C_i)`` the upper triangle, diagonal included and row by row, of the biased
    covariance ``C_i = (X_i - mu_i)^T (X_i - mu_i) / n_i`` (``d (d + 1) / 2`` values). With
    these fixed-length rows any scikit-learn estimator (e.g. ``StandardScaler`` followed by an
    RBF ``SVC``) is a simple baseline for the set kernels. The features are in the units of
    the contacts (metres for positions, squared metres for their variances), so standardise
    them before a distance-based model.

    The transformer is stateless: every set is mapped independently of all others and of the
    sets it was fitted on; ``fit`` only records ``d``.

    Parameters
    ----------
    count : {"log", "raw", "none"}, default="log"
        The count feature: ``log(1 + n_i)`` (``"log"``: one extra contact matters more for
        small sets than for large ones), ``n_i`` (``"raw"``), or no count column
        (``"none"``).
    mean : bool, default=True
        Whether to include the ``d`` mean columns.
    covariance : bool, default=True
        Whether to include the ``d (d + 1) / 2`` covariance columns.

    Attributes
    ----------
    n_features_in_ : int
        Number of features per contact ``d`` seen in :meth:`fit`.

    See Also
    --------
    skcontact.ContactClassifierCV : Uses these features as one of its candidates.
    skcontact.kernels.ContactMomentsKernel : An RBF kernel on the same moments.

    Notes
    -----
    **Empty sets** (``n_i = 0``) get a count feature of 0 and zeros for the mean and the
    covariance, so every row is finite. A single contact has zero covariance. Feature ``k``
    of the output is named by :meth:`get_feature_names_out`.

    Examples
    --------
    >>> import numpy as np
    >>> from skcontact import ContactSummaryFeatures
    >>> X = [np.array([[0.0, 1.0], [2.0, 3.0]]), np.empty((0, 2))]
    >>> f = ContactSummaryFeatures(count="raw").fit(X)
    >>> f.transform(X)
    array([[2., 1., 2., 1., 1., 1.],
           [0., 0., 0., 0., 0., 0.]])
    >>> f.get_feature_names_out().tolist()
    ['count', 'mean_x0', 'mean_x1', 'cov_x0_x0', 'cov_x0_x1', 'cov_x1_x1']
    """

    _parameter_constraints: ClassVar[dict] = {
        "count": [StrOptions({"log", "raw", "none"})],
        "mean": ["boolean"],
        "covariance": ["boolean"],
    }

    def __init__(self, count="log", mean=True, covariance=True):
        self.count = count
        self.mean = mean
        self.covariance = covariance

    def __sklearn_tags__(self):
        tags = super().__sklearn_tags__()
        tags.requires_fit = True
        tags.input_tags.two_d_array = False
        tags.input_tags.three_d_array = True
        tags.transformer_tags.preserves_dtype = ["float64"]
        return tags

    def __skcontact_tags__(self):
        # Output rows never depend on the rows the transformer was fitted on.
        return ContactTags(rowwise=True)

    @_fit_context(prefer_skip_nested_validation=True)
    def fit(self, X, y=None):
        """Validate the parameters and record the number of features per contact.

        Parameters
        ----------
        X : ContactSets, list of array-like of shape (n_i, d), or ndarray (n, max_n, d)
            Contact sets.
        y : None
            Ignored.

        Returns
        -------
        self : ContactSummaryFeatures
            The transformer.
        """
        X = check_contact_sets(X)
        self.n_features_in_ = X.n_features
        return self

    def transform(self, X):
        """Compute the summary features of every set.

        Parameters
        ----------
        X : ContactSets, list of array-like of shape (n_i, d), or ndarray (n, max_n, d)
            Contact sets with the ``d`` seen in :meth:`fit`.

        Returns
        -------
        features : ndarray of shape (n_samples, n_features_out)
            One row per set, columns as named by :meth:`get_feature_names_out`.
        """
        check_is_fitted(self, "n_features_in_")
        X = check_contact_sets(X, n_features=self.n_features_in_)
        d = self.n_features_in_
        counts = X.counts.astype(np.float64)
        points = X.points
        starts = X.offsets[:-1]
        nonempty = X.counts > 0
        safe = np.maximum(counts, 1.0)
        parts = []
        if self.count == "log":
            parts.append(np.log1p(counts)[:, None])
        elif self.count == "raw":
            parts.append(counts[:, None])
        if self.mean or self.covariance:
            mu = np.zeros((len(X), d))
            if points.shape[0]:
                # reduceat of an empty segment returns a point, hence the mask
                sums = np.add.reduceat(points, starts[nonempty], axis=0)
                mu[nonempty] = sums / safe[nonempty, None]
            if self.mean:
                parts.append(mu)
        if self.covariance:
            iu, ju = np.triu_indices(d)
            cov = np.zeros((len(X), iu.size))
            if points.shape[0]:
                # centre first, then average the products: no cancellation for far-away sets
                centred = points - np.repeat(mu, X.counts, axis=0)
                prods = centred[:, iu] * centred[:, ju]
                cov[nonempty] = (
                    np.add.reduceat(prods, starts[nonempty], axis=0) / safe[nonempty, None]
                )
            parts.append(cov)
        if not parts:
            return np.zeros((len(X), 0))
        return np.hstack(parts)

    def get_feature_names_out(self, input_features=None):
        """Names of the output features.

        Parameters
        ----------
        input_features : array-like of str of length d, default=None
            Names of the per-contact features; ``x0, ..., x{d-1}`` when None.

        Returns
        -------
        feature_names_out : ndarray of str
            ``"log_count"`` or ``"count"``, then ``"mean_<f>"`` per feature and
            ``"cov_<f>_<g>"`` per upper-triangle entry.
        """
        check_is_fitted(self, "n_features_in_")
        d = self.n_features_in_
        if input_features is None:
            names = [f"x{k}" for k in range(d)]
        else:
            names = [str(v) for v in input_features]
            if len(names) != d:
                raise ValueError(
                    f"input_features has {len(names)} names but the contacts have d = {d} "
                    "features; pass one name per contact feature."
                )
        out = []
        if self.count == "log":
            out.append("log_count")
        elif self.count == "raw":
            out.append("count")
        if self.mean:
            out += [f"mean_{n}" for n in names]
        if self.covariance:
            iu, ju = np.triu_indices(d)
            out += [f"cov_{names[i]}_{names[j]}" for i, j in zip(iu, ju)]
        return np.asarray(out, dtype=object)
