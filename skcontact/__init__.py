"""skcontact: learning contact distributions for robot manipulation tasks.

A scikit-learn plugin implementing Kroemer et al., "A Kernel-based Approach to Learning
Contact Distributions for Robot Manipulation Tasks" (Autonomous Robots, 2018).
"""

from ._contact_sets import ContactSets
from ._grasp_search import GraspSearch, GraspSearchResult
from .cluster import SpectralContactClustering
from .extraction import PointCloudContactExtractor, TactileContactExtractor
from .frames import ContactFrameAligner
from .kernel_approximation import ContactNystroem
from .kernels import (
    BagOfContacts,
    BhattacharyyaKernel,
    ExpChi2Kernel,
    MultiChannelContactSets,
    NormalizedExpectedLikelihoodKernel,
)
from .linear_model import KernelLogisticRegression
from .placement import PlacementSearch

__version__ = "0.1.0.dev0"

__all__ = [
    "BagOfContacts",
    "BhattacharyyaKernel",
    "ContactFrameAligner",
    "ContactNystroem",
    "ContactSets",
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
