"""Checks shared by every public estimator, with every exception listed and explained here.

* scikit-learn's ``parametrize_with_checks`` over every public estimator that takes arrays;
* contact-set checks over every public estimator: ``clone``, ``get_params``/``set_params``
  round trip, pickle round trip of the fitted estimator (same output), fit on views and on
  lists of arrays (same output), and a clear error when the number of features per contact
  differs between fit and predict/transform.

Estimators are discovered from the public modules, so a new public estimator that is not
given a case below makes :func:`test_every_public_estimator_has_a_case` fail.
"""

from __future__ import annotations

import importlib
import inspect
import pickle

import numpy as np
import pytest
from numpy.testing import assert_allclose
from sklearn.base import BaseEstimator, clone
from sklearn.pipeline import make_pipeline
from sklearn.utils.estimator_checks import parametrize_with_checks

from skcontact import (
    BagOfContacts,
    BhattacharyyaKernel,
    ContactClassifierCV,
    ContactFrameAligner,
    ContactNystroem,
    ContactSets,
    ContactSummaryFeatures,
    ExpChi2Kernel,
    KernelLogisticRegression,
    MultiChannelContactSets,
    NormalizedExpectedLikelihoodKernel,
    SpectralContactClustering,
)
from skcontact.gaussian_process import (
    BhattacharyyaGPKernel,
    GPKernelTransformer,
    LearnedKernelLogisticRegression,
)
from skcontact.kernels import (
    ChannelKernel,
    ConstantKernel,
    ContactCountKernel,
    ContactMomentsKernel,
    ProductKernel,
    ScaledKernel,
    SumKernel,
)
from skcontact.model_selection import ContactGridSearchCV

PUBLIC_MODULES = (
    "skcontact",
    "skcontact.cluster",
    "skcontact.extraction",
    "skcontact.frames",
    "skcontact.gaussian_process",
    "skcontact.kernel_approximation",
    "skcontact.kernels",
    "skcontact.linear_model",
    "skcontact.model_selection",
    "skcontact.placement",
)


def _public_estimator_classes():
    found = {}
    for name in PUBLIC_MODULES:
        module = importlib.import_module(name)
        for attr in getattr(module, "__all__", ()):
            obj = getattr(module, attr)
            if inspect.isclass(obj) and issubclass(obj, BaseEstimator):
                found[obj.__name__] = obj
    return found


# ------------------------------------------------------------------------------- data
def _contact_list(n, d=6, seed=0):
    """Sets of 1..6 contacts: positions of a few cm, unit normals (d >= 6) or raw (d < 6)."""
    rng = np.random.default_rng(seed)
    sets = []
    for _ in range(n):
        k = int(rng.integers(1, 7))
        pos = rng.normal(scale=0.03, size=(k, 3))
        nrm = rng.normal(size=(k, 3))
        nrm /= np.linalg.norm(nrm, axis=1, keepdims=True)
        sets.append(np.hstack([pos, nrm])[:, :d].copy())
    return sets


def _labels(sets):
    y = np.array([len(s) > 3 for s in sets], dtype=int)
    y[:2] = [0, 1]  # both classes present whatever the draw
    return y


class _Case:
    """How to build, fit and read the output of one public estimator on contact input."""

    def __init__(self, make, *, supervised=False, output="transform", multichannel=False):
        self.make = make
        self.supervised = supervised
        self.output = output  # "transform", "proba" or "labels"
        self.multichannel = multichannel

    def data(self, n=20, d=6, seed=0):
        sets = _contact_list(n, d, seed)
        y = _labels(sets)
        if self.multichannel:
            other = _contact_list(n, d, seed + 1)
            return {"hand": sets, "table": other}, y
        return sets, y

    def wrap(self, raw):
        if self.multichannel:
            return MultiChannelContactSets({k: ContactSets.from_list(v) for k, v in raw.items()})
        return ContactSets.from_list(raw)

    def fit(self, est, X, y):
        return est.fit(X, y) if self.supervised else est.fit(X)

    def out(self, est, X_fit, X):
        if self.output == "transform":
            return _comparable(est.transform(X))
        if self.output == "proba":
            return est.predict_proba(X)
        return est.labels_  # clusterers: the partition of the data they were fitted on


def _comparable(out):
    """An output as one array: contact sets become their stacked contacts and set sizes."""
    if isinstance(out, ContactSets):
        return np.concatenate([out.points.ravel(), np.diff(out.offsets).astype(float)])
    return np.asarray(out)


