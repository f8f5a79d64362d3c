"""Low-overhead prediction with a fitted pipeline, for robot control loops.

``Pipeline.predict_proba`` of scikit-learn pays a fixed cost on every call (its fitted check
builds the tags of every step, about 70 microseconds) that is larger than the kernel work of
one candidate against a thousand training sets. :func:`online_predictor` wraps a fitted
pipeline in an object whose ``predict_proba``, ``decision_function`` and ``predict`` run the
same steps on the same values, validating the input once per call and taking the steps' own
fast paths where they have them, so results are bitwise those of the pipeline.
"""

from __future__ import annotations

from sklearn.pipeline import Pipeline
from sklearn.utils import get_tags
from sklearn.utils.validation import check_is_fitted

from ._contact_sets import ContactSets, check_contact_sets
from .features import ContactSummaryFeatures
from .frames import ContactFrameAligner
from .kernels import BagOfContacts, BhattacharyyaKernel
from .linear_model import KernelLogisticRegression

__all__ = ["OnlinePredictor", "online_predictor"]


def online_predictor(pipeline):
    """A low-overhead predictor for one or a few contact sets per call.

    Wraps a fitted :class:`~sklearn.pipeline.Pipeline` (e.g.
    ``make_pipeline(ContactFrameAligner(), BhattacharyyaKernel(), KernelLogisticRegression())``)
    for robot control loops: the returned object's methods give bitwise the results of the
    pipeline's methods of the same name, at a fraction of their fixed cost per call. See
    :class:`OnlinePredictor` for what is skipped and what is still checked.

    Parameters
    ----------
    pipeline : Pipeline
        A fitted pipeline whose first step takes contact sets (e.g. a
        :class:`~skcontact.frames.ContactFrameAligner`, a contact-set kernel, or a
        :class:`~skcontact.linear_model.KernelLogisticRegression` with a kernel object).

    Returns
    -------
    predictor : OnlinePredictor
        Calls the pipeline's steps directly; it keeps no copy of them, so a refit of the
        pipeline (or a step replaced with ``set_params``) takes effect on the next call.

    Raises
    ------
    TypeError
        If ``pipeline`` is not a :class:`~sklearn.pipeline.Pipeline` or its first step does
        not take contact sets.
    sklearn.exceptions.NotFittedError
        If the pipeline is not fitted.

    See Also
    --------
    OnlinePredictor : The returned object.

    Examples
    --------
    >>> import numpy as np
    >>> from sklearn.pipeline import make_pipeline
    >>> from skcontact.kernels import BhattacharyyaKernel
    >>> from skcontact.linear_model import KernelLogisticRegression
    >>> from skcontact.pipeline import online_predictor
    >>> rng = np.random.default_rng(0)
    >>> X = [rng.normal(scale=0.05 * (1 + i % 2), size=(5, 6)) for i in range(20)]
    >>> y = np.arange(20) % 2
    >>> model = make_pipeline(BhattacharyyaKernel(), KernelLogisticRegression()).fit(X, y)
    >>> predictor = online_predictor(model)
    >>> candidates = [rng.normal(scale=0.05, size=(4, 6))]
    >>> bool(np.array_equal(predictor.predict_proba(candidates), model.predict_proba(candidates)))
    True
    """
    return OnlinePredictor(pipeline)


def _is_passthrough(step):
    return step is None or (isinstance(step, str) and step == "passthrough")


def _takes_contact_sets(step):
    """Whether ``step`` takes contact sets (so that validating them first changes nothing)."""
    # The frame aligner and the bag-of-contacts / summary featurisers take contact sets
    # without declaring the ContactInputTags that kernels and kernel-object estimators have.
    if isinstance(step, ContactFrameAligner | BagOfContacts | ContactSummaryFeatures):
        return True
    return bool(getattr(get_tags(step).input_tags, "contact_sets", False))


