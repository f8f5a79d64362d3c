"""Closed-loop grasp selection with the Jaco hand (issue #24): feel, then lift or re-grasp.

Not an experiment of the paper: its grasping counterpart of the block-placement search
(Section 3.3.3), on a third-party hand model (dm-control's Kinova Jaco hand in MuJoCo).
"""

from __future__ import annotations

import os
import time

import numpy as np

from ._report import ExperimentResult, format_table

PAPER = (
    "no grasp-selection experiment in the paper; its placement search (Section 3.3.3) picks the "
    "most probably stable placement, 24 of 25 blocks placed."
)

RULES = ("learned", "analytic", "random", "oracle")

DATASET = (
    "make_hand_grasping trials (dm-control's Kinova Jaco hand closing on primitive and compound "
    "objects in MuJoCo, labelled by a simulated lift-and-shake); not an experiment of the paper, "
    "so there are no paper numbers to match."
)

#: (training trials, searches per held-out object) of the quick and the full run.
SETTINGS = {True: (60, 1), False: (400, 8)}
N_CANDIDATES = 10


def expected_work(quick):
    """One line: the size of the work of :func:`run`."""
    from ..datasets import HELD_OUT_OBJECTS

    n_train, n_searches = SETTINGS[bool(quick)]
    n_closings = len(HELD_OUT_OBJECTS) * n_searches * N_CANDIDATES
    return f"{n_train} training trials, then {n_closings} candidate closings on held-out objects"


#: Kernel logistic regression regularisation and Bhattacharyya bandwidths (palm frame, metres).
KLR_C = 10.0
SIGMA_P = 0.01
SIGMA_N = 0.1


def make_classifier(sigma_p=SIGMA_P, sigma_n=SIGMA_N, C=KLR_C):
    """Bhattacharyya kernel + kernel logistic regression on palm-frame contacts.

    Parameters
    ----------
    sigma_p, sigma_n : float
        Position and normal bandwidths of :class:`~skcontact.BhattacharyyaKernel`.
    C : float
        Inverse regularisation of :class:`~skcontact.KernelLogisticRegression`.

    Returns
    -------
    Pipeline
        The unfitted classifier.
    """
    from sklearn.pipeline import make_pipeline

    from ..kernels import BhattacharyyaKernel
    from ..linear_model import KernelLogisticRegression

    return make_pipeline(
        BhattacharyyaKernel(sigma_p=sigma_p, sigma_n=sigma_n),
        KernelLogisticRegression(C=C, kernel="precomputed"),
    )


def evaluate_selection(
    classifier, objects, *, n_searches, n_candidates=10, max_attempts=3, random_state=0
):
    """Every rule on the same candidates of held-out objects.

    For each object and search, ``n_candidates`` approaches are closed once and every
    candidate is lifted once (the simulation is deterministic, so this is what any rule would
    observe when it lifts it); each rule then ranks the candidates with
    :meth:`~skcontact.GraspSearch.select` and lifts in its order up to ``max_attempts``.

    Parameters
    ----------
    classifier : fitted classifier
        For the learned rule.
    objects : sequence of str
        Objects of :data:`~skcontact.datasets.HAND_OBJECTS`.
    n_searches : int
        Searches (candidate sets) per object.
    n_candidates : int, default=10
        Candidates per search.
    max_attempts : int, default=3
        Re-grasp budget.
    random_state : int, default=0
        Seed of the candidates.

    Returns
    -------
    dict
        Per rule: ``first`` (bool per search: first lift held), ``attempts`` (lifts to the
        first success, ``max_attempts + 1`` when none held), ``decision_s`` (per-candidate
        decision time per search); plus ``results`` (the learned rule's results),
        ``any_held`` and ``trial_seconds``.
    """
    from .._contact_sets import ContactSets
    from .._grasp_search import GraspSearch
    from ..datasets._jaco import JacoGraspScene

    rng = np.random.RandomState(random_state)
    out = {r: {"first": [], "attempts": [], "decision_s": []} for r in RULES}
    out["any_held"], out["results"], trial_seconds = [], [], []
    for name in objects:
        scene = JacoGraspScene(name)
        for _ in range(n_searches):
            seed = int(rng.randint(np.iinfo(np.int32).max))
            approaches = scene.sample_approaches(n_candidates, random_state=seed)
            t0 = time.perf_counter()
            closed = [scene.close(a) for a in approaches]
            outcomes = np.array([scene.lift(c) for c in closed], dtype=bool)
            trial_seconds.append((time.perf_counter() - t0) / n_candidates)
            out["any_held"].append(bool(outcomes.any()))
            if not out["results"] and classifier is not None:
                # warm-up call: compiled kernels and caches are not part of the decision time
                classifier.predict_proba(
                    ContactSets.from_list([c.contacts for c in closed], n_features=6)
                )
            for rule in RULES:
                search = GraspSearch(
                    classifier if rule == "learned" else None,
                    rule=rule,
                    n_candidates=n_candidates,
                    max_attempts=max_attempts,
                    random_state=seed,
                )
                res = search.select(scene, closed, outcomes=outcomes)
                out[rule]["first"].append(res.first_success)
                out[rule]["attempts"].append(res.n_attempts if res.success else max_attempts + 1)
                out[rule]["decision_s"].append(res.decision_seconds)
                if rule == "learned":
                    out["results"].append((res, closed, outcomes))
    out["trial_seconds"] = float(np.mean(trial_seconds))
    return out


