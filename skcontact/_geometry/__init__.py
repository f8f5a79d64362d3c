"""Exact block geometry, sampled point-cloud models, cloud noise and cloud checks.

Layer 0 of the package: shared by the dataset generators (:mod:`skcontact.datasets`), the
placement search (:mod:`skcontact.placement`) and the point-cloud extractor
(:mod:`skcontact.extraction`), and importing nothing else of skcontact, so that none of them
has to reach into another's private modules (and ``import skcontact`` loads no simulator).

Every block used by the dataset generators is a union of *vertical convex prisms*
(:class:`Part`): a convex polygon in the horizontal plane extruded between two heights. This
covers boxes, L-shaped (stepped) blocks, arches, upright cylinders (a circle, kept exactly for
sampling and mass and as a 64-gon for polygon clipping) and triangular prisms standing on a
triangular face, and it keeps the physics exact and cheap: volumes, centres of mass, the
footprint a block stands on and the top faces it offers are polygons.

The point-cloud models are sampled on regular grids over every face with outward normals;
faces shared between two parts of one block (e.g. the legs and the bar of an arch) are removed,
so the cloud is the block's outer surface only.

The package is split by concern: :mod:`._polygons` (2-D convex polygons), :mod:`._solids`
(parts, blocks, shape constructors and support) and :mod:`._clouds` (sphere/capsule
sampling, noise and unit-normal checks); every name is re-exported here.
"""

# Every name of the former single module is re-exported, the private helpers too (frames,
# extraction, _normals and the dataset generators import them from here), so the split
# changes no import path.
from ._clouds import (  # noqa: F401
    _UNIT_TOL,
    _check_unit_directions,
    _row_norms,
    _unit,
    _unit_rows,
    add_noise,
    check_cloud,
    sample_capsule,
    sample_sphere,
)
from ._polygons import (  # noqa: F401
    _EPS,
    CIRCLE_VERTICES,
    _circle_polygon,
    _polygon_centroid,
    _rectangle,
    clip_convex_polygons,
    convex_hull_2d,
    polygon_area,
    signed_distance_to_polygon,
)
from ._solids import (  # noqa: F401
    Block,
    Part,
    _disc_grid,
    _polygon_grid,
    arch,
    box,
    cylinder,
    l_block,
    stability_margin,
    support_polygon,
    triangular_prism,
)

__all__ = [
    "Block",
    "Part",
    "add_noise",
    "arch",
    "box",
    "check_cloud",
    "clip_convex_polygons",
    "convex_hull_2d",
    "cylinder",
    "l_block",
    "polygon_area",
    "sample_capsule",
    "sample_sphere",
    "signed_distance_to_polygon",
    "stability_margin",
    "support_polygon",
    "triangular_prism",
]