CONTACT_CASES = {
    "BagOfContacts": _Case(lambda: BagOfContacts(n_words=4, sigma_p=0.02, random_state=0)),
    "BhattacharyyaKernel": _Case(lambda: BhattacharyyaKernel(sigma_p=0.02, sigma_n=0.3)),
    "NormalizedExpectedLikelihoodKernel": _Case(
        lambda: NormalizedExpectedLikelihoodKernel(sigma_p=0.02, sigma_n=0.3)
    ),
    "ContactCountKernel": _Case(lambda: ContactCountKernel(gamma=0.5)),
    "ContactMomentsKernel": _Case(lambda: ContactMomentsKernel(gamma=0.5)),
    "ProductKernel": _Case(lambda: ProductKernel(BhattacharyyaKernel(), ContactCountKernel())),
    "SumKernel": _Case(lambda: SumKernel(BhattacharyyaKernel(), ContactMomentsKernel())),
    "ScaledKernel": _Case(lambda: ScaledKernel(BhattacharyyaKernel(), weight=2.0)),
    "ConstantKernel": _Case(lambda: ConstantKernel(0.5)),
    "ChannelKernel": _Case(
        lambda: ChannelKernel([("hand", BhattacharyyaKernel()), ("table", ContactCountKernel())]),
        multichannel=True,
    ),
    "ContactFrameAligner": _Case(lambda: ContactFrameAligner()),
    "ContactSummaryFeatures": _Case(lambda: ContactSummaryFeatures()),
    "ContactClassifierCV": _Case(
        lambda: ContactClassifierCV(
            representations=("bhattacharyya", "summary"),
            frames=("given",),
            param_grid={"bhattacharyya": {"sigma_p": [0.02], "sigma_n": [0.3], "C": [1.0]}},
            cv=2,
            random_state=0,
        ),
        supervised=True,
        output="proba",
    ),
    "ContactGridSearchCV": _Case(
        lambda: ContactGridSearchCV(
            make_pipeline(BhattacharyyaKernel(sigma_n=0.3), KernelLogisticRegression()),
            {"bhattacharyyakernel__sigma_p": [0.01, 0.03]},
            cv=2,
        ),
        supervised=True,
        output="proba",
    ),
    "ContactNystroem": _Case(lambda: ContactNystroem(n_components=8, random_state=0)),
    "GPKernelTransformer": _Case(lambda: GPKernelTransformer(BhattacharyyaGPKernel())),
    "KernelLogisticRegression": _Case(
        lambda: KernelLogisticRegression(kernel=BhattacharyyaKernel(sigma_p=0.02, sigma_n=0.3)),
        supervised=True,
        output="proba",
    ),
    "LearnedKernelLogisticRegression": _Case(
        lambda: LearnedKernelLogisticRegression(max_iter=5, random_state=0),
        supervised=True,
        output="proba",
    ),
    "SpectralContactClustering": _Case(
        lambda: SpectralContactClustering(
            2, kernel=BhattacharyyaKernel(sigma_p=0.02), n_trials=20, random_state=0
        ),
        output="labels",
    ),
}

#: Public estimators whose input is not contact sets, with what covers them instead. They still
#: get the clone and parameter round-trip checks (:data:`CONSTRUCT_ONLY`).
NOT_CONTACT_INPUT = {
    "ExpChi2Kernel": "takes fixed-length feature rows; scikit-learn's checks below",
    "TactileContactExtractor": "takes taxel arrays; tests/test_extraction.py",
    "PointCloudContactExtractor": "takes point-cloud scenes; tests/test_extraction.py",
    "PlacementSearch": "wraps a fitted classifier and searches scenes; tests/test_placement.py",
    "GraspSearch": "wraps a fitted classifier and closes a simulated hand; tests/test_grasp_search.py",
}

#: How to construct the estimators that are not in :data:`CONTACT_CASES`.
CONSTRUCT_ONLY = {
    "ExpChi2Kernel": lambda: ExpChi2Kernel(gamma=2.0),
    "TactileContactExtractor": lambda: _public_estimator_classes()["TactileContactExtractor"](),
    "PointCloudContactExtractor": lambda: _public_estimator_classes()[
        "PointCloudContactExtractor"
    ](),
    "PlacementSearch": lambda: _public_estimator_classes()["PlacementSearch"](
        KernelLogisticRegression(kernel=BhattacharyyaKernel())
    ),
    "GraspSearch": lambda: _public_estimator_classes()["GraspSearch"](
        KernelLogisticRegression(kernel=BhattacharyyaKernel()), rule="learned"
    ),
}


def test_every_public_estimator_has_a_case():
    missing = sorted(set(_public_estimator_classes()) - set(CONTACT_CASES) - set(NOT_CONTACT_INPUT))
    assert not missing, f"add a case to tests/test_common.py for: {missing}"
    assert set(CONSTRUCT_ONLY) == set(NOT_CONTACT_INPUT)


def _all_constructors():
    makers = {name: case.make for name, case in CONTACT_CASES.items()}
    makers.update(CONSTRUCT_ONLY)
    return sorted(makers.items())