def _rate(values):
    v = np.asarray(values, dtype=float)
    se = v.std(ddof=1) / np.sqrt(len(v)) if len(v) > 1 else 0.0
    return float(v.mean()), float(se)


def sanity_accuracies(X, y, *, random_state=0):
    """Cross-validated accuracy of contact count alone, summary features and the pipeline.

    Parameters
    ----------
    X : ContactSets
        Palm-frame contacts from :func:`~skcontact.datasets.make_hand_grasping`.
    y : ndarray
        Labels.
    random_state : int, default=0
        Seed of the folds.

    Returns
    -------
    dict of str to float
        ``majority``, ``count``, ``summary`` (RBF SVM on count, mean and covariance) and
        ``bhattacharyya`` accuracies (5-fold stratified CV).
    """
    from sklearn.model_selection import StratifiedKFold, cross_val_score

    from ..datasets._base import _difficulty

    acc = _difficulty(X, y, seeds=(random_state,), rotation_key="rotation")
    cv = StratifiedKFold(5, shuffle=True, random_state=random_state)
    acc["bhattacharyya"] = float(cross_val_score(make_classifier(), X, y, cv=cv).mean())
    return acc


def run(*, quick=False, n_jobs=None, random_state=0, output_dir="skcontact_results", progress=None):
    """Train on grasps of training objects, choose grasps on held-out objects, per rule.

    Trains :func:`make_classifier` on :func:`~skcontact.datasets.make_hand_grasping` trials
    over :data:`~skcontact.datasets.TRAINING_OBJECTS`, then, on every object of
    :data:`~skcontact.datasets.HELD_OUT_OBJECTS` (other shapes and sizes), runs searches of 10
    candidates with a re-grasp budget of 3 and reports per rule (learned, analytic epsilon,
    random, oracle) the success rate of the first executed lift with its standard error, the
    mean attempts to the first success (4 when none of the 3 lifts held) and the decision
    time per candidate (contacts to score, excluding the simulation).

    Parameters
    ----------
    quick : bool, default=False
        100 training trials and 2 searches per held-out object (else 400 and 8, plus the
        sanity table of the training data).
    n_jobs : int, default=None
        Unused (the simulation runs in one process).
    random_state : int, default=0
        Seed of the training trials and of the candidates.
    output_dir : str, default="skcontact_results"
        Folder for ``grasp_selection.png``.
    progress : bool or None, default=None
        Unused.

    Returns
    -------
    ExperimentResult
        The per-rule table, data and the figure.
    """
    from ..datasets import HELD_OUT_OBJECTS, TRAINING_OBJECTS, make_hand_grasping

    start = time.perf_counter()
    n_train, n_searches = SETTINGS[bool(quick)]
    train = make_hand_grasping(
        n_samples=n_train, objects=TRAINING_OBJECTS, random_state=random_state
    )
    X, y = train.contacts, train.target
    clf = make_classifier().fit(X, y)
    ev = evaluate_selection(
        clf, HELD_OUT_OBJECTS, n_searches=n_searches, random_state=random_state + 1
    )
    result = ExperimentResult(name="grasp-selection", paper=PAPER)
    rows = {}
    for rule in RULES:
        m, se = _rate(ev[rule]["first"])
        a, ase = _rate(ev[rule]["attempts"])
        dt = float(np.mean(ev[rule]["decision_s"]))
        rows[rule] = {
            "first_lift_success": m,
            "stderr": se,
            "mean_attempts": a,
            "attempts_stderr": ase,
            "decision_ms_per_candidate": 1e3 * dt,
        }
    n_total = len(ev["any_held"])
    result.tables.append(
        (
            f"Held-out objects ({', '.join(HELD_OUT_OBJECTS)}), {n_total} searches of 10 "
            f"candidates, re-grasp budget 3; classifier trained on {n_train} trials "
            f"({100 * y.mean():.0f} % held) over {len(TRAINING_OBJECTS)} training objects:",
            format_table(
                "rule",
                list(RULES),
                {
                    "first lift held (%)": [
                        f"{100 * rows[r]['first_lift_success']:5.1f} ± {100 * rows[r]['stderr']:4.1f}"
                        for r in RULES
                    ],
                    "attempts to success": [
                        f"{rows[r]['mean_attempts']:.2f} ± {rows[r]['attempts_stderr']:.2f}"
                        for r in RULES
                    ],
                    "decision ms/candidate": [
                        f"{rows[r]['decision_ms_per_candidate']:.2f}" for r in RULES
                    ],
                },
            ),
        )
    )
    result.tables.append(
        (
            "Simulation:",
            f"{1e3 * train.seconds_per_trial:.0f} ms per training trial when generated; "
            f"{1e3 * ev['trial_seconds']:.0f} ms per candidate (closing + lift) at evaluation",
        )
    )
    data = {
        "quick": quick,
        "n_training_trials": n_train,
        "training_balance": float(y.mean()),
        "n_searches": n_total,
        "rules": rows,
        "trial_seconds": ev["trial_seconds"],
    }
    if not quick:
        acc = sanity_accuracies(X, y, random_state=random_state)
        data["sanity"] = acc
        result.tables.append(
            (
                "Sanity (5-fold CV accuracy on the training trials):",
                format_table(
                    "model",
                    list(acc),
                    {"accuracy (%)": [f"{100 * v:.1f}" for v in acc.values()]},
                ),
            )
        )
    result.data = data
    # the figure shows a search whose candidates include holding and dropping grasps
    entry = next((e for e in ev["results"] if 0 < e[2].mean() < 1), ev["results"][0])
    fig = _save_figure(entry, os.path.join(output_dir, "grasp_selection.png"))
    if fig:
        result.figures.append(fig)
    result.seconds = time.perf_counter() - start
    return result


