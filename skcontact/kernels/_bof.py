"""Bag-of-contacts features and the exponential chi-squared kernel (paper, Section 3.1.1)."""

from __future__ import annotations

import numbers
import warnings
from typing import ClassVar

import numpy as np
from sklearn.base import BaseEstimator, TransformerMixin, _fit_context
from sklearn.cluster import KMeans
from sklearn.metrics.pairwise import chi2_kernel
from sklearn.utils._param_validation import Interval, StrOptions
from sklearn.utils.validation import check_is_fitted, check_random_state, validate_data

from .._contact_sets import check_contact_sets
from .._estimator import CachedParamNamesMixin, ContactTags
from ._gaussian import build_sigma0

__all__ = ["BagOfContacts", "ExpChi2Kernel", "soft_assignment"]

# Contacts processed together when computing soft assignments (bounds the
# (chunk, n_words, d) intermediate).
_CHUNK = 4096


def soft_assignment(points, dictionary, variances, *, offsets=None):
    """Soft assignment of contacts to dictionary words under the Mahalanobis distance.

    ``w[m, j] = exp(-0.5 d(x_m, c_j)^2) / sum_l exp(-0.5 d(x_m, c_l)^2)`` with
    ``d(a, b)^2 = sum_k (a_k - b_k)^2 / variances[k]`` (paper, Section 3.1.1), evaluated as a
    numerically stable softmax.

    A zero variance is the limit ``variance -> 0``: the weight then goes only to the words
    nearest to the contact in the zero-variance dimensions (squared Euclidean distance over
    those dimensions, exact ties shared); among those words the softmax over the
    positive-variance dimensions applies (uniform weights if every variance is zero).

    Parameters
    ----------
    points : ndarray of shape (n_contacts, d)
        Contacts.
    dictionary : ndarray of shape (n_words, d)
        Word centres.
    variances : ndarray of shape (d,)
        Diagonal of ``Sigma0``, non-negative.
    offsets : ndarray of shape (n_sets + 1,), default=None
        Where the contacts of each set start (packed :class:`~skcontact.ContactSets`
        layout), to name the sample in errors.

    Returns
    -------
    ndarray of shape (n_contacts, n_words)
        Assignment weights; each row sums to one.

    Raises
    ------
    ValueError
        If the squared Mahalanobis distances of a contact overflow (coordinates of about
        1e153 and beyond relative to ``sqrt(variances)``), which would give NaN weights.

    Examples
    --------
    >>> import numpy as np
    >>> from skcontact.kernels._bof import soft_assignment
    >>> w = soft_assignment(np.array([[0.0]]), np.array([[0.0], [2.0]]), np.array([1.0]))
    >>> np.allclose(w, [[1 / (1 + np.exp(-2)), np.exp(-2) / (1 + np.exp(-2))]])
    True
    """
    points = np.asarray(points, dtype=np.float64)
    dictionary = np.asarray(dictionary, dtype=np.float64)
    variances = np.asarray(variances, dtype=np.float64)
    positive = variances > 0
    zero = ~positive
    out = np.empty((points.shape[0], dictionary.shape[0]))
    # Overflow is detected (and refused with a clear error) in _soft_chunk.
    with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
        inv = np.where(positive, 1.0 / np.where(positive, variances, 1.0), 0.0)
        for a in range(0, points.shape[0], _CHUNK):
            out[a : a + _CHUNK] = _soft_chunk(
                points[a : a + _CHUNK], dictionary, positive, inv, zero, a, offsets
            )
    return out


def _soft_chunk(chunk, dictionary, positive, inv, zero, start, offsets):
    """Soft assignment of one chunk of contacts (see :func:`soft_assignment`)."""
    dims = range(chunk.shape[1])
    # Exact differences, one dimension at a time ((chunk, n_words) temporaries only).
    logits = np.zeros((chunk.shape[0], dictionary.shape[0]))
    hard = np.zeros_like(logits) if zero.any() else None
    for k in dims:
        t = chunk[:, k, None] - dictionary[None, :, k]
        t *= t
        if positive[k]:
            t *= -0.5 * inv[k]
            logits += t
        else:
            hard += t
    if hard is not None:
        nearest = hard == hard.min(axis=1, keepdims=True)
        logits = np.where(nearest, logits, -np.inf)
    top = logits.max(axis=1, keepdims=True)
    # Logits are <= 0; a non-finite maximum means the distances overflowed (or were
    # inf * 0) and the softmax would be NaN: refuse instead of returning NaN features.
    bad = np.flatnonzero(~np.isfinite(top[:, 0]))
    if bad.size:
        _raise_overflow(start + int(bad[0]), offsets)
    logits -= top
    np.exp(logits, out=logits)
    logits /= logits.sum(axis=1, keepdims=True)
    return logits


