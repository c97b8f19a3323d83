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

from toolcog.functionality.objects import ObjectSpec
from toolcog.kinematics.poses import SE3
from toolcog.kinematics.tool_extension import (
    attach_perceived_tool,
    corrected_tool_pose,
    perceived_tool_pieces,
)
from toolcog.kinematics.tool_geometry import grown_cells
from toolcog.motion.planning import ToolAttachment
from toolcog.motion.planning_scene import Box as PlanningBox
from toolcog.motion.planning_scene import ConvexMesh, Primitive
from toolcog.motion.task_controllers import MotionParams, plan_push
from toolcog.motion.tool_frames import cloud_in_tool_frame, end_push_frame
from toolcog.objects.fixtures import Box
from toolcog.objects.library import ObjectModel, make_object
from toolcog.sim.grasp import Picker, PickReport, PushReport, world_picker
from toolcog.sim.object_scene import rack_cameras, table_cameras
from toolcog.sim.tool_perception import SeenTool, see_rack_tool, see_table_tool
from toolcog.sim.tool_rack import hang_on_pegs, lay_on_table
from toolcog.sim.world import PlacedObject, World, WorldLayout
from toolcog.tooluse.grasp_sequence import GraspParams, GraspSequence, plan_tool_grasp

Place = Literal["rack", "table"]


@dataclass
class PickTrial:
    """A world with a tool ready to pick, what the robot saw of it, and the grasp it plans.

    ``T_world_tool_seen`` is where the simulator had the tool when it was seen: it stands in
    for re-perceiving the tool in the hand (the in-hand pose measurement), nothing else.
    """

    world: World
    tool: ObjectModel
    seen: SeenTool
    sequence: GraspSequence
    T_world_tool_seen: SE3
    fixtures: tuple[Box, ...] = ()

    def obstacles(self) -> list[Primitive]:
        """What the planner must avoid on the way to the pre-grasp, besides the table and
        the rack: the rack's pegs and the tool as seen (its cloud's grown voxel cells)."""
        pegs: list[Primitive] = [
            PlanningBox(f"peg{i}", tuple(2.0 * b.half), SE3.from_translation(b.center))  # type: ignore[arg-type]
            for i, b in enumerate(self.fixtures)
        ]
        cells = grown_cells(self.seen.points)
        return pegs + [ConvexMesh(f"seen_tool{i}", v, SE3.identity()) for i, v in enumerate(cells)]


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
    pegs: tuple[Box, ...] = ()
    if place == "rack":
        world = World(layout, rack_cameras(layout, 320, 240), robot=robot)
        pegs = hang_on_pegs(world, tool, rng)
        seen = see_rack_tool(world, rng, pegs)
    else:
        world = World(layout, table_cameras(layout, 640, 480), robot=robot)
        lay_on_table(world, tool, table_xy, float(rng.uniform(-0.3, 0.3)))
        seen = see_table_tool(world, rng)
    sequence = plan_tool_grasp(seen.points, seen.approach, params, seen.T_world_plane)
    return PickTrial(world, tool, seen, sequence, world.object_pose(tool.name), pegs)


def run_pick(trial: PickTrial, rng: np.random.Generator, hold: float = 2.0) -> PickReport:
    """The robot of ``trial.world`` picks the tool and holds it up for ``hold`` [s]."""
    picker = world_picker(trial.world)
    return picker.pick(trial.tool.name, trial.sequence, rng, trial.obstacles(), hold=hold)


#: The box the held tool pushes: 5 x 5 x 7 cm [m], 0.1 kg.
PUSHED_BOX = ObjectSpec("box", (0.05, 0.05, 0.07), density=600.0)

#: The push: 8 cm/s, the tool kept 1.5 cm clear of the table (it must not drag on it).
PUSH_MOTION = MotionParams(speed=0.08, table_clearance=0.015)


def push_with_held_tool(
    trial: PickTrial,
    picker: Picker,
    rng: np.random.Generator,
    box_xy: tuple[float, float] = (0.8, -0.3),
    distance: float = 0.08,
) -> tuple[PushReport, float]:
    """After the pick: a box on the table at ``box_xy``, pushed ``distance`` [m] along +x by
    the end of the held tool (eq. 20: the tool attached to the kinematics at its measured
    pose in the hand, its push frame the touching frame of the same push controller).
    Returns the push report and how far the box moved along x [m]."""
    world, name = trial.world, trial.tool.name
    T_world_grasp = trial.sequence.grasp
    points_tool = cloud_in_tool_frame(trial.seen.points, T_world_grasp)
    T_tool_push = end_push_frame(points_tool)
    T_tcp_tool = corrected_tool_pose(
        SE3.identity(), T_world_grasp.inverse() @ trial.T_world_tool_seen, picker.in_hand(name)
    )
    frames = {"tool_push": T_tool_push}
    held = attach_perceived_tool(picker.robot, picker.tcp, T_tcp_tool, points_tool, frames=frames)
    attachment = ToolAttachment(picker.tcp, T_tcp_tool, perceived_tool_pieces(points_tool))
    z = world.layout.table_z
    size = PUSHED_BOX.size
    centre = np.array([*box_xy, z + size[2] / 2])
    lifted = SE3.from_translation(centre + np.array([0.0, 0.0, 1e-4]))
    world.add_object(PlacedObject("pushed", PUSHED_BOX, lifted))
    box = PlanningBox("pushed", size, SE3.from_translation(centre))
    body = T_tool_push.inverse().apply(points_tool)
    motion = plan_push(
        (1.0, 0.0, 0.0), centre, size[0] / 2, size[2], z, body, distance, PUSH_MOTION
    )
    start = world.object_pose("pushed").translation
    report = picker.push(name, held, attachment, "tool_push", motion, rng, "pushed", [box])
    moved = float(world.object_pose("pushed").translation[0] - start[0])
    return report, moved
