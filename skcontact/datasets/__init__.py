"""Physically labelled contact datasets for the paper's tasks.

Generators return a :class:`sklearn.utils.Bunch` whose ``contacts`` are
:class:`~skcontact.ContactSets` (world frame with interaction-frame metadata, except make_grasping, whose contacts are in the palm frame as in the paper), ``target`` the
labels, ``DESCR`` a description of the physics that produced them, and optionally the raw
point clouds of each scene; all accept ``return_X_y=True``.
"""

from ._base import clear_data_home, get_data_home
from ._compare import compare_backends
from ._grasp_quality import GraspQuality, grasp_qualities, grasp_quality
from ._grasping import make_grasping
from ._hand_grasping import make_hand_grasping
from ._interactions import make_interactions
from ._jaco import (
    HAND_OBJECTS,
    HELD_OUT_OBJECTS,
    TRAINING_OBJECTS,
    GraspApproach,
    JacoGraspScene,
)
from ._lifting import make_lifting
from ._stacking import make_stacking

__all__ = [
    "HAND_OBJECTS",
    "HELD_OUT_OBJECTS",
    "TRAINING_OBJECTS",
    "GraspApproach",
    "GraspQuality",
    "JacoGraspScene",
    "clear_data_home",
    "compare_backends",
    "get_data_home",
    "grasp_qualities",
    "grasp_quality",
    "make_grasping",
    "make_hand_grasping",
    "make_interactions",
    "make_lifting",
    "make_stacking",
]