def _raise_overflow(contact, offsets):
    where = f"contact {contact}"
    if offsets is not None:
        sample = int(np.searchsorted(offsets, contact, side="right")) - 1
        where = f"sample {sample} (its contact {contact - int(offsets[sample])})"
    raise ValueError(
        f"BagOfContacts: {where} is too large relative to Sigma0 for the soft assignment: its "
        "squared Mahalanobis distances to the dictionary words overflow float64 (coordinates "
        "of about 1e153 or more in units of sigma). Rescale the contacts (e.g. to metres) or "
        "use larger sigma_p / sigma_n / sigma0."
    )


class BagOfContacts(TransformerMixin, CachedParamNamesMixin, BaseEstimator):
    """Bag-of-features vectors of contact sets (the paper's BoF baseline).

    A dictionary of ``n_words`` prototype contacts is learned by k-means over all training
    contacts. Each contact is then *softly* assigned to the words,

    .. math::

        w_{mj} = \\frac{\\exp(-\\tfrac12 d(\\hat x_j, x_m)^2)}
                      {\\sum_l \\exp(-\\tfrac12 d(\\hat x_l, x_m)^2)},
        \\qquad d(a, b)^2 = (a - b)^\\top \\Sigma_0^{-1} (a - b),

    and the feature vector of a set is the mean assignment of its contacts, i.e. the
    proportion of contacts per word (Kroemer et al., Section 3.1.1). Rows sum to one for
    non-empty sets; an **empty set gives an all-zero row** (no contact to assign). The paper
    appends a constant bias feature of 1 (``bias=True``) and normalises the features before
    learning: express that normalisation as a ``StandardScaler`` step after this
    transformer (see Examples). For the exponential chi-squared kernel, feed the un-scaled
    features to :class:`ExpChi2Kernel` (chi-squared needs non-negative inputs).

    ``Sigma0 = diag(sigma_p^2, ..., sigma_n^2, ...)`` (ISO) or ``diag(sigma0^2)`` (ARD), as
    for :class:`~skcontact.BhattacharyyaKernel`. A zero standard deviation is taken as the
    limit ``sigma -> 0``: a contact's weight goes only to the words nearest to it in those
    dimensions (see :func:`soft_assignment`).

    Parameters
    ----------
    n_words : int, default=64
        Dictionary size (k of k-means; the paper uses 64). If the training contacts contain
        fewer distinct values, a warning is issued and the dictionary holds one word per
        distinct contact (``n_words_`` < ``n_words``).
    sigma_p : float, default=0.01
        Standard deviation of ``Sigma0`` for the first ``n_position_dims`` dimensions
        (metres).
    sigma_n : float, default=0.1
        Standard deviation of ``Sigma0`` for the remaining dimensions.
    sigma0 : float or array-like of shape (n_contact_features,), default=None
        Per-dimension standard deviations (ARD); overrides ``sigma_p`` and ``sigma_n``.
    n_position_dims : int, default=3
        Number of leading position dimensions.
    bias : bool, default=False
        Append the paper's constant feature 1 as the last column.
    n_init : "auto" or int, default="auto"
        Number of k-means restarts (``sklearn.cluster.KMeans``; ``"auto"`` runs one
        k-means++ initialisation). The dictionary is the best run by inertia.
    max_iter : int, default=300
        Maximum number of k-means iterations per run.
    random_state : int, RandomState instance or None, default=None
        Seed of the k-means initialisation.
    dictionary : array-like of shape (n_words, n_contact_features), default=None
        A given dictionary of prototype contacts. ``fit`` then skips k-means (``n_words``,
        ``n_init``, ``max_iter`` and ``random_state`` are ignored). The paper computes the
        dictionary once by k-means over all contacts of the dataset; pass such a dictionary
        here so that cross-validation and grid searches do not re-run k-means in every fit.

    Attributes
    ----------
    dictionary_ : ndarray of shape (n_words_, n_contact_features)
        The word centres (k-means cluster centres, in the input units; k-means uses the
        Euclidean distance on the features as given, as in the paper).
    n_words_ : int
        Number of words actually used.
    variances_ : ndarray of shape (n_contact_features,)
        Diagonal of ``Sigma0`` used for the soft assignment.
    n_contact_features_ : int
        Number of features per contact seen in ``fit``.
    inertia_ : float
        k-means inertia of the dictionary (NaN when ``dictionary`` was given).

    See Also
    --------
    ExpChi2Kernel : Exponential chi-squared kernel on these features.

    Examples
    --------
    >>> import numpy as np
    >>> from sklearn.pipeline import make_pipeline
    >>> from sklearn.preprocessing import StandardScaler
    >>> from sklearn.linear_model import LogisticRegression
    >>> from skcontact.kernels import BagOfContacts
    >>> rng = np.random.default_rng(0)
    >>> X = [rng.normal(size=(rng.integers(2, 6), 6)) for _ in range(20)]
    >>> y = np.arange(20) % 2
    >>> bof = BagOfContacts(n_words=8, sigma_p=1.0, sigma_n=1.0, random_state=0)
    >>> F = bof.fit_transform(X)
    >>> F.shape, bool(np.allclose(F.sum(axis=1), 1.0))
    ((20, 8), True)
    >>> clf = make_pipeline(
    ...     BagOfContacts(n_words=8, sigma_p=1.0, sigma_n=1.0, bias=True, random_state=0),
    ...     StandardScaler(),
    ...     LogisticRegression(),
    ... ).fit(X, y)
    >>> clf.predict(X[:3]).shape
    (3,)
    """

    _parameter_constraints: ClassVar[dict] = {
        "n_words": [Interval(numbers.Integral, 1, None, closed="left")],
        "sigma_p": [Interval(numbers.Real, 0, None, closed="left")],
        "sigma_n": [Interval(numbers.Real, 0, None, closed="left")],
        "sigma0": ["array-like", Interval(numbers.Real, 0, None, closed="left"), None],
        "n_position_dims": [Interval(numbers.Integral, 0, None, closed="left")],
        "bias": ["boolean"],
        "n_init": [StrOptions({"auto"}), Interval(numbers.Integral, 1, None, closed="left")],
        "max_iter": [Interval(numbers.Integral, 1, None, closed="left")],
        "random_state": ["random_state"],
        "dictionary": ["array-like", None],
    }

    def __init__(
        self,
        n_words=64,
        *,
        sigma_p=0.01,
        sigma_n=0.1,
        sigma0=None,
        n_position_dims=3,
        bias=False,
        n_init="auto",
        max_iter=300,
        random_state=None,
        dictionary=None,
    ):
        self.n_words = n_words
        self.sigma_p = sigma_p
        self.sigma_n = sigma_n
        self.sigma0 = sigma0
        self.n_position_dims = n_position_dims
        self.bias = bias
        self.n_init = n_init
        self.max_iter = max_iter
        self.random_state = random_state
        self.dictionary = dictionary

    def __sklearn_tags__(self):
        tags = super().__sklearn_tags__()
        tags.input_tags.two_d_array = False
        tags.input_tags.three_d_array = True
        tags.transformer_tags.preserves_dtype = ["float64"]
        return tags

    @_fit_context(prefer_skip_nested_validation=True)
    def fit(self, X, y=None):
        """Learn the dictionary by k-means over all contacts of ``X``.

        Parameters
        ----------
        X : ContactSets, list of array-like of shape (n_i, d), or ndarray (n, max_n, d)
            Training contact sets (NaN-padded arrays allowed).
        y : None
            Ignored.

        Returns
        -------
        self : BagOfContacts
            The fitted transformer.
        """
        X = check_contact_sets(X, ensure_non_empty=True)
        points = X.points
        if points.shape[0] == 0:
            raise ValueError(
                "BagOfContacts needs at least one contact to learn a dictionary; every "
                "training set is empty."
            )
        d = X.n_features
        self.variances_ = build_sigma0(
            d, self.sigma_p, self.sigma_n, self.sigma0, self.n_position_dims
        )
        if self.dictionary is not None:
            words = np.asarray(self.dictionary, dtype=np.float64)
            if words.ndim != 2 or words.shape[1] != d or words.shape[0] == 0:
                raise ValueError(
                    f"dictionary must be a non-empty (n_words, {d}) array matching the "
                    f"contacts' {d} features, got shape {words.shape}."
                )
            if not np.isfinite(words).all():
                raise ValueError("dictionary contains NaN or infinite values.")
            self.dictionary_ = words.copy()
            self.inertia_ = float("nan")
            self.n_words_ = int(words.shape[0])
            self.n_contact_features_ = int(d)
            return self
        n_distinct = np.unique(points, axis=0).shape[0]
        n_words = self.n_words
        if n_distinct < n_words:
            warnings.warn(
                f"The training contacts hold only {n_distinct} distinct values, fewer than "
                f"n_words={n_words}; the dictionary is reduced to {n_distinct} words.",
                UserWarning,
                stacklevel=2,
            )
            n_words = n_distinct
        km = KMeans(
            n_clusters=n_words,
            n_init=self.n_init,
            max_iter=self.max_iter,
            random_state=check_random_state(self.random_state),
        ).fit(points)
        self.dictionary_ = km.cluster_centers_
        self.inertia_ = float(km.inertia_)
        self.n_words_ = int(n_words)
        self.n_contact_features_ = int(d)
        return self

    def transform(self, X):
        """Bag-of-contacts feature vectors.

        Parameters
        ----------
        X : ContactSets, list of array-like of shape (n_i, d), or ndarray (n, max_n, d)
            Contact sets with the number of features seen in ``fit``.

        Returns
        -------
        ndarray of shape (n_samples, n_words_) or (n_samples, n_words_ + 1)
            Proportion of contacts per word (rows sum to one; zero rows for empty sets),
            followed by the constant 1 when ``bias=True``.
        """
        check_is_fitted(self, "dictionary_")
        X = check_contact_sets(X, n_features=self.n_contact_features_)
        counts = X.counts
        n_cols = self.n_words_ + (1 if self.bias else 0)
        out = np.zeros((len(X), n_cols))
        nonempty = counts > 0
        if X.points.shape[0]:
            w = soft_assignment(X.points, self.dictionary_, self.variances_, offsets=X.offsets)
            sums = np.add.reduceat(w, X.offsets[:-1][nonempty], axis=0)
            out[nonempty, : self.n_words_] = sums / counts[nonempty, None]
        if self.bias:
            out[:, -1] = 1.0
        return out

    def __skcontact_tags__(self):
        """Declared behaviour: row-wise when the dictionary is given.

        With a given dictionary, a set's features do not depend on the rows seen in fit, so
        a grid search may compute them once for all folds (skcontact.model_selection).

        Returns
        -------
        tags : ContactTags
            ``rowwise=(dictionary is not None)``.
        """
        return ContactTags(rowwise=self.dictionary is not None)

    def get_feature_names_out(self, input_features=None):
        """Names of the output features.

        Parameters
        ----------
        input_features : None
            Ignored (contact sets have no column names).

        Returns
        -------
        ndarray of str
            ``"bagofcontacts0"``, ..., ``"bagofcontacts{n_words_ - 1}"`` and, with
            ``bias=True``, ``"bagofcontacts_bias"``.
        """
        check_is_fitted(self, "dictionary_")
        names = [f"bagofcontacts{j}" for j in range(self.n_words_)]
        if self.bias:
            names.append("bagofcontacts_bias")
        return np.asarray(names, dtype=object)


