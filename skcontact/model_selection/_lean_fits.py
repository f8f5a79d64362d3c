"""Lean inner-fold fits of the classifier steps that follow a shared first step.

The paper's protocol fits ~10^5 small kernel logistic regressions per method (36 settings x 5
inner folds per drawn training set). Once the first step's output is shared (see
:mod:`~skcontact.model_selection._search`), most of a fit's time is scikit-learn's per-call
work: cloning, parameter validation, input checks and, for a ``StandardScaler``, dataframe
detection; the compiled Newton solve is the smaller part. For the later steps the protocol
uses, :func:`lean_fold_fits` fits and scores one (candidate, fold) from the same numbers
with the same operations as ``clone(rest).fit(...)`` followed by ``predict``, so every inner
score is bitwise the one of the regular fit; it validates each candidate's parameters once.

Served ``rest`` steps (anything else returns ``None`` and takes the regular path):

* ``KernelLogisticRegression(kernel="precomputed")`` on a shared Gram matrix;
* ``KernelLogisticRegression(kernel="linear")`` on shared feature rows, optionally after a
  default ``StandardScaler()`` (the bag-of-features baseline).
"""

import numpy as np
from sklearn.base import clone
from sklearn.pipeline import Pipeline
from sklearn.preprocessing import StandardScaler

from ..linear_model import KernelLogisticRegression
from ..linear_model._logistic import _is_plain_finite_matrix
from ..linear_model._newton import _CHORD_START, _STATUS, _newton_block

#: Switch for tests, which compare the lean scores with the regular fits.
_LEAN_FITS = True

_EPS = np.finfo(np.float64).eps


def _is_default_scaler(step):
    return (
        type(step) is StandardScaler
        and step.with_mean is True
        and step.with_std is True
        and step.copy is True
    )


def _served_parts(rest, kind):
    """``(scaler?, classifier step name or None)`` if ``rest`` is served, else None."""
    if isinstance(rest, Pipeline):
        if rest.memory is not None or len(rest.steps) != 2 or kind != "rowwise":
            return None
        (_, scaler), (name, klr) = rest.steps
        if not _is_default_scaler(scaler):
            return None
        return True, name, klr
    return False, None, rest


def lean_fold_fits(rest, kind, candidate_params, Z, y, folds):
    """Fits and scores equal to ``clone(rest)``'s regular ``fit`` and ``score``, or None.

    Parameters
    ----------
    rest : estimator
        The later steps (a bare classifier or a pipeline), unfitted.
    kind : {"pairwise", "rowwise"}
        How the shared first-step outputs are sliced: a Gram matrix ``Z[train][:, train]`` or
        feature rows ``Z[train]``.
    candidate_params : list of dict
        Per candidate, the parameters set on ``clone(rest)``.
    Z : dict
        Per candidate index, that candidate's shared output (it is only read).
    y : ndarray
        The labels of the rows of the shared outputs.
    folds : list of (ndarray, ndarray)
        The inner folds' ``(train, test)`` row indices.

    Returns
    -------
    object or None
        With ``fitted = fits.fit(c, f)`` (candidate ``c`` fitted on fold ``f``'s training
        rows) and ``fits.score(fitted, c, f)`` (its accuracy on the fold's test rows); each raises
        what the regular fit or predict would raise. None when the steps or the data are not
        served (or :data:`_LEAN_FITS` is off).
    """
    if not _LEAN_FITS or kind not in ("pairwise", "rowwise"):
        return None
    parts = _served_parts(rest, kind)
    if parts is None:
        return None
    scaled, klr_name, klr = parts
    if type(klr) is not KernelLogisticRegression:
        return None
    expected = "precomputed" if kind == "pairwise" and not scaled else "linear"
    if klr.kernel != expected or klr.class_weight is not None or klr.warm_start:
        return None
    if klr.kernel == "linear" and klr.kernel_params is not None:
        return None
    y = np.asarray(y)
    if not (y.ndim == 1 and y.dtype.kind in "biu"):
        return None  # other label types go through scikit-learn's target checks
    models = []
    distinct = {}  # candidates with the same classifier parameters share one (read-only) model
    for params in candidate_params:
        if klr_name is not None:
            prefix = klr_name + "__"
            if any(not k.startswith(prefix) for k in params):
                return None  # a scaler parameter is searched
            params = {k[len(prefix) :]: v for k, v in params.items()}
        key = tuple((k, type(v).__qualname__, repr(v)) for k, v in sorted(params.items()))
        if key in distinct:
            models.append(distinct[key])
            continue
        model = distinct[key] = clone(klr).set_params(**clone(params, safe=False))
        if model.kernel != expected or model.class_weight is not None or model.warm_start:
            return None
        try:
            model._validate_params()
            model._check_params()
        except Exception:
            return None  # the regular path reports invalid parameters per fit
        models.append(model)
    for out in {id(v): v for v in Z.values()}.values():
        if not _is_plain_finite_matrix(out):
            return None
    folds = _Folds(folds, y)
    if kind == "pairwise":
        return _PairwiseFits(models, Z, folds)
    return _RowwiseFits(models, Z, folds, scaled)


