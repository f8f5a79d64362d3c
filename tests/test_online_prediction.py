"""The low-overhead prediction path of fitted pipelines gives the same values, bit for bit.

A fitted kernel keeps its prepared training statistics and the aligner skips re-validating
parameters that fit validated; these tests compare every prediction with a path that keeps
nothing: the kernel's ``pairwise`` (no fit, no cache) on freshly aligned sets, fed to the
classifier as precomputed Gram rows, and an unpickled copy of the pipeline (pickles carry no
cache).
"""

import pickle

import numpy as np
import pytest
from sklearn.pipeline import make_pipeline
from sklearn.utils._param_validation import InvalidParameterError

from skcontact import ContactSets
from skcontact.frames import ContactFrameAligner
from skcontact.kernels import BhattacharyyaKernel
from skcontact.linear_model import KernelLogisticRegression


def _sets(n, seed, *, empty=()):
    rng = np.random.default_rng(seed)
    out = []
    for i in range(n):
        k = 0 if i in empty else int(rng.integers(1, 9))
        pos = rng.normal(scale=0.05, size=(k, 3))
        nrm = rng.normal(size=(k, 3))
        nrm /= np.maximum(np.linalg.norm(nrm, axis=1, keepdims=True), 1e-300)
        out.append(np.hstack([pos, nrm]))
    return out


@pytest.fixture(scope="module")
def training():
    X = _sets(60, 0, empty=(5,))
    spread = np.array([s[:, :3].std(axis=0).sum() if len(s) else 0.0 for s in X])
    y = (spread > np.median(spread)).astype(int)
    return ContactSets.from_list(X), y


def _reference(pipe, X_train, candidates):
    """predict_proba / decision_function from nothing the fitted steps kept."""
    steps = list(pipe)
    if len(steps) == 3:
        fresh = ContactFrameAligner(**steps[0].get_params())
        Xc, Xt = fresh.transform(candidates), fresh.transform(X_train)
    else:
        Xc, Xt = candidates, X_train
    K = BhattacharyyaKernel(**steps[-2].get_params()).pairwise(Xc, Xt)
    klr = steps[-1]
    return klr.predict_proba(K), klr.decision_function(K)


def _padded(sets):
    max_n = max(max(len(s) for s in sets), 1)
    out = np.full((len(sets), max_n, 6), np.nan)
    for i, s in enumerate(sets):
        out[i, : len(s)] = s
    return out


@pytest.mark.parametrize("with_aligner", [True, False])
@pytest.mark.parametrize("n_candidates", [1, 10, 100])
def test_predictions_bitwise_equal_to_a_path_that_keeps_nothing(
    training, with_aligner, n_candidates
):
    X, y = training
    steps = [ContactFrameAligner()] if with_aligner else []
    pipe = make_pipeline(
        *steps, BhattacharyyaKernel(sigma_p=0.03, sigma_n=0.4), KernelLogisticRegression(C=3.0)
    ).fit(X, y)
    cand = _sets(n_candidates, 1, empty=(0,) if n_candidates > 1 else ())
    proba_ref, dec_ref = _reference(pipe, X, cand)
    copy = pickle.loads(pickle.dumps(pipe))
    inputs = {
        "list": cand,
        "ContactSets": ContactSets.from_list(cand),
        "view": ContactSets.from_list(cand + _sets(7, 2)).take(np.arange(n_candidates)),
        "padded": _padded(cand),
    }
    for name, Xc in inputs.items():
        for _ in range(2):  # the second call uses what the first one kept
            np.testing.assert_array_equal(pipe.predict_proba(Xc), proba_ref, err_msg=name)
            np.testing.assert_array_equal(pipe.decision_function(Xc), dec_ref, err_msg=name)
        np.testing.assert_array_equal(copy.predict_proba(Xc), proba_ref, err_msg=name)
    # One candidate's kernel row equals its row in a batch (values are per pair; the
    # classifier's matrix product may round differently for one row than for many).
    K_batch = pipe[:-1].transform(cand)
    for i in range(min(n_candidates, 5)):
        np.testing.assert_array_equal(pipe[:-1].transform(cand[i : i + 1]), K_batch[i : i + 1])


def test_no_candidates(training):
    X, y = training
    pipe = make_pipeline(
        ContactFrameAligner(), BhattacharyyaKernel(), KernelLogisticRegression()
    ).fit(X, y)
    empty = ContactSets.from_list([], n_features=6)
    assert pipe[:-1].transform(empty).shape == (0, len(X))


