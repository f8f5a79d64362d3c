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
