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