def test_refit_drops_the_prepared_training_statistics(training):
    X, _ = training
    kernel = BhattacharyyaKernel(sigma_p=0.02)
    cand = _sets(3, 4)
    first = kernel.fit(X).transform(cand)
    X2 = _sets(20, 9)
    np.testing.assert_array_equal(
        kernel.fit(X2).transform(cand), BhattacharyyaKernel(sigma_p=0.02).pairwise(cand, X2)
    )
    # Changed hyperparameters take effect at the next fit, never with stale statistics.
    kernel.set_params(sigma_p=0.2)
    np.testing.assert_array_equal(
        kernel.transform(cand), BhattacharyyaKernel(sigma_p=0.02).pairwise(cand, X2)
    )
    np.testing.assert_array_equal(
        kernel.fit(X2).transform(cand), BhattacharyyaKernel(sigma_p=0.2).pairwise(cand, X2)
    )
    assert not np.array_equal(first[:, :3], kernel.transform(cand)[:, :3])
    state = kernel.__getstate__()
    assert not any(key.startswith("_cache") for key in state)


def test_aligner_checks_parameters_changed_after_fit(training):
    X, _ = training
    cand = _sets(4, 3)
    aligner = ContactFrameAligner().fit(X)
    right = aligner.transform(cand)
    aligner.set_params(handedness="left")
    left = aligner.transform(cand)
    np.testing.assert_array_equal(
        left.points, ContactFrameAligner(handedness="left").transform(cand).points
    )
    assert left.source != right.source
    assert not np.array_equal(left.points, right.points)
    aligner.set_params(tol=-1.0)
    with pytest.raises(InvalidParameterError, match="tol"):
        aligner.transform(cand)
    aligner.set_params(tol=1e-9, handedness="right")
    np.testing.assert_array_equal(aligner.transform(cand).points, right.points)
    view = ContactSets.from_list(cand)
    assert aligner.transform(view).source == ContactFrameAligner().transform(view).source


def test_aligner_sees_an_array_parameter_modified_in_place(training):
    X, _ = training
    cand = _sets(4, 3)
    origin = np.zeros(3)
    aligner = ContactFrameAligner(origin=origin).fit(X)
    before = aligner.transform(cand)
    origin[0] = 1.0
    after = aligner.transform(cand)
    expected = ContactFrameAligner(origin=np.array([1.0, 0.0, 0.0])).transform(cand)
    np.testing.assert_array_equal(after.points, expected.points)
    assert not np.array_equal(before.points, after.points)
    # The provenance tag follows the parameters: equal to a fresh aligner's derivation.
    view = ContactSets.from_list(cand)
    fresh = ContactFrameAligner(origin=np.array([1.0, 0.0, 0.0])).transform(view)
    assert aligner.transform(view).source == fresh.source


def test_aligner_explicit_columns_still_checked(training):
    X, _ = training
    aligner = ContactFrameAligner(position_columns=(0, 1, 2), direction_columns=[(3, 4, 5)])
    aligner.fit(X)
    aligner.set_params(position_columns=(0, 1, 9))
    with pytest.raises(ValueError, match="Column indices"):
        aligner.transform(_sets(2, 5))


