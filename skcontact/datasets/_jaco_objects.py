"""The objects of the Jaco grasp trials: their catalogue and their mjcf bodies.

:data:`HAND_OBJECTS` lists every object (shape, dimensions, mass), split into
:data:`TRAINING_OBJECTS` and :data:`HELD_OUT_OBJECTS`; :func:`_add_object` builds an object's
geoms (uniform density) on a ``dm_control.mjcf`` body. Also the optional imports of
``mujoco`` and ``dm_control`` (the ``hands`` extra), done only when a scene is built.
"""

from __future__ import annotations

import numpy as np

from .._optional import import_optional

#: Object catalogue: name -> (shape, dimensions in metres, mass in kg). Shapes: ``box``
#: (half-sizes), ``cylinder`` and ``capsule`` (radius, half-length), ``sphere`` (radius),
#: ``l_shape`` (half-sizes of the long bar; the foot is a bar of the same section),
#: ``mug`` (body radius, body half-height; the handle is a capsule on the side).
HAND_OBJECTS = {
    "box_small": ("box", (0.020, 0.025, 0.035), 0.15),
    "box_medium": ("box", (0.025, 0.035, 0.050), 0.30),
    "box_flat": ("box", (0.045, 0.030, 0.015), 0.25),
    "box_large": ("box", (0.035, 0.045, 0.060), 0.50),
    "cylinder_thin": ("cylinder", (0.015, 0.050), 0.10),
    "cylinder_medium": ("cylinder", (0.028, 0.045), 0.30),
    "cylinder_wide": ("cylinder", (0.040, 0.035), 0.40),
    "sphere_small": ("sphere", (0.025,), 0.10),
    "sphere_medium": ("sphere", (0.035,), 0.25),
    "sphere_large": ("sphere", (0.045,), 0.45),
    "capsule_small": ("capsule", (0.018, 0.030), 0.12),
    "capsule_long": ("capsule", (0.025, 0.050), 0.30),
    "l_small": ("l_shape", (0.015, 0.015, 0.040), 0.20),
    "l_large": ("l_shape", (0.020, 0.020, 0.055), 0.40),
    "mug_small": ("mug", (0.028, 0.040), 0.25),
    "mug_large": ("mug", (0.038, 0.050), 0.45),
}

#: Objects the experiments train on; :data:`HELD_OUT_OBJECTS` are other shapes and sizes.
TRAINING_OBJECTS = (
    "box_small",
    "box_large",
    "cylinder_thin",
    "cylinder_wide",
    "sphere_small",
    "sphere_large",
    "capsule_long",
    "l_large",
    "mug_small",
)
HELD_OUT_OBJECTS = (
    "box_medium",
    "box_flat",
    "cylinder_medium",
    "sphere_medium",
    "capsule_small",
    "l_small",
    "mug_large",
)


def _mujoco():
    return import_optional("mujoco", extra="hands", purpose="Simulating robot-hand grasps")


def _dm_control():
    mjcf = import_optional(
        "dm_control.mjcf",
        extra="hands",
        purpose="Building robot-hand grasping scenes",
        package="dm-control",
    )
    kinova = import_optional(
        "dm_control.entities.manipulators.kinova",
        extra="hands",
        purpose="The Kinova Jaco hand",
        package="dm-control",
    )
    return mjcf, kinova


def _check_object(name):
    if not isinstance(name, str) or name not in HAND_OBJECTS:
        raise ValueError(f"Unknown object {name!r}; choose from {sorted(HAND_OBJECTS)}.")
    return name


def _add_object(body, shape, dims, mass, friction):
    """Add the object's geoms (uniform density, total ``mass``) to ``body``; return them."""
    fr = [friction, 0.005, 0.0001]
    if shape == "box":
        geoms = [body.add("geom", name="object_0", type="box", size=list(dims))]
    elif shape == "sphere":
        geoms = [body.add("geom", name="object_0", type="sphere", size=list(dims))]
    elif shape in ("cylinder", "capsule"):
        geoms = [body.add("geom", name="object_0", type=shape, size=list(dims))]
    elif shape == "l_shape":
        a, b, c = dims
        # long vertical bar and a foot along +x at its bottom (an L seen from the side)
        geoms = [
            body.add("geom", name="object_0", type="box", size=[a, b, c], pos=[-a, 0, 0]),
            body.add(
                "geom", name="object_1", type="box", size=[c / 2, b, a], pos=[c / 2, 0, a - c]
            ),
        ]
    elif shape == "mug":
        r, h = dims
        handle = 0.35 * r
        geoms = [
            body.add("geom", name="object_0", type="cylinder", size=[r, h]),
            body.add(
                "geom",
                name="object_1",
                type="capsule",
                size=[0.25 * r, 0.55 * h],
                pos=[r + handle, 0, 0],
            ),
        ]
    else:  # pragma: no cover - the catalogue only holds the shapes above
        raise ValueError(f"Unknown shape {shape!r}.")
    for g in geoms:
        g.friction = fr
        g.condim = 4
        g.solref = [0.01, 1]
    # mass split over the geoms by volume so the object has a uniform density
    vols = [_geom_volume(g.type, g.size) for g in geoms]
    total_volume = sum(vols)
    for g, v in zip(geoms, vols, strict=True):
        g.mass = mass * v / total_volume
    return geoms


def _geom_volume(kind, size):
    s = np.asarray(size, dtype=float)
    if kind == "box":
        return 8.0 * float(np.prod(s))
    if kind == "sphere":
        return 4.0 / 3.0 * np.pi * s[0] ** 3
    if kind == "cylinder":
        return np.pi * s[0] ** 2 * 2 * s[1]
    return np.pi * s[0] ** 2 * 2 * s[1] + 4.0 / 3.0 * np.pi * s[0] ** 3  # capsule
