"""The result of the learning-curve protocol: :class:`LearningCurveResult` and its serialisation.

It holds the per-sample accuracies of :func:`~skcontact.model_selection.contact_learning_curve`
and converts them to and from JSON-ready dictionaries and :mod:`pandas` frames.
"""

import numbers
from dataclasses import dataclass, field

import numpy as np

from .._optional import import_optional


# ---------------------------------------------------------------------------- result object
@dataclass(repr=False)
class LearningCurveResult:
    """Outcome of :func:`contact_learning_curve`.

    Parameters
    ----------
    train_sizes : ndarray of shape (n_sizes,)
        Training-set sizes, increasing.
    mean_accuracy : ndarray of shape (n_sizes,)
        Mean over the tested samples of their per-sample accuracy, in [0, 1].
    stderr_accuracy : ndarray of shape (n_sizes,)
        Standard error of that mean: the sample standard deviation (``ddof=1``) of the
        per-sample accuracies divided by the square root of the number of tested samples
        (NaN with fewer than two tested samples).
    per_sample_accuracy : ndarray of shape (n_sizes, n_samples)
        Fraction of the classifiers (over resamples, and over outer folds if a sample is in
        several test folds) that predicted the sample correctly; NaN for a sample that was in
        no test fold.
    test_counts : ndarray of shape (n_sizes, n_samples)
        Number of predictions behind each entry of ``per_sample_accuracy``.
    selected_params : list of dict
        One record per fitted classifier, ordered by size, fold and resample, with keys
        ``"size"``, ``"fold"``, ``"resample"``, ``"params"`` (the hyperparameters used),
        ``"searched"`` (whether they came from a grid search on that training set rather
        than from the fixed-parameter rule) and ``"inner_score"`` (mean inner
        cross-validation score of the selected setting, ``None`` without a search). Empty
        when no ``param_grid`` was given.
    n_folds : int
        Number of outer folds.
    n_resamples : int
        Number of training sets drawn per fold and size.

    Attributes
    ----------
    n_tested : ndarray of shape (n_sizes,)
        Number of samples that were in at least one test fold.

    Examples
    --------
    >>> import numpy as np
    >>> from skcontact.model_selection import LearningCurveResult
    >>> res = LearningCurveResult(
    ...     train_sizes=np.array([10]), mean_accuracy=np.array([0.5]),
    ...     stderr_accuracy=np.array([0.25]), per_sample_accuracy=np.array([[0.25, 0.75]]),
    ...     test_counts=np.array([[4, 4]]), selected_params=[], n_folds=2, n_resamples=4)
    >>> LearningCurveResult.from_dict(res.to_dict()).mean_accuracy.tolist()
    [0.5]
    """

    train_sizes: np.ndarray
    mean_accuracy: np.ndarray
    stderr_accuracy: np.ndarray
    per_sample_accuracy: np.ndarray
    test_counts: np.ndarray
    selected_params: list = field(default_factory=list)
    n_folds: int = 0
    n_resamples: int = 0

    @property
    def n_tested(self):
        """Number of samples that were in at least one test fold, per size."""
        return np.sum(np.asarray(self.test_counts) > 0, axis=1)

    def __repr__(self):
        sizes = np.asarray(self.train_sizes).tolist()
        acc = np.round(np.asarray(self.mean_accuracy, dtype=float), 4).tolist()
        return (
            f"LearningCurveResult(train_sizes={sizes}, mean_accuracy={acc}, "
            f"n_folds={self.n_folds}, n_resamples={self.n_resamples})"
        )

    def to_dict(self):
        """Return a JSON-serialisable dictionary (NaN becomes ``None``).

        Hyperparameter values that are not JSON types (e.g. estimator objects in a grid)
        are stored as their ``repr``.

        Returns
        -------
        dict
            Keys ``train_sizes``, ``mean_accuracy``, ``stderr_accuracy``,
            ``per_sample_accuracy``, ``test_counts``, ``selected_params``, ``n_folds``,
            ``n_resamples``.
        """
        return {
            "train_sizes": [int(s) for s in self.train_sizes],
            "mean_accuracy": _float_list(self.mean_accuracy),
            "stderr_accuracy": _float_list(self.stderr_accuracy),
            "per_sample_accuracy": [_float_list(row) for row in self.per_sample_accuracy],
            "test_counts": np.asarray(self.test_counts, dtype=np.int64).tolist(),
            "selected_params": [_jsonable(rec) for rec in self.selected_params],
            "n_folds": int(self.n_folds),
            "n_resamples": int(self.n_resamples),
        }

    @classmethod
    def from_dict(cls, data):
        """Rebuild a result from the output of :meth:`to_dict` (e.g. read back from JSON).

        Parameters
        ----------
        data : dict
            As returned by :meth:`to_dict`.

        Returns
        -------
        LearningCurveResult
        """

        def floats(values):
            return np.array([np.nan if v is None else v for v in values], dtype=float)

        per_sample = np.array(
            [floats(row) for row in data["per_sample_accuracy"]], dtype=float
        ).reshape(len(data["train_sizes"]), -1)
        return cls(
            train_sizes=np.asarray(data["train_sizes"], dtype=np.int64),
            mean_accuracy=floats(data["mean_accuracy"]),
            stderr_accuracy=floats(data["stderr_accuracy"]),
            per_sample_accuracy=per_sample,
            test_counts=np.asarray(data["test_counts"], dtype=np.int64).reshape(per_sample.shape),
            selected_params=list(data.get("selected_params", [])),
            n_folds=int(data.get("n_folds", 0)),
            n_resamples=int(data.get("n_resamples", 0)),
        )

    def to_frame(self):
        """Return the curve as a :class:`pandas.DataFrame`, one row per training size.

        Returns
        -------
        pandas.DataFrame
            Columns ``train_size``, ``mean_accuracy``, ``stderr_accuracy``, ``n_tested``.
        """
        pd = import_optional(
            "pandas", extra="io", purpose="LearningCurveResult.to_frame (or use to_dict())"
        )
        return pd.DataFrame(
            {
                "train_size": np.asarray(self.train_sizes, dtype=np.int64),
                "mean_accuracy": np.asarray(self.mean_accuracy, dtype=float),
                "stderr_accuracy": np.asarray(self.stderr_accuracy, dtype=float),
                "n_tested": self.n_tested,
            }
        )


def _float_list(values):
    return [None if not np.isfinite(v) else float(v) for v in np.asarray(values, dtype=float)]


def _jsonable(value):
    if value is None or isinstance(value, bool | str):
        return value
    if isinstance(value, np.bool_):
        return bool(value)
    if isinstance(value, numbers.Integral):
        return int(value)
    if isinstance(value, numbers.Real):
        value = float(value)
        return value if np.isfinite(value) else None
    if isinstance(value, np.ndarray):
        return [_jsonable(v) for v in value.tolist()]
    if isinstance(value, list | tuple):
        return [_jsonable(v) for v in value]
    if isinstance(value, dict):
        return {str(k): _jsonable(v) for k, v in value.items()}
    return repr(value)