class OnlinePredictor:
    """Predictions of a fitted pipeline at a low fixed cost per call (robot control loops).

    Create it with :func:`online_predictor`. Each call

    - validates and packs the contact sets once (:func:`~skcontact.utils.check_contact_sets`;
      errors name the sample), and hands the validated
      :class:`~skcontact.ContactSets` to the steps;
    - runs the pipeline's transformers in order, as ``Pipeline.predict_proba`` does (skipping
      ``"passthrough"`` steps), a :class:`~skcontact.kernels.BhattacharyyaKernel` through its
      path for validated sets (``transform`` without the conversion of its input and
      scikit-learn's ``set_output`` wrapper: intermediate results stay ndarrays);
    - hands the kernel's Gram rows to a
      :class:`~skcontact.linear_model.KernelLogisticRegression` (``kernel="precomputed"``)
      without validating them again (a non-finite value still raises, naming the sample).

    Any other step is called through its public method, so every fitted pipeline whose first
    step takes contact sets is served, with the same results as the pipeline, bit for bit.
    What is skipped is the pipeline's own fitted check on every call (the fitted check is
    done once, here; each step still refuses to run unfitted) and metadata routing (no
    extra parameters are passed).

    Parameters
    ----------
    pipeline : Pipeline
        A fitted pipeline, see :func:`online_predictor`.

    Attributes
    ----------
    pipeline : Pipeline
        The wrapped pipeline (not copied).
    classes_ : ndarray of shape (n_classes,)
        The final estimator's classes.

    See Also
    --------
    online_predictor : Builds this object.

    Examples
    --------
    >>> import numpy as np
    >>> from sklearn.pipeline import make_pipeline
    >>> from skcontact.frames import ContactFrameAligner
    >>> from skcontact.kernels import BhattacharyyaKernel
    >>> from skcontact.linear_model import KernelLogisticRegression
    >>> from skcontact.pipeline import online_predictor
    >>> rng = np.random.default_rng(0)
    >>> def grasp(spread):  # contact positions (m) and unit normals
    ...     normals = rng.normal(size=(5, 3))
    ...     normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    ...     return np.hstack([rng.normal(scale=spread, size=(5, 3)), normals])
    >>> X = [grasp(0.05 * (1 + i % 2)) for i in range(20)]
    >>> y = np.arange(20) % 2
    >>> model = make_pipeline(
    ...     ContactFrameAligner(), BhattacharyyaKernel(), KernelLogisticRegression()
    ... ).fit(X, y)
    >>> predictor = online_predictor(model)
    >>> predictor
    OnlinePredictor(steps: contactframealigner, bhattacharyyakernel, kernellogisticregression)
    >>> candidates = [grasp(0.05) for _ in range(3)]
    >>> predictor.predict(candidates).shape
    (3,)
    """

    def __init__(self, pipeline):
        if not isinstance(pipeline, Pipeline):
            raise TypeError(
                f"online_predictor needs a fitted sklearn.pipeline.Pipeline, got "
                f"{type(pipeline).__name__}."
            )
        check_is_fitted(pipeline)
        first = next((est for _, est in pipeline.steps if not _is_passthrough(est)), None)
        if first is None or not _takes_contact_sets(first):
            raise TypeError(
                "online_predictor serves pipelines whose first step takes contact sets (e.g. a "
                "ContactFrameAligner, a contact-set kernel, or a KernelLogisticRegression with a "
                f"kernel object); the first step is {type(first).__name__}."
            )
        self.pipeline = pipeline

    @property
    def classes_(self):
        """The final estimator's classes."""
        return self.pipeline.steps[-1][1].classes_

    def _final_input(self, X):
        """The final estimator and its input: ``X`` validated once, through the transformers."""
        steps = self.pipeline.steps
        X = check_contact_sets(X)
        for i in range(len(steps) - 1):
            step = steps[i][1]
            if _is_passthrough(step):
                continue
            if type(step) is BhattacharyyaKernel and type(X) is ContactSets:
                X = step._transform_validated(X)
            else:
                X = step.transform(X)
        return steps[-1][1], X

    def _final_scores(self, X):
        """``(final, its input, decision values or None)``.

        The decision values come from a :class:`KernelLogisticRegression`'s own fast path
        on the kernel step's Gram rows; None where that does not apply.
        """
        final, Xt = self._final_input(X)
        if type(final) is KernelLogisticRegression:
            K = final._online_rows(Xt)
            if K is not None:
                return final, Xt, final._scores_of_rows(K)
        return final, Xt, None

    def decision_function(self, X):
        """Decision values, bitwise those of the pipeline's ``decision_function``.

        Parameters
        ----------
        X : ContactSets, list of (n_i, d) arrays, or NaN-padded (n_samples, max_n, d) array
            The candidate contact sets (e.g. one per candidate grasp).

        Returns
        -------
        scores : ndarray of shape (n_samples,) or (n_samples, n_classes)
            The final estimator's decision values.
        """
        final, Xt, scores = self._final_scores(X)
        if scores is not None:
            return scores
        return final.decision_function(Xt)

    def predict_proba(self, X):
        """Class probabilities, bitwise those of the pipeline's ``predict_proba``.

        Parameters
        ----------
        X : ContactSets, list of (n_i, d) arrays, or NaN-padded (n_samples, max_n, d) array
            The candidate contact sets.

        Returns
        -------
        proba : ndarray of shape (n_samples, n_classes)
            Probabilities of the classes in the order of :attr:`classes_`.
        """
        final, Xt, scores = self._final_scores(X)
        if scores is not None:
            return final._proba_of_scores(scores)
        return final.predict_proba(Xt)

    def predict(self, X):
        """Predicted labels, equal to those of the pipeline's ``predict``.

        Parameters
        ----------
        X : ContactSets, list of (n_i, d) arrays, or NaN-padded (n_samples, max_n, d) array
            The candidate contact sets.

        Returns
        -------
        y_pred : ndarray of shape (n_samples,)
            The final estimator's predictions.
        """
        final, Xt, scores = self._final_scores(X)
        if scores is not None:
            return final._labels_of_scores(scores)
        return final.predict(Xt)

    def __repr__(self):
        names = ", ".join(name for name, _ in self.pipeline.steps)
        return f"OnlinePredictor(steps: {names})"
