"""Scenes to start from: the table with random cubes and upright cylinders on it.

World frame as in :mod:`toolcog.sim.world` (metres); every draw goes through the passed
generator.
"""

from __future__ import annotations

import numpy as np

from toolcog.errors import ToolcogError
from toolcog.functionality.objects import ObjectSpec, Shape
from toolcog.kinematics.poses import SE3
from toolcog.layout import PlacedObject, WorldLayout
from toolcog.sim.cameras import CameraSpec
from toolcog.sim.world import World

OBJECT_COLORS = (
    (0.9, 0.8, 0.1, 1.0),
    (0.85, 0.15, 0.1, 1.0),
    (0.2, 0.4, 0.85, 1.0),
    (0.2, 0.7, 0.3, 1.0),
)


def random_table_objects(
    rng: np.random.Generator,
    layout: WorldLayout,
    n_objects: int,
    size_range: tuple[float, float] | None = None,
) -> list[PlacedObject]:
    """``n_objects`` cubes/upright cylinders resting on the table's central part.

    Args:
        size_range: (min, max) of a cube's side and a cylinder's diameter and height [m];
            default: ``objects.min_size``/``max_size`` of the acquisition config (2-8 cm).
    """
    if n_objects < 0:
        raise ToolcogError(f"the number of objects must be >= 0, got {n_objects}")
    if size_range is None:
        from toolcog.functionality.config import load_acquisition_config

        o = load_acquisition_config().objects
        size_range = (o.min_size, o.max_size)
    lo_size, hi_size = size_range
    if not 0 < lo_size <= hi_size:
        raise ToolcogError(f"object size range must be 0 < min <= max [m], got {size_range}")
    objects = []
    for i in range(n_objects):
        shape: Shape = "box" if rng.random() < 0.5 else "cylinder"
        w, h = rng.uniform(lo_size, hi_size, size=2)
        x = rng.uniform(layout.table_center[0] - 0.3, layout.table_center[0] + 0.3)
        y = rng.uniform(layout.table_center[1] - 0.6, layout.table_center[1] + 0.6)
        if shape == "box":
            h = w  # a cube
        spec = ObjectSpec(shape, (float(w), float(w), float(h)))
        pose = SE3.from_translation([x, y, layout.table_z + h / 2 + 1e-4])
        objects.append(
            PlacedObject(f"object{i}", spec, pose, OBJECT_COLORS[i % len(OBJECT_COLORS)])
        )
    return objects


def tabletop_scene(
    rng: np.random.Generator,
    n_objects: int = 2,
    layout: WorldLayout | None = None,
    cameras: tuple[CameraSpec, ...] | None = None,
) -> World:
    """A new world with ``n_objects`` random objects on the table (see :func:`reset_tabletop`)."""
    world = World(layout, cameras)
    reset_tabletop(world, rng, n_objects)
    return world


def reset_tabletop(world: World, rng: np.random.Generator, n_objects: int = 2) -> None:
    """Robot home, clock at 0, and ``n_objects`` fresh random objects on the table
    (:func:`random_table_objects`).

    Seeded through ``rng``: the same generator state reproduces the same observation.
    """
    world.clear()
    for obj in random_table_objects(rng, world.layout, n_objects):
        world.add_object(obj)