class _Folds:
    """The inner folds' index arrays and labels, encoded once as ``fit`` encodes them."""

    def __init__(self, folds, y):
        self.train = [np.asarray(tr) for tr, _ in folds]
        self.test = [np.asarray(te) for _, te in folds]
        self.y_test = [y[te] for te in self.test]
        self.labels = [np.unique(y[tr], return_inverse=True) for tr in self.train]
        self.binary = all(classes.shape[0] == 2 for classes, _ in self.labels)
        if self.binary:
            # The compiled fits' labels in {-1, +1} (the positive class is classes[1]).
            self.y_pm = [np.where(y_idx == 1, 1.0, -1.0) for _, y_idx in self.labels]

    def classes(self, f):
        """Fold ``f``'s classes and training label indices (at least two classes)."""
        classes, y_idx = self.labels[f]
        if classes.shape[0] < 2:
            raise ValueError(
                "KernelLogisticRegression needs samples of at least 2 classes in the data, "
                f"but the data contains only one class: {classes[0]!r}."
            )
        return classes, y_idx


def _fit_dual(model, K, folds, f):
    """``KernelLogisticRegression.fit`` on a checked square Gram: (classes, coef, intercept)."""
    classes, y_idx = folds.classes(f)
    K = KernelLogisticRegression._symmetric_gram(K)
    n_problems = 1 if classes.shape[0] == 2 else classes.shape[0]
    coef, intercept, _ = model._solve(K, y_idx, np.ones(K.shape[0]), n_problems)
    return classes, coef, intercept


def _accuracy(classes, coef, intercept, K_test, y_test):
    """What ``score`` (accuracy of ``predict``) gives for the test Gram rows ``K_test``."""
    with np.errstate(over="ignore", invalid="ignore"):
        scores = K_test @ coef.T + intercept
    if not np.isfinite(scores).all():
        i = int(np.argwhere(~np.isfinite(scores))[0][0])
        raise ValueError(  # decision_function's error
            f"The decision value of sample {i} is not finite: its kernel values (up to "
            f"{float(np.abs(K_test[i]).max()):.3g}) overflow; check the scale of the input."
        )
    if coef.shape[0] == 1:
        pred = classes[(scores.ravel() > 0).astype(np.intp)]
    else:
        pred = classes[np.argmax(scores, axis=1)]
    # (the mean of a boolean array, as accuracy_score's np.average computes it)
    return np.count_nonzero(pred == y_test) / pred.shape[0]


