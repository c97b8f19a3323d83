"""What the robot sees of the Sec. 4.6 world, from camera frames: every object on the
rack, the tabletop, the object alone.

The frames (:class:`~toolcog.perception.camera_frames.CameraFrame`, from the simulator, a
real camera or the bus) are the only input besides what the robot knows of its
workplace: the layout's rack and table, and the rack's fixtures (board, shelf, pegs).
World frame [m]. No simulator here.
"""

from __future__ import annotations

from collections.abc import Sequence

from toolcog.errors import ToolcogError
from toolcog.kinematics.poses import FloatArray
from toolcog.layout import WorldLayout
from toolcog.objects.fixtures import Box
from toolcog.perception.camera_frames import CameraFrame, frame_cloud
from toolcog.perception.rack import SeenObject, perceive_rack_objects
from toolcog.perception.regions import rack_region, table_region
from toolcog.tooluse.perceive_tools import TablePerception, perceive_object, perceive_table


def rack_objects_in(
    frames: Sequence[CameraFrame], fixtures: Sequence[Box], layout: WorldLayout
) -> list[SeenObject]:
    """Every object on the rack in the rack cameras' ``frames`` (each view cut to the
    rack's volume), segmented one cluster each without the points on the ``fixtures``, in
    rack order (:func:`toolcog.perception.rack.perceive_rack_objects`)."""
    if not frames:
        raise ToolcogError("rack perception: no rack camera frame")
    views = [rack_region(frame_cloud(f), layout) for f in frames]
    return perceive_rack_objects(views, fixtures, shelf_z=layout.rack_z)


def table_in(frame: CameraFrame, layout: WorldLayout) -> TablePerception:
    """The task's object, target and obstacles in the table camera's ``frame``
    (:func:`toolcog.tooluse.perceive_tools.perceive_table`), the view cut to the table."""
    cloud = table_region(frame_cloud(frame), layout)
    return perceive_table(cloud.points, cloud.colours)


def object_in(frame: CameraFrame, layout: WorldLayout) -> FloatArray:
    """The object's centre (2,) [m] in the table camera's ``frame`` (the target may be
    hidden under it, or the obstacles behind the arm: only the object is asked for)."""
    cloud = table_region(frame_cloud(frame), layout)
    return perceive_object(cloud.points, cloud.colours)
