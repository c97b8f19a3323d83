"""What the Sec. 4.6 pipeline thinks with: which rack objects are tools, the bare hand's
plan, the tool choice and the re-plan with a held tool.

:class:`TaskPlanner` is the pipeline's contract; :class:`LocalPlanner` answers it in this
process with the library, and the service stack answers it through the perception and
augmentation services (``toolcog_services.coordinator``). World frame of Tables S2-S4 [m].
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping, Sequence
from typing import Protocol

from toolcog.kinematics.poses import SE3, FloatArray
from toolcog.perception.rack import SeenObject
from toolcog.perception.template import SurfaceTemplate
from toolcog.planar.task import PlanarTask
from toolcog.tooluse.grasp_balance import holdable_grasps
from toolcog.tooluse.hand_check import HandPlan, plan_by_hand
from toolcog.tooluse.perceive_tools import RackPerception, perceive_rack
from toolcog.tooluse.perceived_tool import Motion, PerceivedTool
from toolcog.tooluse.rack_bodies import RackBody
from toolcog.tooluse.replan import replan_held
from toolcog.tooluse.robot_solve import ToolAugmentation, ToolChoice, choose_tool
from toolcog.tooluse.tooluse_robot import ToolUseRobot


class TaskPlanner(Protocol):
    """The pipeline's thinking; every task's obstacles are in ``task.obstacles``."""

    def rack_tools(self, seen: Sequence[SeenObject]) -> RackPerception:
        """The tools among the seen rack objects, with the candidates the hand can hold."""
        ...

    def by_hand(self, task: PlanarTask, motion: Motion) -> HandPlan:
        """The bare hand's plan of ``task`` (infeasible with a reason when it cannot)."""
        ...

    def choose(
        self,
        task: PlanarTask,
        tools: Sequence[PerceivedTool],
        motion: Motion,
        nsim: int,
        seed: int,
        rack: Sequence[RackBody] = (),
    ) -> ToolChoice:
        """Every tool's augmentation for ``task``, and the best by utility; each pick keeps
        clear of the other ``rack`` bodies (every object seen on the rack)."""
        ...

    def replan(
        self,
        task: PlanarTask,
        tool: PerceivedTool,
        motion: Motion,
        grasp: int,
        orientation: int,
        T_tcp_plane: SE3,
        q_grasp: FloatArray,
        nsim: int,
        seed: int,
    ) -> ToolAugmentation:
        """The held ``tool``'s best push points for ``task`` from where things are now."""
        ...


class LocalPlanner:
    """:class:`TaskPlanner` in this process: ``robot`` (its rack fixtures included) and the
    functionality ``templates`` per motion that rack objects are matched against."""

    def __init__(
        self, robot: ToolUseRobot, templates: Mapping[str, Sequence[SurfaceTemplate]]
    ) -> None:
        self.robot, self.templates = robot, templates

    def rack_tools(self, seen: Sequence[SeenObject]) -> RackPerception:
        rack = perceive_rack(seen, self.templates)
        force = self.robot.config.gripper.force
        return dataclasses.replace(rack, tools=tuple(holdable_grasps(t, force) for t in rack.tools))

    def by_hand(self, task: PlanarTask, motion: Motion) -> HandPlan:
        return plan_by_hand(task, self.robot.config, motion, self.robot.layout)

    def choose(
        self,
        task: PlanarTask,
        tools: Sequence[PerceivedTool],
        motion: Motion,
        nsim: int,
        seed: int,
        rack: Sequence[RackBody] = (),
    ) -> ToolChoice:
        among = self.robot.with_obstacles(task.obstacles)
        return choose_tool(task, tools, among, motion, nsim=nsim, seed=seed, rack=rack)

    def replan(
        self,
        task: PlanarTask,
        tool: PerceivedTool,
        motion: Motion,
        grasp: int,
        orientation: int,
        T_tcp_plane: SE3,
        q_grasp: FloatArray,
        nsim: int,
        seed: int,
    ) -> ToolAugmentation:
        among = self.robot.with_obstacles(task.obstacles)
        return replan_held(
            task,
            tool,
            among,
            motion,
            grasp,
            orientation,
            T_tcp_plane,
            q_grasp,
            nsim=nsim,
            seed=seed,
        )
