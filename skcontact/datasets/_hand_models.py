"""Geometry of the simulated three-fingered hands: the hand model and its two instances.

A :class:`HandModel` describes a flat palm plate and three two-link capsule fingers (their
bases, closing directions, joint limits and taxel layout); :data:`BARRETT_LIKE` and
:data:`REFLEX_LIKE` are the two hands of the grasping data set, and :func:`hand_arrays` packs
a model into the float arrays the compiled grasp simulation takes. Also the link ids
(:data:`PALM`, :data:`LINK_NAMES`) and the per-grasp contact capacity (:data:`MAX_CONTACTS`).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

# Link ids of contacts and taxels.
PALM = 0
LINK_NAMES = (
    "palm",
    "f1_proximal",
    "f1_distal",
    "f2_proximal",
    "f2_distal",
    "f3_proximal",
    "f3_distal",
)

MAX_CONTACTS = 16  # palm: up to 4, each link: up to 2


class HandModel(NamedTuple):
    """Geometry of a three-fingered hand (lengths in metres, angles in radians).

    The palm frame has its origin at the centre of the palm plate, ``z`` along the palm
    normal (the approach direction, pointing from the palm to the object), fingers 1 and 2 on
    the ``-y`` side (they rotate about the palm normal by ``+spread`` and ``-spread``) and
    finger 3 opposite them on the ``+y`` side.
    """

    name: str
    palm_half: tuple  # half-sizes of the palm plate along x and y
    palm_pad: float  # padding: the palm touches at this distance from the plate
    finger_base: tuple  # (x, y) of the three finger joints in the palm plane
    closing_dir: tuple  # closing direction (x, y) of each finger at zero spread
    spread_sign: tuple  # how each finger rotates with the spread angle
    proximal_length: float
    distal_length: float
    link_radius: float  # capsule radius of the links
    theta_open: float  # proximal angle of the open hand (negative: splayed outwards)
    theta_max: float  # proximal joint limit
    phi_open: float  # distal angle (relative to the proximal link) of the open hand
    coupling: float  # distal angle gained per radian of proximal motion
    phi_max: float  # distal joint limit
    spread_range: tuple  # range of the spread (preshape) angle sampled for grasps
    proximal_taxels: tuple  # taxel positions along the proximal link (distance from joint)
    distal_taxels: tuple  # taxel positions along the distal link (distance from knuckle)
    palm_segments: tuple  # (x_lo, x_hi, y_lo, y_hi) of each palm sensor segment


BARRETT_LIKE = HandModel(
    name="barrett-like",
    palm_half=(0.04, 0.04),
    palm_pad=0.003,
    finger_base=((0.025, -0.025), (-0.025, -0.025), (0.0, 0.025)),
    closing_dir=((0.0, 1.0), (0.0, 1.0), (0.0, -1.0)),
    spread_sign=(1.0, -1.0, 0.0),
    proximal_length=0.070,
    distal_length=0.056,
    link_radius=0.009,
    theta_open=-0.7,
    theta_max=2.4,
    phi_open=0.35,
    coupling=1.0 / 3.0,
    phi_max=2.2,
    spread_range=(0.0, np.pi / 2),
    proximal_taxels=(),
    distal_taxels=(),
    palm_segments=(),
)
"""Barrett-like hand (BH8 proportions): 7.0 cm proximal and 5.6 cm distal links, 1:3 coupling."""

REFLEX_LIKE = HandModel(
    name="reflex-like",
    palm_half=(0.045, 0.035),
    palm_pad=0.003,
    finger_base=((0.025, -0.03), (-0.025, -0.03), (0.0, 0.03)),
    closing_dir=((0.0, 1.0), (0.0, 1.0), (0.0, -1.0)),
    spread_sign=(1.0, -1.0, 0.0),
    proximal_length=0.062,
    distal_length=0.042,
    link_radius=0.008,
    theta_open=-0.45,
    theta_max=2.3,
    phi_open=0.1,
    coupling=0.5,
    phi_max=2.0,
    spread_range=(0.0, 0.0),
    proximal_taxels=(0.014, 0.022, 0.030, 0.038, 0.046),
    distal_taxels=(0.011, 0.019, 0.027, 0.035),
    palm_segments=(
        (-0.045, -0.015, -0.035, 0.035),
        (-0.015, 0.015, -0.035, 0.035),
        (0.015, 0.045, -0.035, 0.035),
    ),
)
"""ReFlex-like hand: 9 taxels per finger at 8 mm pitch (5 proximal, 4 distal), 3 palm segments.

Grasps use the cylindrical preshape (zero spread), as in the paper's real-robot data set.
"""


def hand_arrays(hand):
    """Pack a HandModel into the float arrays the compiled kernels take."""
    base = np.array(hand.finger_base, dtype=np.float64)
    closing = np.array(hand.closing_dir, dtype=np.float64)
    closing /= np.linalg.norm(closing, axis=1, keepdims=True)
    scalars = np.array(
        [
            hand.palm_half[0],
            hand.palm_half[1],
            hand.palm_pad,
            hand.proximal_length,
            hand.distal_length,
            hand.link_radius,
            hand.theta_open,
            hand.theta_max,
            hand.phi_open,
            hand.coupling,
            hand.phi_max,
        ],
        dtype=np.float64,
    )
    return base, closing, np.array(hand.spread_sign, dtype=np.float64), scalars
