"""Where the world's things are: the table and the rack, and objects to place, as plain data.

No SAPIEN here, so that planning and perception can build their geometry from the same
layout the simulator builds its scene from. World frame as in :mod:`toolcog.sim.world`:
origin on the floor under the robot, x towards the table, y left, z up; metres, seconds.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from toolcog.functionality.objects import ObjectSpec
from toolcog.kinematics.poses import SE3, FloatArray

if TYPE_CHECKING:
    from toolcog.motion.planning_scene import TabletopLayout


@dataclass(frozen=True)
class StaticBox:
    """A fixed box of the world (table top, leg, rack part): half extents (3,) and centre
    (3,), world frame, axis-aligned [m]."""

    name: str
    half: FloatArray
    centre: FloatArray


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

    def table_boxes(self) -> tuple[StaticBox, ...]:
        """The table: its top and four 5 cm legs standing on the floor, 5 cm in from the
        corners."""
        top, centre = self.table_top()
        boxes = [StaticBox("table", top, centre)]
        leg = np.array([0.025, 0.025, (self.table_z - self.table_thickness) / 2])
        for sx in (-1, 1):
            for sy in (-1, 1):
                c = np.array(self.table_center) + np.array(
                    [sx * (top[0] - 0.05), sy * (top[1] - 0.05)]
                )
                boxes.append(StaticBox("table_leg", leg, np.array([*c, leg[2]])))
        return tuple(boxes)

    def rack_boxes(self) -> tuple[StaticBox, ...]:
        """The rack: a 2 cm shelf on a base reaching the floor, and a 70 cm high, 2 cm thick
        back board standing on the shelf's -y edge (its front face at y = centre - depth/2)."""
        half = np.array([self.rack_size[0] / 2, self.rack_size[1] / 2, 0.01])
        shelf = StaticBox("rack_shelf", half, np.array([*self.rack_center, self.rack_z - 0.01]))
        board = StaticBox(
            "rack_board",
            np.array([half[0], 0.01, 0.35]),
            np.array(
                [self.rack_center[0], self.rack_center[1] - half[1] - 0.01, self.rack_z + 0.35]
            ),
        )
        post = np.array([half[0], half[1], (self.rack_z - 0.02) / 2])
        base = StaticBox("rack_base", post, np.array([*self.rack_center, post[2]]))
        return shelf, board, base

    def static_boxes(self) -> tuple[StaticBox, ...]:
        """Every fixed box of the world: the table's, then the rack's."""
        return self.table_boxes() + self.rack_boxes()


def board_front_y(layout: WorldLayout | TabletopLayout) -> float:
    """World y [m] of the rack board's front face (the board stands on the shelf's -y edge)."""
    return layout.rack_center[1] - 0.5 * layout.rack_size[1]


def backstops(layout: WorldLayout | TabletopLayout) -> tuple[tuple[FloatArray, FloatArray], ...]:
    """The surfaces a tool to be grasped rests against, as (point, normal) planes facing
    the gripper, world frame [m]: the rack board's front face (normal +y) and the table top
    (normal +z). A grasp sinks no deeper than its fingertips have room before them."""
    board = np.array([layout.rack_center[0], board_front_y(layout), layout.rack_z])
    table = np.array([*layout.table_center, layout.table_z])
    return (board, np.array([0.0, 1.0, 0.0])), (table, np.array([0.0, 0.0, 1.0]))


@dataclass(frozen=True)
class PlacedObject:
    """An object of the scene: its shape, start pose (world) and colour (RGBA)."""

    name: str
    spec: ObjectSpec
    pose: SE3
    color: tuple[float, float, float, float] = (0.9, 0.8, 0.1, 1.0)
