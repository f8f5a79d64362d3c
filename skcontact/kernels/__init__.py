"""Kernels between contact sets: the Bhattacharyya kernel and the paper's baselines.

All kernels are transformers: ``fit(X)`` remembers the training sets, ``transform(X)``
returns ``K(X, X_train)`` and ``fit_transform(X)`` the symmetric Gram matrix, ready for
estimators with ``kernel="precomputed"``. Gram matrices of whole datasets, the datasets mapped
once by set-by-set transformers and the per-dataset set statistics are cached across
cross-validation folds and calls; :func:`clear_cache`, :func:`set_cache_limit` and
:func:`cache_info` act on all three (see :mod:`skcontact._cache`).
"""

from ._bhattacharyya import BhattacharyyaKernel, bhattacharyya_kernel
from ._blocks import iter_gram_blocks
from ._bof import BagOfContacts, ExpChi2Kernel
from ._cache import cache_info, clear_cache, set_cache_limit
from ._channels import ChannelKernel, MultiChannelContactSets, check_multichannel_contact_sets
from ._compose import ConstantKernel, KernelOperatorsMixin, ProductKernel, ScaledKernel, SumKernel
from ._count import ContactCountKernel, ContactMomentsKernel
from ._gaussian import ard_grid, build_sigma0, iso_grid, set_moments
from ._nel import NormalizedExpectedLikelihoodKernel

__all__ = [
    "BagOfContacts",
    "BhattacharyyaKernel",
    "ChannelKernel",
    "ConstantKernel",
    "ContactCountKernel",
    "ContactMomentsKernel",
    "ExpChi2Kernel",
    "KernelOperatorsMixin",
    "MultiChannelContactSets",
    "NormalizedExpectedLikelihoodKernel",
    "ProductKernel",
    "ScaledKernel",
    "SumKernel",
    "ard_grid",
    "bhattacharyya_kernel",
    "build_sigma0",
    "cache_info",
    "check_multichannel_contact_sets",
    "clear_cache",
    "iso_grid",
    "iter_gram_blocks",
    "set_cache_limit",
    "set_moments",
]
