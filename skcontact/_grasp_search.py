"""Choosing a grasp in closed loop: feel the contacts of each candidate, then lift or re-grasp.

The grasping sibling of :class:`~skcontact.placement.PlacementSearch`. For an object, the
hand closes on every candidate approach (in simulation, :class:`~skcontact.datasets.
JacoGraspScene`), the contacts it feels are scored, and only the chosen candidate is
lifted; when the lift fails the next best candidate is tried, up to a re-grasp budget.
"""

from __future__ import annotations

import numbers
import time
from dataclasses import dataclass
from typing import ClassVar

import numpy as np
from sklearn.base import BaseEstimator, _fit_context
from sklearn.utils import check_random_state
from sklearn.utils._param_validation import HasMethods, Interval, StrOptions

from ._contact_sets import ContactSets
from ._estimator import CachedParamNamesMixin

__all__ = ["GraspSearch", "GraspSearchResult"]

RULES = ("learned", "analytic", "random", "oracle")


@dataclass
class GraspSearchResult:
    """The outcome of one :meth:`GraspSearch.search` on an object.

    Parameters
    ----------
    object_name : str
        The object.
    approaches : list of GraspApproach
        The candidates, in generation order.
    contacts : ContactSets
        Palm-frame contacts felt at the end of closing on each candidate.
    scores : ndarray of shape (n_candidates,)
        The rule's score of every candidate (probability, epsilon quality, random draw or
        the oracle's outcome).
    ranking : ndarray of shape (n_candidates,) of int
        Candidates from best to worst score.
    attempts : list of (int, bool)
        ``(candidate index, held)`` of every executed lift, in order.
    decision_seconds : float
        Mean time per candidate from contacts to score (excluding the simulation).

    Examples
    --------
    >>> result = search.search("box_medium")  # doctest: +SKIP
    >>> result.success, result.n_attempts  # doctest: +SKIP

    See :class:`GraspSearch` for the parameters.
    """

    object_name: str
    approaches: list
    contacts: ContactSets
    scores: np.ndarray
    ranking: np.ndarray
    attempts: list
    decision_seconds: float

    @property
    def best_index(self):
        """Index of the first candidate lifted."""
        return int(self.ranking[0])

    @property
    def first_success(self):
        """Whether the first executed lift held the object."""
        return bool(self.attempts[0][1])

    @property
    def success(self):
        """Whether some lift within the budget held the object."""
        return any(held for _, held in self.attempts)

    @property
    def n_attempts(self):
        """Lifts executed (up to and including the first success)."""
        return len(self.attempts)


def _positive_column(classifier, n_columns):
    classes = getattr(classifier, "classes_", None)
    if classes is not None:
        classes = list(np.asarray(classes).tolist())
        for label in (1, True):
            if label in classes:
                return classes.index(label)
    if n_columns == 2:
        return 1
    raise ValueError(
        "Cannot tell which predict_proba column is the 'held' class: the classifier's "
        f"classes_ are {classes!r}; use labels {{0, 1}} with 1 = held."
    )