def _save_figure(entry, path):
    from .._optional import is_available

    if not is_available("matplotlib"):
        return None
    from .._optional import import_optional

    matplotlib = import_optional("matplotlib", extra="plot", purpose="The grasp-selection figure")
    matplotlib.use("Agg", force=False)
    plt = import_optional("matplotlib.pyplot", extra="plot", purpose="The grasp-selection figure")
    res, closed, outcomes = entry
    os.makedirs(os.path.dirname(path) or ".", exist_ok=True)
    fig = plt.figure(figsize=(7, 6))
    ax = fig.add_subplot(projection="3d")
    chosen = res.best_index
    for i, c in enumerate(closed):
        world = c.palm_position + c.contacts[:, :3] @ c.palm_rotation.T
        approach = c.palm_rotation[:, 2]
        start = c.palm_position - 0.06 * approach
        colour = "tab:green" if outcomes[i] else "tab:red"
        ax.quiver(*start, *(0.05 * approach), color=colour, lw=3 if i == chosen else 1)
        ax.scatter(*world.T, color=colour, s=30 if i == chosen else 8, marker="o")
    ax.set_title(
        f"{res.object_name}: chosen candidate (thick) p = {res.scores[chosen]:.2f}, "
        f"{'held' if outcomes[chosen] else 'dropped'}\n"
        "green: would hold, red: would drop; arrows: approaches, dots: contacts",
        fontsize=9,
    )
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_zlabel("z (m)")
    ax.set_box_aspect((1, 1, 1))
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
