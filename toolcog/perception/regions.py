"""The workplace cameras' regions of interest: a view's cloud cut to the rack's volume or
to the space over the table top.

World frame and layout as in :mod:`toolcog.layout` [m]. The regions are what the robot
knows of its workplace (the rack's board and shelf, the table's extent), not of the
objects in it.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from toolcog.layout import WorldLayout, board_front_y
from toolcog.perception.camera_frames import ViewCloud

#: The table camera's region of interest reaches this high above the table top [m].
TABLE_ROI_HEIGHT = 0.3
#: The camera above the table; the rack's cameras' names start with RACK_CAMERA.
TABLE_CAMERA = "table"
RACK_CAMERA = "rack"


def rack_camera_names(names: Sequence[str]) -> list[str]:
    """The rack's cameras among ``names`` (``rack``, ``rack-low``, ...), in their order."""
    return [n for n in names if n.startswith(RACK_CAMERA)]


def rack_region(cloud: ViewCloud, layout: WorldLayout, margin: float = 0.15) -> ViewCloud:
    """The points in the rack's volume (above the shelf, over the board's width with
    ``margin`` [m] to spare, from behind the board to the shelf's front edge): the camera's
    region of interest, without the floor, the shelf top and whatever stands beyond."""
    p = cloud.points
    rx, ry = layout.rack_center
    half_x = 0.5 * layout.rack_size[0] + margin
    y_back = board_front_y(layout) - 0.05
    y_front = ry + 0.5 * layout.rack_size[1]
    keep = (
        (np.abs(p[:, 0] - rx) < half_x)
        & (p[:, 1] > y_back)
        & (p[:, 1] < y_front)
        & (p[:, 2] > layout.rack_z + 0.01)
    )
    return ViewCloud(p[keep], cloud.colours[keep], cloud.viewpoint)


def table_region(cloud: ViewCloud, layout: WorldLayout, margin: float = 0.02) -> ViewCloud:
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
    return ViewCloud(p[keep], cloud.colours[keep], cloud.viewpoint)