class _PairwiseFits:
    """Fit on ``Z[c][train][:, train]``, score on ``Z[c][test][:, train]``.

    For binary labels a fold is fitted by one compiled call
    (:func:`~skcontact.linear_model._newton._newton_block`: slicing, symmetrising and the
    Newton solve, without the GIL); the rare fold that needs more (a shifted indefinite Gram,
    an error to raise) is fitted again through ``KernelLogisticRegression``'s own code.
    """

    def __init__(self, models, Z, folds):
        self.models, self.Z, self.folds = models, Z, folds

    def _block(self, c, f):
        tr = self.folds.train[f]
        return self.Z[c][tr[:, None], tr]

    def fit(self, c, f):
        if not self.folds.binary:
            return _fit_dual(self.models[c], self._block(c, f), self.folds, f)
        model = self.models[c]
        theta, b, n_iter, code = _newton_block(
            self.Z[c],
            self.folds.train[f],
            self.folds.y_pm[f],
            float(model.C),
            bool(model.fit_intercept),
            float(model.tol),
            int(model.max_iter),
            _CHORD_START,
        )
        coef = theta.reshape(1, -1)
        intercept = np.array([b])
        if (
            code < 0
            or _STATUS[code] == "not_pd"
            or not (np.isfinite(coef).all() and np.isfinite(intercept).all())
        ):
            # Not symmetric, not positive definite or diverged: KLR's code raises or
            # shifts the Gram matrix (and warns) exactly as the regular fit does.
            return _fit_dual(model, self._block(c, f), self.folds, f)
        KernelLogisticRegression._warn_status(
            _STATUS[code], n_iter, int(model.max_iter), float(model.tol)
        )
        return self.folds.labels[f][0], coef, intercept

    def score(self, fitted, c, f):
        classes, coef, intercept = fitted
        tr, te = self.folds.train[f], self.folds.test[f]
        return _accuracy(classes, coef, intercept, self.Z[c][te[:, None], tr], self.folds.y_test[f])


class _RowwiseFits:
    """Linear-kernel fits on the (optionally standardised) rows ``Z[c][train]``."""

    def __init__(self, models, Z, folds, scaled):
        self.models, self.Z, self.folds, self.scaled = models, Z, folds, scaled

    def fit(self, c, f):
        train = self.folds.train[f]
        X_train = self.Z[c][train]
        mean = scale = None
        if self.scaled:
            mean, scale = _standard_scaler_stats(X_train)
            X_train = (X_train - mean) / scale
        with np.errstate(over="ignore", invalid="ignore"):
            K = X_train @ X_train.T  # the same product (same operands) as linear_kernel
        if not np.isfinite(K).all():
            _regular_linear_fit(self.models[c], X_train, self.folds.labels[f])
        fitted = _fit_dual(self.models[c], K, self.folds, f)
        return fitted, X_train, mean, scale

    def score(self, fitted, c, f):
        (classes, coef, intercept), X_train, mean, scale = fitted
        X_test = self.Z[c][self.folds.test[f]]
        if self.scaled:
            X_test = (X_test - mean) / scale
        with np.errstate(over="ignore", invalid="ignore"):
            K_test = X_test @ X_train.T
        if not np.isfinite(K_test).all():
            i, j = (int(v) for v in np.argwhere(~np.isfinite(K_test))[0])
            raise ValueError(  # the linear kernel's error in predict
                f"kernel='linear' gives a non-finite value for sample {i}: K[{i}, {j}] = "
                f"{K_test[i, j]}. Rescale the features or change kernel_params."
            )
        return _accuracy(classes, coef, intercept, K_test, self.folds.y_test[f])


def _regular_linear_fit(model, X_train, labels):
    """Raise the error the regular fit raises for a non-finite linear Gram matrix."""
    classes, y_idx = labels
    clone(model).fit(X_train, classes[y_idx])
    raise AssertionError("the regular fit accepted a non-finite Gram matrix")  # pragma: no cover


def _standard_scaler_stats(X):
    """``StandardScaler().fit(X)``'s ``mean_`` and ``scale_`` for finite float64 rows.

    The same operations as scikit-learn's first pass of ``_incremental_mean_and_var``
    (a corrected two-pass variance), ``_is_constant_feature`` and ``_handle_zeros_in_scale``,
    so the standardised features are bitwise scikit-learn's (checked by the tests).
    """
    n = float(X.shape[0])
    total = np.sum(X, axis=0)
    mean = total / n
    temp = X - total / n
    correction = np.sum(temp, axis=0)
    temp **= 2
    unnormalized = np.sum(temp, axis=0)
    unnormalized -= correction**2 / n
    var = unnormalized / n
    constant = var <= n * _EPS * var + (n * mean * _EPS) ** 2
    scale = np.sqrt(var)
    scale[constant] = 1.0
    return mean, scale
