"""The robot's view of the Sec. 4.6 world in SAPIEN: the cameras' frames captured
(:func:`~toolcog.sim.object_scene.capture_frame`, the depth sensor's noise added) and
perceived by :mod:`toolcog.tooluse.camera_views`, which works on frames alone.

Only rendered depth and colour reach what is returned (world frame [m]); the rack's known
fixtures (board, shelf, pegs) and the table's extent are what the robot knows of its
workplace. Nothing is read from the simulator's object poses.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from toolcog.kinematics.poses import FloatArray
from toolcog.perception.rack import SeenObject
from toolcog.perception.regions import TABLE_CAMERA
from toolcog.sim.object_scene import capture_frame, capture_rack_frames
from toolcog.sim.tooluse_world import TooluseWorld
from toolcog.tooluse.camera_views import object_in, rack_objects_in, table_in
from toolcog.tooluse.perceive_tools import TablePerception


def see_rack_objects(
    tw: TooluseWorld, rng: np.random.Generator, depth_noise: float = 0.001
) -> list[SeenObject]:
    """Every object on ``tw``'s rack, seen by its rack cameras
    (:func:`toolcog.tooluse.camera_views.rack_objects_in`)."""
    frames = capture_rack_frames(tw.world, rng, depth_noise)
    return rack_objects_in(frames, tw.fixtures, tw.world.layout)


def truth_names(tw: TooluseWorld, seen: Sequence[SeenObject]) -> dict[str, str]:
    """Label -> library name of the rack object whose bounding-box centre lies nearest
    each seen object's (the set-up's truth: for reports and tests only)."""
    return {
        o.label: tw.truth.nearest_slot(0.5 * (o.points.min(axis=0) + o.points.max(axis=0))).name
        for o in seen
    }


def see_table(
    tw: TooluseWorld,
    rng: np.random.Generator,
    camera: str = TABLE_CAMERA,
    depth_noise: float = 0.001,
) -> TablePerception:
    """The task's object, target and obstacles as ``camera`` sees them
    (:func:`toolcog.tooluse.camera_views.table_in`)."""
    return table_in(capture_frame(tw.world, camera, rng, depth_noise), tw.world.layout)


def see_object(
    tw: TooluseWorld,
    rng: np.random.Generator,
    camera: str = TABLE_CAMERA,
    depth_noise: float = 0.001,
) -> FloatArray:
    """The object's centre (2,) [m] as ``camera`` sees it
    (:func:`toolcog.tooluse.camera_views.object_in`)."""
    return object_in(capture_frame(tw.world, camera, rng, depth_noise), tw.world.layout)
