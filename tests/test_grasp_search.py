"""Tests of GraspSearch: closed-loop grasp selection on the Jaco hand in MuJoCo."""

import numpy as np
import pytest
from sklearn.utils._param_validation import InvalidParameterError

pytest.importorskip("mujoco")
pytest.importorskip("dm_control")

from skcontact import GraspSearch
from skcontact.datasets import JacoGraspScene
from skcontact.datasets._grasp_quality import grasp_quality

OBJECTS = ("box_medium", "cylinder_medium", "l_small")
N_CANDIDATES = 6


class LookupClassifier:
    """Probability 1 for contact sets whose lift holds: built from simulated outcomes."""

    classes_ = np.array([0, 1])

    def __init__(self, table):
        self.table = table

    def predict_proba(self, X):
        p = np.array([self.table[np.ascontiguousarray(c).tobytes()] for c in X], dtype=float)
        return np.c_[1 - p, p]


class ConstantClassifier:
    classes_ = np.array([0, 1])

    def predict_proba(self, X):
        return np.full((len(X), 2), 0.5)


@pytest.fixture(scope="module")
def candidates():
    """Per object: scene, seed, closed candidates and their simulated lift outcomes."""
    out = []
    for k, name in enumerate(OBJECTS):
        scene = JacoGraspScene(name)
        seed = 10 + k
        rng = np.random.RandomState(seed)
        closed = [scene.close(a) for a in scene.sample_approaches(N_CANDIDATES, random_state=rng)]
        outcomes = np.array([scene.lift(c) for c in closed])
        out.append((scene, seed, closed, outcomes))
    return out


@pytest.mark.slow
def test_oracle_classifier_reaches_the_oracle_success_rate(candidates):
    table = {}
    for _, _, closed, outcomes in candidates:
        for c, held in zip(closed, outcomes, strict=True):
            key = np.ascontiguousarray(c.contacts).tobytes()
            assert table.get(key, held) == held  # identical contacts, identical outcome
            table[key] = held
    clf = LookupClassifier(table)
    learned, oracle = [], []
    for scene, seed, _, outcomes in candidates:
        kw = dict(n_candidates=N_CANDIDATES, max_attempts=1, random_state=seed)
        learned.append(GraspSearch(clf, **kw).search(scene).first_success)
        oracle.append(GraspSearch(rule="oracle", **kw).search(scene).first_success)
        assert oracle[-1] == outcomes.any()
    assert learned == oracle
    # the candidates include both successes and failures, so this is not trivial
    all_outcomes = np.concatenate([o for *_, o in candidates])
    assert 0 < all_outcomes.mean() < 1


def test_constant_classifier_equals_the_first_candidate_rate(candidates):
    for scene, seed, _, outcomes in candidates:
        search = GraspSearch(
            ConstantClassifier(), n_candidates=N_CANDIDATES, max_attempts=1, random_state=seed
        )
        res = search.search(scene)
        assert res.best_index == 0
        assert res.first_success == outcomes[0]


def test_regrasp_budget_and_order(candidates):
    for scene, seed, closed, outcomes in candidates:
        res = GraspSearch(rule="random", max_attempts=3, random_state=seed).select(
            scene, closed, outcomes=outcomes
        )
        tried = [i for i, _ in res.attempts]
        assert tried == list(res.ranking[: len(tried)])
        assert [h for _, h in res.attempts] == [bool(outcomes[i]) for i in tried]
        # stops at the first success, else uses the whole budget
        first = next((k for k, i in enumerate(res.ranking) if outcomes[i]), None)
        expected = 3 if first is None or first >= 3 else first + 1
        assert res.n_attempts == expected
        assert res.success == (first is not None and first < 3)


def test_select_with_known_outcomes_equals_simulated_lifts(candidates):
    scene, _, closed, outcomes = candidates[0]
    a = GraspSearch(rule="analytic", max_attempts=2).select(scene, closed, outcomes=outcomes)
    b = GraspSearch(rule="analytic", max_attempts=2).select(scene, closed)
    assert a.attempts == b.attempts
    np.testing.assert_array_equal(a.ranking, b.ranking)


def test_analytic_scores_are_epsilon_of_the_same_contacts(candidates):
    scene, _, closed, outcomes = candidates[1]
    res = GraspSearch(rule="analytic", mu=0.7).select(scene, closed, outcomes=outcomes)
    for c, score in zip(closed, res.scores, strict=True):
        expected = (
            grasp_quality(
                c.contacts[:, :3], c.contacts[:, 3:], c.center_of_mass, c.max_radius, mu=0.7
            ).epsilon
            if len(c.contacts)
            else 0.0
        )
        assert score == expected
    assert np.all(np.diff(res.scores[res.ranking]) <= 0)


def test_learned_rule_ranks_by_probability(candidates):
    scene, _, closed, outcomes = candidates[2]

    class ByCount:
        classes_ = np.array([0, 1])

        def predict_proba(self, X):
            p = np.asarray(X.counts, dtype=float) / 100.0
            return np.c_[1 - p, p]

    res = GraspSearch(ByCount()).select(scene, closed, outcomes=outcomes)
    counts = np.array([len(c.contacts) for c in closed])
    assert counts[res.best_index] == counts.max()
    assert res.decision_seconds > 0


def test_parameter_validation():
    with pytest.raises(InvalidParameterError, match="rule"):
        GraspSearch(rule="greedy").fit()
    with pytest.raises(InvalidParameterError, match="max_attempts"):
        GraspSearch(rule="random", max_attempts=0).fit()
    with pytest.raises(InvalidParameterError, match="classifier"):
        GraspSearch(classifier="svm").fit()
    with pytest.raises(ValueError, match="needs a fitted classifier"):
        GraspSearch(rule="learned").fit()


def test_select_rejects_bad_outcomes(candidates):
    scene, _, closed, _ = candidates[0]
    with pytest.raises(ValueError, match="outcomes must have shape"):
        GraspSearch(rule="random").select(scene, closed, outcomes=[True])
    with pytest.raises(ValueError, match="at least one"):
        GraspSearch(rule="random").select(scene, [])


def test_reproduce_all_skips_grasp_selection_without_dm_control(monkeypatch, tmp_path, capsys):
    import skcontact._optional as optional
    import skcontact.cli as cli
    from skcontact.experiments import EXPERIMENTS

    ran = []

    class Result:
        def write_json(self, output_dir):
            return str(tmp_path / "x.json")

        def render(self):
            return ""

    monkeypatch.setattr(cli, "run_experiment", lambda name, **kw: ran.append(name) or Result())
    monkeypatch.setattr(optional, "is_available", lambda name: name != "dm_control")
    cli.main(["reproduce", "all", "--output", str(tmp_path)])
    assert ran == [n for n in EXPERIMENTS if n != "grasp-selection"]
    assert "Skipping grasp-selection" in capsys.readouterr().out


@pytest.mark.slow
def test_reproduce_grasp_selection_quick(tmp_path, monkeypatch):
    monkeypatch.setenv("SKCONTACT_DATA", str(tmp_path / "data"))
    from skcontact.experiments import run_experiment

    result = run_experiment("grasp-selection", quick=True, output_dir=str(tmp_path))
    rules = result.data["rules"]
    assert set(rules) == {"learned", "analytic", "random", "oracle"}
    for r in rules.values():
        assert 0 <= r["first_lift_success"] <= 1 and 1 <= r["mean_attempts"] <= 4
    # the oracle is the ceiling of every rule on the same candidates
    assert all(
        r["first_lift_success"] <= rules["oracle"]["first_lift_success"] for r in rules.values()
    )
    assert "learned" in result.render()
