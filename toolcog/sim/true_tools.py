"""The rack's tools as they truly are: their library shapes, hung untilted on the rack,
seen whole from the rack camera's side, for deciding which placements a tool can do.

A test set's definition, never the task's input: the issue asks for random placements
"within a tool's reach", and what a tool reaches depends on its shape, where the hand can
hold it and how far the arm carries it. :class:`ToolReach` asks the same augmentation the
robot runs, over tools perceived from noise-free clouds of their true surfaces, whether
any of them has a plan. The robot itself still sees the tools only through its cameras.

World frame: origin on the floor under the robot, x towards the table, z up; metres.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence

import numpy as np
import trimesh
from numpy.typing import NDArray

from toolcog.kinematics.poses import SE3, FloatArray
from toolcog.kinematics.robot_config import RobotConfig
from toolcog.layout import WorldLayout
from toolcog.objects.library import ObjectModel, make_object
from toolcog.sim.object_scene import rack_cameras
from toolcog.sim.tool_rack import PegParams, peg_pose
from toolcog.sim.tooluse_world import HANG_GAP, peg_primitives, plan_rack
from toolcog.tooluse.grasp_balance import holdable_grasps
from toolcog.tooluse.perceive_tools import NotATool, perceive_tool, seen_thickness
from toolcog.tooluse.perceived_tool import MOTIONS, PerceivedTool
from toolcog.tooluse.robot_solve import choose_tool
from toolcog.tooluse.scene import Scene
from toolcog.tooluse.tooluse_robot import ToolUseRobot

BoolArray = NDArray[np.bool_]

#: Surface samples per tool before the hidden side is dropped.
SAMPLES = 20000


def visible_surface(
    mesh: trimesh.Trimesh, T_world_object: SE3, viewpoint: FloatArray, n: int = SAMPLES
) -> tuple[FloatArray, FloatArray]:
    """Points and outward normals (world, (M, 3)) of ``mesh`` placed at ``T_world_object``
    on the faces turned towards ``viewpoint`` (3,) [m]; no occlusion test (a flat tool
    hides little of itself from one side)."""
    points, faces = trimesh.sample.sample_surface(mesh, n, seed=0)
    p = T_world_object.apply(np.asarray(points, dtype=float))
    normals = T_world_object.apply_direction(np.asarray(mesh.face_normals[faces], dtype=float))
    facing = np.einsum("ij,ij->i", normals, viewpoint - p) > 0.0
    return p[facing], normals[facing]


def hung_poses(models: Sequence[ObjectModel], layout: WorldLayout) -> dict[str, SE3]:
    """``T_world_object`` of each of ``models`` that hangs on the rack, untilted, centred and
    balanced on its row's pegs (the rows of :func:`~toolcog.sim.tooluse_world.plan_rack`)."""
    plan = plan_rack(models, layout)
    poses: dict[str, SE3] = {}
    for model, z in zip(plan.tools, plan.rows, strict=True):
        params = PegParams(height=z - layout.rack_z)
        poses[model.name] = peg_pose(
            model,
            layout,
            np.random.default_rng(0),
            params,
            gap=(HANG_GAP[0], HANG_GAP[0]),
            shift=0.0,
            max_turn=0.0,
            drop=0.0,
            balanced=True,
        )
    return poses


def true_rack_tools(
    rack: Sequence[str], layout: WorldLayout, gripper_force: float
) -> list[PerceivedTool]:
    """The hanging tools of ``rack`` (library names) from their true visible surfaces, every
    point of their 2D outlines able to push or pull (no functionality template decides),
    their grasps cut to what ``gripper_force`` [N] holds; a tool the perception finds no 2D
    tool in is left out."""
    models = [make_object(name) for name in rack]
    camera = rack_cameras(layout, views=1)[0].pose
    assert camera is not None  # the rack camera is placed by its layout
    viewpoint = camera.translation
    tools = []
    for name, pose in hung_poses(models, layout).items():
        model = next(m for m in models if m.name == name)
        points, normals = visible_surface(model.mesh, pose, viewpoint)
        try:
            tool = perceive_tool(points, normals, viewpoint, {}, f"true_{name}", name)
        except NotATool:
            continue
        # twice the seen depth, uncapped, as when the placements were first drawn: a seed
        # keeps drawing the same placements
        thickness = seen_thickness(tool.points, tool.T_world_plane)
        anywhere: dict[str, BoolArray] = {
            motion: np.ones(tool.tool2d.n_push, dtype=bool) for motion in MOTIONS
        }
        tool = dataclasses.replace(tool, functional=anywhere, thickness=thickness)
        tools.append(holdable_grasps(tool, gripper_force))
    return tools


class ToolReach:
    """Whether one of the rack's true tools (:func:`true_rack_tools`) has a plan for a
    scene: the augmentation over them at ``nsim`` simulations, the scene's own seed, among
    the table, the rack's boxes, the pegs the tools hang on and the scene's obstacles (a
    grasp the pegs block cannot take the tool off the rack, for the robot either; without
    ``pegs`` they are left out, the more lenient check of earlier versions)."""

    def __init__(
        self,
        robot_config: RobotConfig,
        layout: WorldLayout,
        rack: Sequence[str],
        nsim: int = 800,
        pegs: bool = True,
    ) -> None:
        boxes = plan_rack([make_object(name) for name in rack], layout).pegs(layout) if pegs else ()
        self.robot = ToolUseRobot(robot_config, layout, fixtures=peg_primitives(boxes))
        self.tools = true_rack_tools(rack, layout, robot_config.gripper.force)
        self.nsim = nsim

    def __call__(self, scene: Scene) -> bool:
        task = scene.planar_task()
        among = self.robot.with_obstacles(task.obstacles)
        seed = scene.seed or 0
        choice = choose_tool(task, self.tools, among, scene.motion, nsim=self.nsim, seed=seed)
        return choice.best is not None
