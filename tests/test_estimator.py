"""Tests of the library's shared estimator plumbing (``skcontact._estimator``)."""

import inspect

import pytest
from sklearn.base import BaseEstimator

import skcontact
import skcontact.cluster
import skcontact.extraction
import skcontact.frames
import skcontact.gaussian_process
import skcontact.kernel_approximation
import skcontact.kernels
import skcontact.linear_model
import skcontact.placement
from skcontact._estimator import CachedParamNamesMixin
from skcontact.kernels import BhattacharyyaKernel


def _estimator_classes():
    modules = [
        skcontact,
        skcontact.cluster,
        skcontact.extraction,
        skcontact.frames,
        skcontact.gaussian_process,
        skcontact.kernel_approximation,
        skcontact.kernels,
        skcontact.linear_model,
        skcontact.placement,
    ]
    found = {}
    for module in modules:
        for name in getattr(module, "__all__", []):
            obj = getattr(module, name)
            if inspect.isclass(obj) and issubclass(obj, BaseEstimator):
                found[obj.__qualname__] = obj
    return sorted(found.values(), key=lambda c: c.__qualname__)


@pytest.mark.parametrize("cls", _estimator_classes(), ids=lambda c: c.__qualname__)
def test_public_estimators_cache_parameter_names_matching_their_signature(cls):
    assert issubclass(cls, CachedParamNamesMixin)
    expected = sorted(
        p.name
        for p in inspect.signature(cls.__init__).parameters.values()
        if p.name != "self" and p.kind != p.VAR_KEYWORD
    )
    assert cls._get_param_names() == expected
    assert cls._get_param_names() == expected  # served from the per-class cache


def test_cached_parameter_names_are_per_class():
    import inspect

    from skcontact.kernels import ContactCountKernel

    class Wider(BhattacharyyaKernel):
        def __init__(self, extra=1, sigma_p=0.01):
            super().__init__(sigma_p=sigma_p)
            self.extra = extra

    def signature_names(cls):
        return sorted(p for p in inspect.signature(cls.__init__).parameters if p != "self")

    # The parent's names are looked up first, so a subclass or sibling inheriting the
    # parent's cached list would fail here.
    assert sorted(BhattacharyyaKernel().get_params()) == signature_names(BhattacharyyaKernel)
    assert sorted(Wider(extra=3).get_params()) == ["extra", "sigma_p"]
    assert Wider(extra=3).get_params()["extra"] == 3
    assert sorted(ContactCountKernel().get_params()) == signature_names(ContactCountKernel)
    assert sorted(BhattacharyyaKernel().get_params()) == signature_names(BhattacharyyaKernel)
    # The returned list is a copy: changing it does not change later answers.
    BhattacharyyaKernel._get_param_names().append("bogus")
    assert "bogus" not in BhattacharyyaKernel().get_params()


def _learner_cases():
    import numpy as np

    from skcontact.cluster import SpectralContactClustering
    from skcontact.gaussian_process import (
        BhattacharyyaGPKernel,
        GPKernelTransformer,
        LearnedKernelLogisticRegression,
    )
    from skcontact.kernel_approximation import ContactNystroem
    from skcontact.linear_model import KernelLogisticRegression

    rng = np.random.default_rng(0)
    sets = [rng.normal(size=(3, 3)) for _ in range(4)]
    y = np.array([0, 1, 0, 1])
    gram = np.eye(4)
    return [
        (KernelLogisticRegression(), (gram, y)),
        (SpectralContactClustering(2), (gram,)),
        (ContactNystroem(n_components=2), (sets,)),
        (GPKernelTransformer(BhattacharyyaGPKernel()), (sets,)),
        (LearnedKernelLogisticRegression(), (sets, y)),
    ]


@pytest.mark.parametrize(
    "estimator, args", _learner_cases(), ids=[type(e).__name__ for e, _ in _learner_cases()]
)
def test_learners_declare_and_enforce_parameter_constraints(estimator, args):
    from sklearn.utils._param_validation import InvalidParameterError

    cls = type(estimator)
    # every constructor parameter is declared (scikit-learn's convention, checked at fit)
    assert set(cls._parameter_constraints) == set(cls._get_param_names())
    # ... and enforced on the smallest input: a value no constraint allows is rejected,
    # naming the parameter, before any data-dependent work
    for name in cls._get_param_names():
        broken = estimator.__class__(**{**estimator.get_params(deep=False), name: object()})
        with pytest.raises(InvalidParameterError, match=repr(name)):
            broken.fit(*args)