# ------------------------------------------------------------------ the fused kernel rows
@pytest.mark.parametrize("d", [*range(1, 11), 12])
def test_few_rows_path_bitwise_equal_to_the_general_engine(d):
    # transform of a few sets takes one compiled call (moments, whitening, factorisation,
    # rows); compare with the engine's separate steps, for unrolled and generic d, including
    # empty sets, single contacts, a flat set and a far-spread (log-domain) set.
    from skcontact.kernels import _engine, set_moments

    rng = np.random.default_rng(d)
    train = [rng.normal(size=(int(rng.integers(0, 7)), d)) for _ in range(90)]
    train[7] = rng.normal(size=(3, d)) * 1e9
    cand = [rng.normal(size=(int(rng.integers(0, 5)), d)) for _ in range(12)]
    cand[1] = rng.normal(size=(1, d))
    cand[2] = np.c_[rng.normal(size=(4, 1)) * 10.0, np.zeros((4, d - 1))]
    cand[3] = rng.normal(size=(5, d)) * 1e9
    cand[4] = np.empty((0, d))
    for kwargs in ({}, {"sigma_p": 0.0, "sigma_n": 0.0}, {"sigma0": np.full(d, 0.3)}):
        kernel = BhattacharyyaKernel(**kwargs).fit(train)
        diag_add = np.array(kernel.effective_params_[2])
        expected = _engine.gram(
            _engine.prepare_stats(*set_moments(ContactSets.from_list(cand)), diag_add),
            _engine.prepare_stats(*set_moments(ContactSets.from_list(train)), diag_add),
        )
        np.testing.assert_array_equal(kernel.transform(cand), expected)
        np.testing.assert_array_equal(kernel.transform(cand[3:4]), expected[3:4])
        packed = ContactSets.from_list(cand)
        fortran = np.asfortranarray(packed.points)
        np.testing.assert_array_equal(
            _engine.cross_rows(fortran, packed.offsets, kernel._prepared_fit()), expected
        )
        f32 = BhattacharyyaKernel(**kwargs, dtype=np.float32).fit(train).transform(cand)
        assert f32.dtype == np.float32
        np.testing.assert_array_equal(f32, expected.astype(np.float32))


def test_few_rows_path_names_a_singular_sample():
    # Without regularisation a set that does not span all dimensions has no Gaussian fit.
    rng = np.random.default_rng(3)
    train = [rng.normal(size=(8, 3)) for _ in range(5)]
    kernel = BhattacharyyaKernel(sigma_p=0.0, sigma_n=0.0, reg_covar=0.0).fit(train)
    cand = [rng.normal(size=(8, 3)), rng.normal(size=(2, 3))]
    with pytest.raises(ValueError, match="X: sample 1 gives a covariance"):
        kernel.transform(cand)


# ------------------------------------------------------------------ online_predictor
def _pipelines(X, y):
    return {
        "kernel": make_pipeline(
            BhattacharyyaKernel(sigma_p=0.03, sigma_n=0.4), KernelLogisticRegression(C=3.0)
        ).fit(X, y),
        "aligner": make_pipeline(
            ContactFrameAligner(), BhattacharyyaKernel(), KernelLogisticRegression()
        ).fit(X, y),
    }


@pytest.mark.parametrize("n_candidates", [1, 10, 100])
def test_online_predictor_bitwise_equal_to_the_pipeline(training, n_candidates):
    from skcontact.pipeline import online_predictor

    X, y = training
    cand = _sets(n_candidates, 11, empty=(0,) if n_candidates > 1 else ())
    if n_candidates > 2:
        cand[2] = cand[2][:1]  # a single contact
    for name, pipe in _pipelines(X, y).items():
        online = online_predictor(pipe)
        proba_ref, dec_ref = _reference(pipe, X, cand)
        inputs = {
            "list": cand,
            "ContactSets": ContactSets.from_list(cand),
            "view": ContactSets.from_list(_sets(3, 2) + cand).take(np.arange(3, 3 + n_candidates)),
            "padded": _padded(cand),
        }
        for kind, Xc in inputs.items():
            msg = f"{name}, {kind}"
            for _ in range(2):
                np.testing.assert_array_equal(online.predict_proba(Xc), proba_ref, err_msg=msg)
                np.testing.assert_array_equal(online.decision_function(Xc), dec_ref, err_msg=msg)
            np.testing.assert_array_equal(online.predict(Xc), pipe.predict(Xc), err_msg=msg)
            assert online.predict(Xc).dtype == pipe.predict(Xc).dtype
        np.testing.assert_array_equal(online.classes_, pipe.classes_)


def test_online_predictor_multiclass_and_other_final_steps(training):
    from sklearn.svm import SVC

    from skcontact.pipeline import online_predictor

    X, _ = training
    y3 = np.arange(len(X)) % 3
    cand = _sets(6, 12, empty=(4,))
    multi = make_pipeline(BhattacharyyaKernel(sigma_p=0.03), KernelLogisticRegression()).fit(X, y3)
    svc = make_pipeline(
        ContactFrameAligner(), "passthrough", BhattacharyyaKernel(), SVC(kernel="precomputed")
    ).fit(X, y3)
    object_kernel = make_pipeline(KernelLogisticRegression(kernel=BhattacharyyaKernel())).fit(
        X, y3 % 2
    )
    for pipe in (multi, svc, object_kernel):
        online = online_predictor(pipe)
        np.testing.assert_array_equal(online.decision_function(cand), pipe.decision_function(cand))
        np.testing.assert_array_equal(online.predict(cand), pipe.predict(cand))
    for pipe in (multi, object_kernel):
        np.testing.assert_array_equal(
            online_predictor(pipe).predict_proba(cand), pipe.predict_proba(cand)
        )
    # SVC without probability=True has no predict_proba: same refusal as the pipeline.
    with pytest.raises(AttributeError):
        svc.predict_proba(cand)
    with pytest.raises(AttributeError):
        online_predictor(svc).predict_proba(cand)