class GraspSearch(CachedParamNamesMixin, BaseEstimator):
    """Closed-loop grasp selection: close on candidates, score their contacts, lift the best.

    For an object, ``n_candidates`` approaches are drawn (``candidates``, default: the
    scene's :meth:`~skcontact.datasets.JacoGraspScene.sample_approaches`); the hand closes on
    each and the palm-frame contacts are scored by ``rule``:

    - ``"learned"``: the classifier's probability of a held grasp (``predict_proba``, class 1);
    - ``"analytic"``: the GraspIt-style epsilon quality of the same contacts
      (:func:`~skcontact.datasets.grasp_quality`, about the object's true centre of mass,
      friction ``mu``);
    - ``"random"``: a uniform random order;
    - ``"oracle"``: the outcome of lifting each candidate (every lift is simulated: the
      best any rule could do with these candidates).

    Candidates are lifted in order of decreasing score (ties: generation order) until one
    holds or ``max_attempts`` lifts were made. The search is stateless: :meth:`fit` only
    validates the parameters, :meth:`search` fits them first if needed.

    Parameters
    ----------
    classifier : fitted classifier or None, default=None
        Has ``predict_proba`` on palm-frame :class:`~skcontact.ContactSets` (``d = 6``), e.g.
        a pipeline of :class:`~skcontact.BhattacharyyaKernel` and
        :class:`~skcontact.KernelLogisticRegression` fitted on
        :func:`~skcontact.datasets.make_hand_grasping`. Required for ``rule="learned"``.
    rule : {"learned", "analytic", "random", "oracle"}, default="learned"
        How candidates are ranked.
    n_candidates : int, default=10
        Candidate approaches per object.
    max_attempts : int, default=3
        Re-grasp budget: the most lifts per object.
    candidates : callable, default=None
        ``candidates(scene, n, random_state) -> list of GraspApproach``; None uses
        ``scene.sample_approaches``.
    mu : float, default=1.0
        Friction coefficient of the analytic rule (MuJoCo uses the larger of the two geoms'
        frictions: the hand's is 1).
    random_state : int, RandomState instance or None, default=None
        Seed of the candidates and of the random rule.

    Examples
    --------
    >>> import numpy as np
    >>> from skcontact import GraspSearch
    >>> class ManyContacts:  # stand-in classifier: more contacts, more likely held
    ...     classes_ = np.array([0, 1])
    ...     def predict_proba(self, X):
    ...         p = 1 - np.exp(-np.asarray(X.counts) / 4.0)
    ...         return np.c_[1 - p, p]
    >>> search = GraspSearch(ManyContacts(), n_candidates=3, random_state=0)
    >>> result = search.search("box_small")  # closes the Jaco hand 3 times in MuJoCo
    >>> result.n_attempts <= 3, len(result.scores)
    (True, 3)
    """

    _parameter_constraints: ClassVar[dict] = {
        "classifier": [HasMethods(["predict_proba"]), None],
        "rule": [StrOptions(set(RULES))],
        "n_candidates": [Interval(numbers.Integral, 1, None, closed="left")],
        "max_attempts": [Interval(numbers.Integral, 1, None, closed="left")],
        "candidates": [callable, None],
        "mu": [Interval(numbers.Real, 0, None, closed="left")],
        "random_state": ["random_state"],
    }

    def __init__(
        self,
        classifier=None,
        *,
        rule="learned",
        n_candidates=10,
        max_attempts=3,
        candidates=None,
        mu=1.0,
        random_state=None,
    ):
        self.classifier = classifier
        self.rule = rule
        self.n_candidates = n_candidates
        self.max_attempts = max_attempts
        self.candidates = candidates
        self.mu = mu
        self.random_state = random_state

    @_fit_context(prefer_skip_nested_validation=True)
    def fit(self, X=None, y=None):
        """Validate the parameters (the search itself has nothing to learn).

        Parameters
        ----------
        X, y : ignored
            Present for API consistency.

        Returns
        -------
        self : GraspSearch
            The validated search.
        """
        if self.rule == "learned" and self.classifier is None:
            raise ValueError(
                "rule='learned' needs a fitted classifier: pass classifier=... (a model with "
                "predict_proba on palm-frame contacts) or choose another rule."
            )
        self.fitted_ = True
        return self

    def _scores(self, contacts, closed, scene, rng, outcomes):
        from .datasets._grasp_quality import grasp_quality

        n = len(closed)
        if self.rule == "learned":
            t0 = time.perf_counter()
            proba = np.asarray(self.classifier.predict_proba(contacts))
            scores = proba[:, _positive_column(self.classifier, proba.shape[1])].astype(float)
            scores[contacts.counts == 0] = 0.0
            return scores, (time.perf_counter() - t0) / n, None
        if self.rule == "analytic":
            t0 = time.perf_counter()
            scores = np.array(
                [
                    grasp_quality(
                        c.contacts[:, :3],
                        c.contacts[:, 3:],
                        c.center_of_mass,
                        c.max_radius,
                        mu=self.mu,
                    ).epsilon
                    if len(c.contacts)
                    else 0.0
                    for c in closed
                ]
            )
            return scores, (time.perf_counter() - t0) / n, None
        if self.rule == "random":
            return rng.uniform(size=n), 0.0, None
        if outcomes is None:
            outcomes = np.array([scene.lift(c) for c in closed], dtype=bool)
        return outcomes.astype(float), 0.0, outcomes

    def search(self, scene, random_state=None):
        """Close on every candidate, rank them by ``rule`` and lift until one holds.

        Parameters
        ----------
        scene : JacoGraspScene or str
            The scene of the object (or an object name of
            :data:`~skcontact.datasets.HAND_OBJECTS`).
        random_state : int, RandomState instance or None, default=None
            Overrides ``self.random_state`` for this search.

        Returns
        -------
        GraspSearchResult
            Candidates, contacts, scores, ranking and the executed lifts.
        """
        if not hasattr(self, "fitted_"):
            self.fit()
        from .datasets._jaco import JacoGraspScene

        if isinstance(scene, str):
            scene = JacoGraspScene(scene)
        rng = check_random_state(self.random_state if random_state is None else random_state)
        if self.candidates is None:
            approaches = scene.sample_approaches(self.n_candidates, random_state=rng)
        else:
            approaches = list(self.candidates(scene, self.n_candidates, rng))
        if not approaches:
            raise ValueError("The candidate generator returned no approach.")
        closed = [scene.close(a) for a in approaches]
        return self.select(scene, closed, random_state=rng)

    def select(self, scene, closed, *, outcomes=None, random_state=None):
        """Rank already closed candidates by ``rule`` and lift until one holds.

        :meth:`search` calls this after closing the hand on every candidate; call it directly
        to compare rules on the same closings.

        Parameters
        ----------
        scene : JacoGraspScene
            The scene the candidates were closed in.
        closed : list of ClosedGrasp
            The candidates (results of ``scene.close``).
        outcomes : array-like of shape (n_candidates,) of bool, default=None
            Known lift outcomes of the candidates (e.g. from an earlier ``scene.lift``; the
            simulation is deterministic, so they equal a new lift); None simulates the lifts
            that are executed (and, for ``rule="oracle"``, every lift).
        random_state : int, RandomState instance or None, default=None
            Overrides ``self.random_state`` (used by the random rule).

        Returns
        -------
        GraspSearchResult
            Candidates, contacts, scores, ranking and the executed lifts.
        """
        if not hasattr(self, "fitted_"):
            self.fit()
        if not closed:
            raise ValueError("closed must hold at least one closed candidate grasp.")
        rng = check_random_state(self.random_state if random_state is None else random_state)
        if outcomes is not None:
            outcomes = np.asarray(outcomes, dtype=bool)
            if outcomes.shape != (len(closed),):
                raise ValueError(
                    f"outcomes must have shape ({len(closed)},) (one per candidate), got "
                    f"{outcomes.shape}."
                )
        contacts = ContactSets.from_list([c.contacts for c in closed], n_features=6)
        scores, seconds, oracle = self._scores(contacts, closed, scene, rng, outcomes)
        if outcomes is None:
            outcomes = oracle
        # stable sort on -score: ties keep generation order
        ranking = np.argsort(-scores, kind="stable")
        attempts = []
        for i in ranking[: self.max_attempts]:
            held = bool(outcomes[i]) if outcomes is not None else bool(scene.lift(closed[i]))
            attempts.append((int(i), held))
            if held:
                break
        approaches = [c.approach for c in closed]
        return GraspSearchResult(
            scene.object_name, approaches, contacts, scores, ranking, attempts, seconds
        )
