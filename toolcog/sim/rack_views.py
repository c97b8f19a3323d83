"""The robot's view of the Sec. 4.6 world: every object on the rack, and the tabletop.

Only rendered depth and colour reach what is returned (world frame [m]); the rack's known
fixtures (board, shelf, pegs) and the table's extent are what the robot knows of its
workplace. Nothing is read from the simulator's object poses.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from toolcog.kinematics.poses import FloatArray
from toolcog.perception.rack import SeenObject, perceive_rack_objects
from toolcog.sim.object_scene import RenderedCloud, render_cloud, render_rack_views
from toolcog.sim.tooluse_world import TooluseWorld
from toolcog.sim.world import WorldLayout
from toolcog.tooluse.perceive_tools import TablePerception, perceive_object, perceive_table

#: The table camera's region of interest reaches this high above the table top [m].
TABLE_ROI_HEIGHT = 0.3


def see_rack_objects(
    tw: TooluseWorld, rng: np.random.Generator, depth_noise: float = 0.001
) -> list[SeenObject]:
    """Every object on ``tw``'s rack, seen by its rack cameras (each view cut to the rack's
    volume), segmented one cluster each without the points on the pegs, in rack order
    (:func:`toolcog.perception.rack.perceive_rack_objects`)."""
    views = render_rack_views(tw.world, rng, depth_noise)
    return perceive_rack_objects(views, tw.fixtures, shelf_z=tw.world.layout.rack_z)


def truth_names(tw: TooluseWorld, seen: Sequence[SeenObject]) -> dict[str, str]:
    """Label -> library name of the rack object whose bounding-box centre lies nearest
    each seen object's (the set-up's truth: for reports and tests only)."""
    return {
        o.label: tw.truth.nearest_slot(0.5 * (o.points.min(axis=0) + o.points.max(axis=0))).name
        for o in seen
    }


def see_table(
    tw: TooluseWorld, rng: np.random.Generator, camera: str = "table", depth_noise: float = 0.001
) -> TablePerception:
    """The task's object, target and obstacles as ``camera`` sees them
    (:func:`toolcog.tooluse.perceive_tools.perceive_table`), the view cut to the table."""
    cloud = table_region(render_cloud(tw.world, camera, rng, depth_noise), tw.world.layout)
    return perceive_table(cloud.points, cloud.colours)


def see_object(
    tw: TooluseWorld, rng: np.random.Generator, camera: str = "table", depth_noise: float = 0.001
) -> FloatArray:
    """The object's centre (2,) [m] as ``camera`` sees it (the target may be hidden under
    it, or the obstacles behind the arm: only the object is asked for)."""
    cloud = table_region(render_cloud(tw.world, camera, rng, depth_noise), tw.world.layout)
    return perceive_object(cloud.points, cloud.colours)


def table_region(cloud: RenderedCloud, layout: WorldLayout, margin: float = 0.02) -> RenderedCloud:
    """The points over the table top (``margin`` [m] in from its edges), from just under
    it to TABLE_ROI_HEIGHT above, and not over the rack's footprint: the table camera's
    region of interest, without the floor, the rack and the robot above."""
    p = cloud.points
    half, centre = layout.table_top()
    over_table = np.all(np.abs(p[:, :2] - centre[:2]) < half[:2] - margin, axis=1)
    rack_half = 0.5 * np.array(layout.rack_size) + margin
    over_rack = np.all(np.abs(p[:, :2] - np.array(layout.rack_center)) < rack_half, axis=1)
    z = p[:, 2] - layout.table_z
    keep = over_table & ~over_rack & (z > -0.02) & (z < TABLE_ROI_HEIGHT)
    return RenderedCloud(p[keep], cloud.colours[keep], cloud.viewpoint)
