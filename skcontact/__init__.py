"""skcontact: learning contact distributions for robot manipulation tasks.

A scikit-learn plugin implementing Kroemer et al., "A Kernel-based Approach to Learning
Contact Distributions for Robot Manipulation Tasks" (Autonomous Robots, 2018).
"""

from . import io  # noqa: F401 -- installs the file formats behind ContactSets.save / load
from ._contact_sets import ContactSets
from ._grasp_search import GraspSearch, GraspSearchResult
from ._multichannel import MultiChannelContactSets
from .classifier import ContactClassifierCV
from .cluster import SpectralContactClustering
from .extraction import PointCloudContactExtractor, TactileContactExtractor
from .features import ContactSummaryFeatures
from .frames import ContactFrameAligner
from .kernel_approximation import ContactNystroem
from .kernels import (
    BagOfContacts,
    BhattacharyyaKernel,
    ExpChi2Kernel,
    NormalizedExpectedLikelihoodKernel,
)
from .linear_model import KernelLogisticRegression
from .placement import PlacementSearch

__version__ = "0.1.0.dev0"

__all__ = [
    "BagOfContacts",
    "BhattacharyyaKernel",
    "ContactClassifierCV",
    "ContactFrameAligner",
    "ContactNystroem",
    "ContactSets",
    "ContactSummaryFeatures",
    "ExpChi2Kernel",
    "GraspSearch",
    "GraspSearchResult",
    "KernelLogisticRegression",
    "MultiChannelContactSets",
    "NormalizedExpectedLikelihoodKernel",
    "PlacementSearch",
    "PointCloudContactExtractor",
    "SpectralContactClustering",
    "TactileContactExtractor",
    "__version__",
]
