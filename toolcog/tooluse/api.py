"""Tool use as one library call, for users with their own simulator or robot (no SAPIEN, no
Zenoh): a tool's point cloud, a tabletop task and a robot in, a plan out.

>>> from toolcog.tooluse.api import plan_tool_use
>>> result = plan_tool_use(cloud, object_xy=(0.89, 0.16), target_xy=(0.94, -0.09),
...                        viewpoint=(0.15, -0.3, 1.2), robot="olivia")
>>> result.feasible, result.plan.T_world_tcp_grasp, result.trajectories[0].q.shape

Frames: the cloud is given in any frame ``T_world_cloud`` places in the robot's world frame
(the base at the origin, x towards the table, z up; metres). The tool may hang on a rack or
lie on the table: its 2D tool is the dominant plane of the cloud, on the side facing
``viewpoint`` (where the camera was; the gripper comes from that side).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike

from toolcog.errors import ToolcogError
from toolcog.kinematics.poses import SE3
from toolcog.kinematics.robot_config import RobotConfig, load_robot_config
from toolcog.layout import WorldLayout
from toolcog.limits import check_workspace_point
from toolcog.motion.cartesian_tracking import track_motion
from toolcog.motion.task_trajectory import timed_from_joint_path
from toolcog.motion.trajectory import TimedTrajectory, robot_limits
from toolcog.perception.template import SurfaceTemplate, example_template_sets
from toolcog.planar.task import Circle, PlanarTask, check_task_geometry
from toolcog.tooluse.grasp_balance import holdable_grasps
from toolcog.tooluse.perceive_tools import perceive_tool, with_shared_faces
from toolcog.tooluse.perceived_tool import MOTIONS, Motion, PerceivedTool
from toolcog.tooluse.rack_bodies import RackBody
from toolcog.tooluse.robot_solve import ToolAugmentation, ToolPlan, solve_tool
from toolcog.tooluse.scene import OBJECT_RADIUS, OBSTACLE_RADIUS, default_motion
from toolcog.tooluse.tool_motion import TOUCH_FRAME, held_tool, push_motion
from toolcog.tooluse.tooluse_robot import ToolUseRobot

#: Control period of the returned trajectories [s] (the executor's 250 Hz).
PERIOD = 0.004


@dataclass(frozen=True)
class ToolUse:
    """The answer of :func:`plan_tool_use`.

    Fields:
        feasible: a plan was found; otherwise ``reason`` says why not.
        plan: the grasp (``T_world_tcp_grasp``: the TCP where it takes the tool), the tool's
            plane frame in the hand (``T_tcp_plane``) and, per push, the tool's poses and
            the planning joints at its ends (:class:`~toolcog.tooluse.robot_solve.ToolPlan`).
        functionality_frames: per push, the touching frame on the tool (plane frame): origin
            at the contact point, z the way the object moves.
        functionality_poses: per push, ``T_world_touch`` at its start and end.
        trajectories: per push, the timed joint-space trajectory of the planning joints
            (jerk-limited, from rest to rest, sampled at :data:`PERIOD`) that moves the
            touching frame along the push, the tool held as planned.
        tool: the perceived tool the plan was made for; augmentation: the search's result.
    """

    feasible: bool
    reason: str
    plan: ToolPlan | None = None
    functionality_frames: tuple[SE3, ...] = ()
    functionality_poses: tuple[tuple[SE3, SE3], ...] = ()
    trajectories: tuple[TimedTrajectory, ...] = ()
    tool: PerceivedTool | None = None
    augmentation: ToolAugmentation | None = field(default=None, repr=False)


def plan_tool_use(
    points: ArrayLike,
    object_xy: ArrayLike,
    target_xy: ArrayLike,
    obstacles_xy: ArrayLike = (),
    motion: Motion | None = None,
    robot: str | Path | RobotConfig = "olivia",
    viewpoint: ArrayLike | None = None,
    normals: ArrayLike | None = None,
    T_world_cloud: SE3 | None = None,
    templates: Mapping[str, Sequence[SurfaceTemplate]] | None = None,
    layout: WorldLayout | None = None,
    nsim: int = 800,
    seed: int = 0,
    beside: Sequence[ArrayLike] = (),
) -> ToolUse:
    """Plan the task (push or pull the object from ``object_xy`` to ``target_xy`` round
    ``obstacles_xy``, world [m]) with the tool seen as ``points`` (N, 3).

    ``motion``: "push" or "pull" (default: whichever the geometry asks for). ``robot``: a
    robot configuration name (``olivia``, ``panda``), a robot YAML path, or a loaded one.
    ``viewpoint``: the camera centre (3,), cloud frame (default: 1 m above the cloud).
    ``templates``: functionality templates per motion (default: the synthetic examples;
    learnt ones: ``toolcog learn`` then
    :func:`toolcog.perception.from_acquisition.load_surface_templates`). ``layout``: the
    table and rack (their boxes are obstacles). ``beside``: clouds (N_i, 3) of the other
    objects on the rack, frame as ``points``; the pick keeps clear of them. Infeasible is
    an answer with a reason; bad input raises :class:`~toolcog.errors.ToolcogError`.
    """
    T = T_world_cloud or SE3.identity()
    cloud = T.apply(np.asarray(points, dtype=float).reshape(-1, 3))
    view = (
        cloud.mean(axis=0) + np.array([0.0, 0.0, 1.0])
        if viewpoint is None
        else T.apply(np.asarray(viewpoint, dtype=float).reshape(3))
    )
    world_normals = None if normals is None else T.apply_direction(np.asarray(normals, dtype=float))
    task = _task(object_xy, target_xy, obstacles_xy)
    motion = motion or default_motion(task)
    if motion not in MOTIONS:
        raise ToolcogError(f"unknown motion {motion!r}; choose one of {', '.join(MOTIONS)}")
    config = robot if isinstance(robot, RobotConfig) else load_robot_config(robot)
    tool = perceive_tool(cloud, world_normals, view, templates or _examples(), "tool")
    tool = holdable_grasps(tool, config.gripper.force)
    among = ToolUseRobot(config, layout or WorldLayout()).with_obstacles(task.obstacles)
    rack = [
        RackBody(f"beside{i}", T.apply(np.asarray(c, dtype=float).reshape(-1, 3)))
        for i, c in enumerate(beside)
    ]
    result = solve_tool(task, tool, among, motion, nsim=nsim, seed=seed, rack=rack)
    # as the pipeline: the faces another motion found only where the tool's own cannot
    wider = with_shared_faces(tool, motion) if result.plan is None else None
    if wider is not None:
        tool = wider
        result = solve_tool(task, wider, among, motion, nsim=nsim, seed=seed, rack=rack)
    if result.plan is None:
        return ToolUse(False, result.reason, tool=tool, augmentation=result)
    return _timed(result.plan, tool, among, result)


def _task(object_xy: ArrayLike, target_xy: ArrayLike, obstacles_xy: ArrayLike) -> PlanarTask:
    obstacles = np.asarray(obstacles_xy, dtype=float).reshape(-1, 2)
    task = PlanarTask(
        "task",
        Circle(np.asarray(object_xy, dtype=float).reshape(2), OBJECT_RADIUS),
        np.asarray(target_xy, dtype=float).reshape(2),
        tuple(Circle(o, OBSTACLE_RADIUS) for o in obstacles),
    )
    if not (np.all(np.isfinite(task.object.centre)) and np.all(np.isfinite(task.target))):
        raise ToolcogError("object and target positions must be finite [x, y] [m]")
    # Before any work: the reach of a push grows with how far its points lie.
    check_workspace_point("object_xy", task.object.centre)
    check_workspace_point("target_xy", task.target)
    for i, o in enumerate(task.obstacles):
        check_workspace_point(f"obstacles_xy.{i}", o.centre)
    check_task_geometry(task, "task")
    return task


def _examples() -> dict[str, list[SurfaceTemplate]]:
    sets = example_template_sets()
    return {"push": list(sets["push-forward"]), "pull": list(sets["pull-back"])}


def _timed(
    plan: ToolPlan, tool: PerceivedTool, robot: ToolUseRobot, result: ToolAugmentation
) -> ToolUse:
    """Track each push with the tool held as planned and time it for the executor."""
    config = robot.config
    limits = robot_limits(config)
    frames, poses, trajectories = [], [], []
    for k, push in enumerate(plan.pushes):
        held, _ = held_tool(config.robot, config.tcp, plan.T_tcp_plane, tool, push)
        motion = push_motion(tool, push, push.object_from, robot.layout.table_z)
        if motion is None:
            continue
        path = track_motion(held, TOUCH_FRAME, motion, config.full_from_planning(push.q_start))
        if not path.success:
            return ToolUse(
                False, f"push {k + 1}: the tracked motion has no IK path", plan, tool=tool
            )
        trajectories.append(
            timed_from_joint_path(path, config.planning_q, config.planning_joints, limits, PERIOD)
        )
        frames.append(push.T_plane_touch)
        poses.append((motion.pose_at(0.0), motion.pose_at(motion.duration)))
    return ToolUse(True, "", plan, tuple(frames), tuple(poses), tuple(trajectories), tool, result)
