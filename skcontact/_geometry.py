"""TEMP shim: re-exports the shared geometry from its current homes until the datasets helper's
layer-0 ``skcontact/_geometry.py`` is merged (the integrator drops this file)."""

from .datasets._base import _add_noise as add_noise
from .datasets._geometry import (
    Block,
    arch,
    box,
    clip_convex_polygons,
    cylinder,
    l_block,
    polygon_area,
    triangular_prism,
)
from .extraction import _cloud as check_cloud

__all__ = [
    "Block",
    "add_noise",
    "arch",
    "box",
    "check_cloud",
    "clip_convex_polygons",
    "cylinder",
    "l_block",
    "polygon_area",
    "triangular_prism",
]
