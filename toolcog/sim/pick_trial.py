"""A pick trial: a free tool on the rack's pegs (or lying on the table), seen by the world's
cameras, grasped from what was seen and lifted by the robot's gripper.

Only the trial's set-up knows where the tool was put; the grasp comes from the rendered
cloud (:mod:`toolcog.sim.tool_perception`) through the medial-axis grasp candidates of
:mod:`toolcog.perception.tool_grasps`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np

from toolcog.motion.grasp_sequence import GraspParams, GraspSequence, plan_tool_grasp
from toolcog.objects.library import ObjectModel, make_object
from toolcog.sim.grasp import Picker, PickReport
from toolcog.sim.object_scene import rack_cameras, table_cameras
from toolcog.sim.tool_perception import SeenTool, see_rack_tool, see_table_tool
from toolcog.sim.tool_rack import hang_on_pegs, lay_on_table
from toolcog.sim.world import World, WorldLayout

Place = Literal["rack", "table"]


@dataclass
class PickTrial:
    """A world with a tool ready to pick, what the robot saw of it, and the grasp it plans."""

    world: World
    tool: ObjectModel
    seen: SeenTool
    sequence: GraspSequence


def pick_trial(
    robot: str,
    place: Place,
    rng: np.random.Generator,
    params: GraspParams | None = None,
    table_xy: tuple[float, float] = (0.6, -0.3),
    layout: WorldLayout | None = None,
) -> PickTrial:
    """Set up a trial: the L tool on the rack's pegs (seeded placement) or lying on the
    table at ``table_xy`` [m] (seeded yaw within ±0.3 rad), perceived, its grasp planned."""
    layout = layout or WorldLayout()
    tool = make_object("l_tool")
    params = params or GraspParams()
    if place == "rack":
        world = World(layout, rack_cameras(layout, 320, 240), robot=robot)
        pegs = hang_on_pegs(world, tool, rng)
        seen = see_rack_tool(world, rng, pegs)
    else:
        world = World(layout, table_cameras(layout, 640, 480), robot=robot)
        lay_on_table(world, tool, table_xy, float(rng.uniform(-0.3, 0.3)))
        seen = see_table_tool(world, rng)
    sequence = plan_tool_grasp(seen.points, seen.approach, params, seen.T_world_plane)
    return PickTrial(world, tool, seen, sequence)


def run_pick(trial: PickTrial, rng: np.random.Generator, hold: float = 2.0) -> PickReport:
    """The robot of ``trial.world`` picks the tool and holds it up for ``hold`` [s]."""
    picker = Picker(trial.world)
    return picker.pick(trial.tool.name, trial.sequence, rng, hold=hold)
