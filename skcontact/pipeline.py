"""Low-overhead prediction with a fitted pipeline, for robot control loops.

``Pipeline.predict_proba`` of scikit-learn pays a fixed cost on every call (its fitted check
builds the tags of every step, about 70 microseconds) that is larger than the kernel work of
one candidate against a thousand training sets. :func:`online_predictor` wraps a fitted
pipeline in an object whose ``predict_proba``, ``decision_function`` and ``predict`` run the
same steps on the same values, validating the input once per call and taking the steps' own
fast paths where they have them, so results are bitwise those of the pipeline.
"""

from __future__ import annotations

import numpy as np
from sklearn.ensemble import VotingClassifier
from sklearn.pipeline import Pipeline
from sklearn.utils import get_tags
from sklearn.utils.validation import check_is_fitted

from ._contact_sets import ContactSets, check_contact_sets
from .features import ContactSummaryFeatures
from .frames import ContactFrameAligner
from .kernels import BagOfContacts, BhattacharyyaKernel
from .linear_model import KernelLogisticRegression

__all__ = ["OnlinePredictor", "OnlineVote", "online_predictor", "vote_decision_function"]

#: Floor of a vote's probabilities in its log-odds (keeps the decision function finite).
_TINY = np.finfo(np.float64).tiny


def vote_decision_function(proba):
    """Decision values of a soft vote from its probabilities.

    The log-odds ``log p_1 - log p_0`` for two classes, the logarithms of the probabilities
    for more, each probability floored at the smallest positive double so that the values
    stay finite. The predicted class is the one of the largest probability, so it is the
    sign (two classes) or the argmax (more) of these values, as for a single classifier.

    Parameters
    ----------
    proba : ndarray of shape (n_samples, n_classes)
        Averaged class probabilities.

    Returns
    -------
    scores : ndarray of shape (n_samples,) or (n_samples, n_classes)
        The decision values.

    Examples
    --------
    >>> import numpy as np
    >>> from skcontact.pipeline import vote_decision_function
    >>> vote_decision_function(np.array([[0.25, 0.75], [0.5, 0.5]])).round(4).tolist()
    [1.0986, 0.0]
    """
    log_proba = np.log(np.maximum(proba, _TINY))
    if log_proba.shape[1] == 2:
        return log_proba[:, 1] - log_proba[:, 0]
    return log_proba