class ExpChi2Kernel(TransformerMixin, CachedParamNamesMixin, BaseEstimator):
    """Exponential chi-squared kernel on histogram features (the paper's Exp chi2 baseline).

    ``fit`` keeps the training features; ``transform`` returns the Gram rows

    .. math::

        k(a, b) = \\exp\\Big(-\\gamma \\sum_l \\frac{(a_l - b_l)^2}{a_l + b_l}\\Big)

    against them (terms with ``a_l + b_l = 0`` count as 0), computed with
    :func:`sklearn.metrics.pairwise.chi2_kernel`. The paper's formula
    ``exp(-sum_l (a_l - b_l)^2 / (0.5 (a_l + b_l)))`` is ``gamma=2``. Use it on the
    **un-scaled** output of :class:`BagOfContacts` (the chi-squared distance needs
    non-negative inputs; do not put a ``StandardScaler`` in front of it).

    Parameters
    ----------
    gamma : float, default=1.0
        Scale of the chi-squared distance (``gamma=2`` reproduces the paper).

    Attributes
    ----------
    X_fit_ : ndarray of shape (n_train, n_features_in_)
        The training features.
    n_features_in_ : int
        Number of features seen in ``fit``.

    See Also
    --------
    BagOfContacts : The histogram features this kernel compares.

    Examples
    --------
    >>> import numpy as np
    >>> from sklearn.pipeline import make_pipeline
    >>> from sklearn.svm import SVC
    >>> from skcontact.kernels import BagOfContacts, ExpChi2Kernel
    >>> rng = np.random.default_rng(0)
    >>> X = [rng.normal(size=(rng.integers(2, 6), 6)) for _ in range(20)]
    >>> y = np.arange(20) % 2
    >>> clf = make_pipeline(
    ...     BagOfContacts(n_words=8, sigma_p=1.0, sigma_n=1.0, random_state=0),
    ...     ExpChi2Kernel(gamma=2.0),
    ...     SVC(kernel="precomputed"),
    ... ).fit(X, y)
    >>> clf.predict(X[:3]).shape
    (3,)
    """

    _parameter_constraints: ClassVar[dict] = {
        "gamma": [Interval(numbers.Real, 0, None, closed="left")]
    }

    def __init__(self, gamma=1.0):
        self.gamma = gamma

    def __sklearn_tags__(self):
        tags = super().__sklearn_tags__()
        tags.input_tags.positive_only = True
        tags.transformer_tags.preserves_dtype = ["float64"]
        return tags

    @staticmethod
    def _check_non_negative(X, name):
        negative = X < 0
        if negative.any():
            row, col = map(int, np.argwhere(negative)[0])
            raise ValueError(
                "Negative values in data passed to ExpChi2Kernel, which needs non-negative "
                f"features (histograms): {name} sample {row} has the value {X[row, col]:.6g} "
                f"in feature {col}. Use the un-scaled "
                "BagOfContacts output (no StandardScaler before ExpChi2Kernel)."
            )

    @_fit_context(prefer_skip_nested_validation=True)
    def fit(self, X, y=None):
        """Store the training features.

        Parameters
        ----------
        X : array-like of shape (n_train, n_features)
            Non-negative training features.
        y : None
            Ignored.

        Returns
        -------
        self : ExpChi2Kernel
            The fitted transformer.
        """
        X = validate_data(self, X, dtype=np.float64)
        self._check_non_negative(X, "training")
        self.X_fit_ = X
        return self

    def __skcontact_tags__(self):
        """Declared behaviour: a kernel on feature rows, exact per pair.

        Values depend only on the pair of feature rows (scikit-learn's chi2 kernel loops
        over pairs), so a grid search may compute one Gram matrix and slice it for every
        fold.

        Returns
        -------
        tags : ContactTags
            ``feature_kernel=True``.
        """
        return ContactTags(feature_kernel=True)

    def transform(self, X):
        """Gram rows against the training features.

        Parameters
        ----------
        X : array-like of shape (n_samples, n_features)
            Non-negative features.

        Returns
        -------
        ndarray of shape (n_samples, n_train)
            ``k(X[i], X_fit_[j])``.
        """
        check_is_fitted(self, "X_fit_")
        X = validate_data(self, X, dtype=np.float64, reset=False)
        self._check_non_negative(X, "input")
        # sklearn's compiled chi-squared loop needs writeable buffers (e.g. not memmaps).
        X = X if X.flags.writeable else X.copy()
        Y = self.X_fit_ if self.X_fit_.flags.writeable else self.X_fit_.copy()
        return chi2_kernel(X, Y, gamma=float(self.gamma))