def test_online_predictor_follows_refits_and_replaced_steps(training):
    from skcontact.pipeline import online_predictor

    X, y = training
    cand = _sets(5, 13)
    pipe = make_pipeline(BhattacharyyaKernel(), KernelLogisticRegression()).fit(X, y)
    online = online_predictor(pipe)
    before = online.predict_proba(cand)
    pipe.set_params(bhattacharyyakernel__sigma_p=0.1).fit(X[:40], y[:40])
    after = online.predict_proba(cand)
    np.testing.assert_array_equal(after, pipe.predict_proba(cand))
    assert not np.array_equal(before, after)
    pipe.set_params(bhattacharyyakernel=BhattacharyyaKernel(sigma_n=0.5)).fit(X, y)
    np.testing.assert_array_equal(online.predict_proba(cand), pipe.predict_proba(cand))


def test_online_predictor_bad_input_errors(training):
    from sklearn.exceptions import NotFittedError
    from sklearn.preprocessing import StandardScaler

    from skcontact.pipeline import online_predictor

    X, y = training
    pipe = make_pipeline(
        ContactFrameAligner(), BhattacharyyaKernel(), KernelLogisticRegression()
    ).fit(X, y)
    online = online_predictor(pipe)
    cand = _sets(4, 14)
    cand[2] = cand[2].copy()
    cand[2][0, 1] = np.nan
    with pytest.raises(ValueError, match="sample 2 contains a non-finite value"):
        online.predict_proba(cand)
    with pytest.raises(ValueError, match="sample 1 has contacts with 5 features"):
        online.predict_proba([np.zeros((2, 6)), np.zeros((2, 5))])
    with pytest.raises(ValueError, match="features"):
        online_predictor(pipe[1:]).predict_proba([np.zeros((2, 5))])
    with pytest.raises(TypeError, match="ContactSets, a list"):
        online.predict_proba("grasp")
    # No candidates: the same refusal as the pipeline's.
    empty = ContactSets.from_list([], n_features=6)
    with pytest.raises(ValueError) as expected:
        pipe.predict_proba(empty)
    with pytest.raises(ValueError) as got:
        online.predict_proba(empty)
    assert str(got.value) == str(expected.value)
    with pytest.raises(TypeError, match="Pipeline"):
        online_predictor(pipe[-1])
    with pytest.raises(NotFittedError):
        online_predictor(make_pipeline(BhattacharyyaKernel(), KernelLogisticRegression()))
    scaled = make_pipeline(StandardScaler(), KernelLogisticRegression(kernel="rbf"))
    scaled.fit(np.random.default_rng(0).normal(size=(20, 3)), np.arange(20) % 2)
    with pytest.raises(TypeError, match="first step takes contact sets"):
        online_predictor(scaled)


def test_online_vote_bitwise_equal_to_the_recommended_classifier(training):
    from sklearn.ensemble import VotingClassifier

    from skcontact import ContactClassifierCV
    from skcontact.pipeline import OnlineVote, online_predictor

    X, y = training
    grid = {
        "bhattacharyya": {"sigma_p": [0.05], "sigma_n": [0.3], "C": [10.0]},
        "summary": {"gamma": [1.0], "C": [10.0]},
    }
    for labels in (np.array(["narrow", "wide"])[y], np.arange(len(X)) % 3):
        clf = ContactClassifierCV(["bhattacharyya", "summary"], param_grid=grid, random_state=0)
        clf.fit(X, labels)
        assert isinstance(clf.best_estimator_, VotingClassifier)
        online = online_predictor(clf.best_estimator_)
        assert isinstance(online, OnlineVote)
        np.testing.assert_array_equal(online.classes_, clf.classes_)
        for cand in (_sets(1, 15), _sets(7, 16, empty=(3,))):
            np.testing.assert_array_equal(online.predict_proba(cand), clf.predict_proba(cand))
            np.testing.assert_array_equal(
                online.decision_function(cand), clf.decision_function(cand)
            )
            np.testing.assert_array_equal(online.predict(cand), clf.predict(cand))
    # a refit of the vote takes effect on the next call
    vote = clf.best_estimator_
    vote.fit(X[:45], (np.arange(len(X)) % 3)[:45])
    cand = _sets(4, 17)
    np.testing.assert_array_equal(online.predict_proba(cand), vote.predict_proba(cand))
    with pytest.raises(TypeError, match="voting='soft'"):
        online_predictor(VotingClassifier(vote.estimators, voting="hard").fit(X, y))
    with pytest.raises(ValueError, match="sample 1 has contacts with 5 features"):
        online.predict_proba([np.zeros((2, 6)), np.zeros((2, 5))])