def online_predictor(pipeline):
    """A low-overhead predictor for one or a few contact sets per call.

    Wraps a fitted :class:`~sklearn.pipeline.Pipeline` (e.g.
    ``make_pipeline(ContactFrameAligner(), BhattacharyyaKernel(), KernelLogisticRegression())``)
    for robot control loops: the returned object's methods give bitwise the results of the
    pipeline's methods of the same name, at a fraction of their fixed cost per call. See
    :class:`OnlinePredictor` for what is skipped and what is still checked. A soft
    :class:`~sklearn.ensemble.VotingClassifier` of such pipelines (the ``best_estimator_`` of
    a :class:`~skcontact.ContactClassifierCV` that votes) gives an :class:`OnlineVote`.

    Parameters
    ----------
    pipeline : Pipeline or VotingClassifier
        A fitted pipeline whose first step takes contact sets (e.g. a
        :class:`~skcontact.frames.ContactFrameAligner`, a contact-set kernel, or a
        :class:`~skcontact.linear_model.KernelLogisticRegression` with a kernel object), or a
        fitted ``VotingClassifier(voting="soft")`` of such pipelines.

    Returns
    -------
    predictor : OnlinePredictor or OnlineVote
        Calls the pipeline's steps directly; it keeps no copy of them, so a refit of the
        pipeline (or a step replaced with ``set_params``) takes effect on the next call.

    Raises
    ------
    TypeError
        If ``pipeline`` is not a :class:`~sklearn.pipeline.Pipeline` or a soft
        ``VotingClassifier`` of them, or a pipeline's first step does not take contact sets.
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
    if isinstance(pipeline, VotingClassifier):
        return OnlineVote(pipeline)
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


class OnlineVote:
    """Predictions of a fitted soft vote of pipelines at a low fixed cost per call.

    Create it with :func:`online_predictor` from a fitted
    ``VotingClassifier(voting="soft")`` whose estimators are pipelines that
    :class:`OnlinePredictor` serves (e.g. the ``best_estimator_`` of a voting
    :class:`~skcontact.ContactClassifierCV`). Each call validates the contact sets once,
    runs every member through its :class:`OnlinePredictor` and averages their probabilities
    as the vote does, so ``predict_proba`` and ``predict`` are bitwise the vote's and
    ``decision_function`` is bitwise ``ContactClassifierCV.decision_function``
    (:func:`vote_decision_function`).

    Parameters
    ----------
    vote : VotingClassifier
        A fitted soft vote, see :func:`online_predictor`.

    Attributes
    ----------
    vote : VotingClassifier
        The wrapped vote (not copied; a refit takes effect on the next call).
    classes_ : ndarray of shape (n_classes,)
        The vote's classes.

    See Also
    --------
    online_predictor : Builds this object.
    OnlinePredictor : The predictor of each member.

    Examples
    --------
    >>> import numpy as np
    >>> from sklearn.ensemble import VotingClassifier
    >>> from sklearn.pipeline import make_pipeline
    >>> from skcontact.kernels import BhattacharyyaKernel
    >>> from skcontact.linear_model import KernelLogisticRegression
    >>> from skcontact.pipeline import online_predictor
    >>> rng = np.random.default_rng(0)
    >>> X = [rng.normal(scale=0.05 * (1 + i % 2), size=(5, 6)) for i in range(20)]
    >>> y = np.arange(20) % 2
    >>> members = [
    ...     (f"sigma_p={s}", make_pipeline(BhattacharyyaKernel(sigma_p=s), KernelLogisticRegression()))
    ...     for s in (0.02, 0.1)
    ... ]
    >>> vote = VotingClassifier(members, voting="soft").fit(X, y)
    >>> predictor = online_predictor(vote)
    >>> predictor
    OnlineVote(members: sigma_p=0.02, sigma_p=0.1)
    >>> candidates = [rng.normal(scale=0.05, size=(4, 6))]
    >>> bool(np.array_equal(predictor.predict_proba(candidates), vote.predict_proba(candidates)))
    True
    """

    def __init__(self, vote):
        if not isinstance(vote, VotingClassifier) or vote.voting != "soft":
            raise TypeError(
                "OnlineVote needs a fitted VotingClassifier with voting='soft', got "
                f"{type(vote).__name__}"
                + (f" with voting={vote.voting!r}." if isinstance(vote, VotingClassifier) else ".")
            )
        check_is_fitted(vote)
        self.vote = vote
        self._members_of(vote.estimators_)

    def _members_of(self, estimators):
        self._estimators = estimators
        self._members = [OnlinePredictor(est) for est in estimators]

    @property
    def classes_(self):
        """The vote's classes."""
        return self.vote.classes_

    def predict_proba(self, X):
        """Class probabilities, bitwise those of the vote's ``predict_proba``.

        Parameters
        ----------
        X : ContactSets, list of (n_i, d) arrays, or NaN-padded (n_samples, max_n, d) array
            The candidate contact sets.

        Returns
        -------
        proba : ndarray of shape (n_samples, n_classes)
            The members' probabilities averaged with the vote's weights, in the order of
            :attr:`classes_`.
        """
        if self.vote.estimators_ is not self._estimators:  # refitted since the last call
            self._members_of(self.vote.estimators_)
        X = check_contact_sets(X)
        probas = np.asarray([member.predict_proba(X) for member in self._members])
        return np.average(probas, axis=0, weights=self.vote._weights_not_none)

    def decision_function(self, X):
        """Decision values of the vote, as :func:`vote_decision_function` of its probabilities.

        Parameters
        ----------
        X : ContactSets, list of (n_i, d) arrays, or NaN-padded (n_samples, max_n, d) array
            The candidate contact sets.

        Returns
        -------
        scores : ndarray of shape (n_samples,) or (n_samples, n_classes)
            Log-odds (two classes) or log-probabilities (more).
        """
        return vote_decision_function(self.predict_proba(X))

    def predict(self, X):
        """Predicted labels, equal to those of the vote's ``predict``.

        Parameters
        ----------
        X : ContactSets, list of (n_i, d) arrays, or NaN-padded (n_samples, max_n, d) array
            The candidate contact sets.

        Returns
        -------
        y_pred : ndarray of shape (n_samples,)
            The class of the largest averaged probability.
        """
        return self.vote.le_.inverse_transform(np.argmax(self.predict_proba(X), axis=1))

    def __repr__(self):
        names = ", ".join(name for name, _ in self.vote.estimators)
        return f"OnlineVote(members: {names})"