# ---------------------------------------------------------------- parameters and clone
@pytest.mark.parametrize(("name", "make"), _all_constructors(), ids=lambda v: str(v)[:40])
def test_clone_and_params_round_trip(name, make):
    est = make()
    params = est.get_params(deep=False)
    twin = clone(est)
    assert type(twin) is type(est)
    assert twin is not est
    assert twin.get_params(deep=False).keys() == params.keys()
    # set_params(get_params()) is the identity on the parameters (deep, nested ones too)
    deep = est.get_params(deep=True)
    twin.set_params(**{k: v for k, v in deep.items() if "__" not in k})
    for key, value in twin.get_params(deep=False).items():
        if isinstance(value, BaseEstimator):
            assert type(value) is type(params[key])
        elif isinstance(value, np.ndarray):
            np.testing.assert_array_equal(value, params[key])
        else:
            assert value == params[key] or value is params[key], key
    # __init__ stores parameters unchanged and nothing else
    for key, value in params.items():
        assert getattr(est, key) is value, f"{name}.__init__ changed parameter {key!r}"


# ----------------------------------------------------------------- contact-set checks
CASE_IDS = sorted(CONTACT_CASES)


@pytest.mark.parametrize("name", CASE_IDS)
def test_pickle_round_trip_gives_the_same_output(name):
    case = CONTACT_CASES[name]
    raw, y = case.data()
    X = case.wrap(raw)
    est = case.fit(case.make(), X, y)
    expected = case.out(est, X, X)
    restored = pickle.loads(pickle.dumps(est))
    assert_allclose(case.out(restored, X, X), expected, rtol=1e-12, atol=0)
    raw_new, _ = case.data(seed=5)
    if case.output != "labels":
        X_new = case.wrap(raw_new)
        assert_allclose(case.out(restored, X, X_new), case.out(est, X, X_new), rtol=1e-12, atol=0)


@pytest.mark.parametrize("name", CASE_IDS)
def test_views_and_lists_give_the_same_output(name):
    case = CONTACT_CASES[name]
    raw, y = case.data(n=30)
    X = case.wrap(raw)
    rows = np.arange(3, 27)
    view = X[rows]
    if case.multichannel:
        as_list = MultiChannelContactSets(
            {k: ContactSets.from_list([v[i] for i in rows]) for k, v in raw.items()}
        )
    else:
        as_list = [raw[i] for i in rows]
    a = case.fit(case.make(), view, y[rows])
    b = case.fit(case.make(), as_list, y[rows])
    assert_allclose(case.out(a, view, view), case.out(b, as_list, as_list), rtol=1e-10)
    if case.output != "labels":
        test_rows = np.arange(0, 3)
        assert_allclose(
            case.out(a, view, X[test_rows]),
            case.out(b, as_list, case.wrap(_subset(raw, test_rows, case))),
            rtol=1e-10,
        )


def _subset(raw, rows, case):
    if case.multichannel:
        return {k: [v[i] for i in rows] for k, v in raw.items()}
    return [raw[i] for i in rows]


#: Contact-set checks an estimator is expected to fail, and why (strict xfail: a fix shows).
EXPECTED_CONTACT_FAILURES = {
    ("test_n_features_mismatch_is_a_clear_error", "ConstantKernel"): (
        "its value ignores the contacts, so it never reads their width"
    ),
}


def _expect(request, test, name):
    reason = EXPECTED_CONTACT_FAILURES.get((test, name))
    if reason is not None:
        request.applymarker(pytest.mark.xfail(reason=reason, strict=True))


@pytest.mark.parametrize("name", [n for n in CASE_IDS if CONTACT_CASES[n].output != "labels"])
def test_n_features_mismatch_is_a_clear_error(request, name):
    _expect(request, "test_n_features_mismatch_is_a_clear_error", name)
    case = CONTACT_CASES[name]
    raw, y = case.data(d=6)
    est = case.fit(case.make(), case.wrap(raw), y)
    other, _ = case.data(d=5, seed=3)
    with pytest.raises(ValueError, match=r"(?i)feature"):
        case.out(est, None, case.wrap(other))


# ------------------------------------------------------- scikit-learn's estimator checks
def _expected_failed_checks(estimator):
    if isinstance(estimator, KernelLogisticRegression) and estimator.kernel == "precomputed":
        return {
            "check_decision_proba_consistency": (
                "the check feeds raw (n, 4) features to a kernel='precomputed' estimator instead "
                "of a square Gram matrix (it does not apply the pairwise tag)"
            )
        }
    return {}


ARRAY_ESTIMATORS = [
    ExpChi2Kernel(),
    ExpChi2Kernel(gamma=2.0),
    KernelLogisticRegression(kernel="rbf"),
    KernelLogisticRegression(kernel="precomputed"),
    SpectralContactClustering(kernel="rbf", n_trials=20),
    SpectralContactClustering(3, kernel="laplacian", n_init=2),
]


@parametrize_with_checks(ARRAY_ESTIMATORS, expected_failed_checks=_expected_failed_checks)
def test_sklearn_compatible(estimator, check):
    check(estimator)