def test_vote_decision_function_is_the_log_odds_and_stays_finite():
    from skcontact.pipeline import vote_decision_function

    proba = np.array([[0.25, 0.75], [1.0, 0.0], [0.5, 0.5]])
    scores = vote_decision_function(proba)
    np.testing.assert_allclose(scores[0], np.log(3.0), rtol=1e-15)
    assert np.isfinite(scores).all() and scores[1] < -700 and scores[2] == 0.0
    three = np.array([[0.2, 0.3, 0.5], [0.0, 1.0, 0.0]])
    np.testing.assert_allclose(vote_decision_function(three)[0], np.log(three[0]), rtol=1e-15)
    assert np.isfinite(vote_decision_function(three)).all()


def test_binary_probabilities_equal_the_column_stack_of_expit():
    from scipy.special import expit

    rng = np.random.default_rng(5)
    scores = rng.normal(size=257) * rng.choice([1e-3, 1.0, 40.0, 800.0], size=257)
    expected = np.column_stack([expit(-scores), expit(scores)])
    for s in (scores, scores[::3], scores[:1]):
        got = KernelLogisticRegression._proba_of_scores(s)
        np.testing.assert_array_equal(got, np.column_stack([expit(-s), expit(s)]))
    np.testing.assert_array_equal(KernelLogisticRegression._proba_of_scores(scores), expected)


# ------------------------------------------------------------------ the aligner's shortcuts
def test_frame_geometry_helpers_equal_numpy_bit_for_bit():
    from skcontact._frame_geometry import _cross, _norms

    rng = np.random.default_rng(6)
    a = rng.normal(size=(50, 3)) * rng.choice([1e-160, 1e-3, 1.0, 1e150], size=(50, 1))
    b = rng.normal(size=(50, 3)) * rng.choice([1e-160, 1.0, 1e160], size=(50, 1))
    a[0] = [-0.0, 0.0, -0.0]
    a[1, 2] = np.inf
    b[2] = [np.nan, 1.0, 2.0]
    views = (a, a[::2], np.asfortranarray(a), a[:1], a[:0])
    with np.errstate(all="ignore"):
        for x in views:
            y = b[: len(x)]
            np.testing.assert_array_equal(_cross(x, y), np.cross(x, y))
            np.testing.assert_array_equal(_norms(x), np.linalg.norm(x, axis=1))
            np.testing.assert_array_equal(
                _norms(x, keepdims=True), np.linalg.norm(x, axis=1, keepdims=True)
            )


@pytest.mark.parametrize(
    "axis", ["auto", [0.0, 0.0, -1.0], [0.3, -2.0, 0.5], [1e-200, 0.0, 3e-200]]
)
def test_constant_axis_normalised_once_equals_per_sample_axes(axis):
    # A constant axis is normalised once and repeated; the metadata path normalises every
    # sample's copy. Both must give the same frames, bit for bit.
    X = ContactSets.from_list(_sets(30, 7, empty=(3,)))
    value = [0.0, 0.0, -1.0] if axis == "auto" else axis
    per_sample = ContactSets.from_list(
        X.to_list(), metadata={"axis": np.tile(np.asarray(value, dtype=float), (len(X), 1))}
    )
    const = ContactFrameAligner(axis=axis).fit(X).transform(X)
    meta = ContactFrameAligner(axis="metadata").fit(per_sample).transform(per_sample)
    np.testing.assert_array_equal(const.points, meta.points)
    np.testing.assert_array_equal(const.metadata["frame_rotation"], meta.metadata["frame_rotation"])
