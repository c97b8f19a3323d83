"""Where the world's things are: the table and the rack, and objects to place, as plain data.

No SAPIEN here, so that planning and perception can build their geometry from the same
layout the simulator builds its scene from. World frame as in :mod:`toolcog.sim.world`:
origin on the floor under the robot, x towards the table, y left, z up; metres, seconds.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from toolcog.functionality.objects import ObjectSpec
from toolcog.kinematics.poses import SE3, FloatArray


@dataclass(frozen=True)
class WorldLayout:
    """Where things are.

    Fields:
        table_center: centre of the table top (x, y) [m]; table_size: (depth x, width y) [m].
        table_z: table-top height [m]; table_thickness: of the top [m].
        rack_center: centre of the tool rack's shelf (x, y) [m]; rack_size: shelf (x, y) [m];
        rack_z: height of the shelf [m]; the rack's back board stands on its -y edge.
        timestep: physics step [s].
        stiffness, damping: joint PD gains [N/m or Nm/rad, N s/m or Nm s/rad].
    """

    table_center: tuple[float, float] = (0.85, 0.0)
    table_size: tuple[float, float] = (1.0, 2.0)
    table_z: float = 0.72
    table_thickness: float = 0.05
    rack_center: tuple[float, float] = (0.15, -0.95)
    rack_size: tuple[float, float] = (0.6, 0.25)
    rack_z: float = 0.8
    timestep: float = 1.0 / 250.0
    stiffness: float = 1.0e5
    damping: float = 2.0e3

    def table_top(self) -> tuple[FloatArray, FloatArray]:
        """The table top as a box: half extents (3,) and centre (3,), world [m]."""
        half = np.array([self.table_size[0] / 2, self.table_size[1] / 2, self.table_thickness / 2])
        return half, np.array([*self.table_center, self.table_z - half[2]])


@dataclass(frozen=True)
class PlacedObject:
    """An object of the scene: its shape, start pose (world) and colour (RGBA)."""

    name: str
    spec: ObjectSpec
    pose: SE3
    color: tuple[float, float, float, float] = (0.9, 0.8, 0.1, 1.0)
