"""The pipeline's world and planner answered by the stack's services.

:class:`ServiceTaskWorld` implements :class:`toolcog.tooluse.pipeline.TaskWorld`: it sees
through ``perception`` (which sees through the sim's camera frames), acts through
``executor`` (which plans with OMPL, times with Ruckig and commands the sim's robot), and
asks the sim's truth only for the report, as the in-process world does.
:class:`StackPlanner` implements :class:`toolcog.tooluse.planner.TaskPlanner`: the rack's
tools come from the same ``perception`` answer as the seen rack objects, the plans from the
``augmentation`` service. World frame of Tables S2-S4 [m].
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from toolcog.kinematics.poses import SE3, FloatArray
from toolcog.messages import Keys
from toolcog.messages.executor import (
    ExecutorAction,
    ExecutorOutcome,
    by_hand_action,
    grasp_action,
    outcome_of,
    push_action,
    put_back_action,
)
from toolcog.messages.sim import SceneInfo, planning_boxes
from toolcog.perception.rack import SeenObject
from toolcog.planar.task import Circle, PlanarTask
from toolcog.tooluse.hand_check import HandPlan
from toolcog.tooluse.perceive_tools import RackPerception, TablePerception
from toolcog.tooluse.perceived_tool import Motion, PerceivedTool
from toolcog.tooluse.pipeline import Outcome
from toolcog.tooluse.rack_bodies import RackBody
from toolcog.tooluse.robot_solve import ToolAugmentation, ToolChoice, ToolPlan, ToolPush
from toolcog.tooluse.task_actions import CLEAR_VIEW
from toolcog_services.ask import ServiceError, ask
from toolcog_services.augmentation.robot_client import ServicePlanner
from toolcog_services.bus import Bus
from toolcog_services.coordinator.frames import StreamKeeper
from toolcog_services.perception import client as perception
from toolcog_services.sim import client as sim

#: The cameras whose pictures the report keeps at key moments (as the in-process world).
SNAPSHOT_CAMERAS = ("table", "rack")
#: How long perception may wait for a frame from after its query [s].
FRAME_WAIT_S = 30.0


class ServiceTaskWorld:
    """The robot's eyes (``perception``) and hands (``executor``) in the sim's scene ``info``."""

    def __init__(
        self, bus: Bus, keys: Keys, info: SceneInfo, streams: StreamKeeper, timeout_s: float
    ) -> None:
        self.bus, self.keys, self.info, self.streams = bus, keys, info, streams
        self.timeout_s = timeout_s
        self.snapshots: dict[str, dict[str, np.ndarray]] = {}
        self.rack: RackPerception | None = None  # the tools of perception's last rack answer
        self.actions: dict[str, int] = {}  # actions asked of the executor, by kind
        self._seen: dict[str, SeenObject] = {}
        self._seed = info.seed

    # --- seeing ---------------------------------------------------------------------------
    def see_table(self) -> TablePerception:
        return perception.see_table(self.bus, self.keys, FRAME_WAIT_S)

    def see_object(self) -> FloatArray:
        """The object's centre (2,) [m]; when the arm hides it, the executor raises the hand
        out of the way and perception looks again (as the in-process world)."""
        try:
            return perception.see_object(self.bus, self.keys, FRAME_WAIT_S)
        except ServiceError:
            rise = ExecutorAction(kind="rise", height_m=CLEAR_VIEW, **self._fields())  # type: ignore[arg-type]
            if not self._do(rise).ok:
                raise
            return perception.see_object(self.bus, self.keys, FRAME_WAIT_S)

    def see_rack(self) -> Sequence[SeenObject]:
        seen, self.rack = perception.see_rack(self.bus, self.keys, FRAME_WAIT_S)
        self._seen = {s.label: s for s in seen}
        return seen

    @property
    def seen_labels(self) -> set[str]:
        """The labels of the rack objects perception last saw."""
        return set(self._seen)

    def snapshot(self, label: str) -> None:
        self.snapshots[label] = self.streams.pictures(SNAPSHOT_CAMERAS)

    # --- truth, for the report only ---------------------------------------------------------
    def truth_name(self, label: str) -> str | None:
        seen = self._seen.get(label)
        if seen is None:
            return None
        points = {label: seen.points.mean(axis=0)}
        return sim.truth(self.bus, self.keys, points, self.timeout_s).names.get(label)

    def object_to_target(self) -> float:
        return float(sim.truth(self.bus, self.keys, timeout_s=self.timeout_s).object_to_target_m)

    # --- doing ------------------------------------------------------------------------------
    def _fields(self) -> dict[str, object]:
        self._seed += 1  # each action its own IK restarts, reproducibly
        return {"scene_id": self.info.scene_id, "seed": self._seed}

    def _do(self, action: ExecutorAction) -> Outcome:
        self.actions[action.kind] = self.actions.get(action.kind, 0) + 1
        try:
            reply = ask(
                self.bus, self.keys.executor_do, action, ExecutorOutcome, timeout_s=self.timeout_s
            )
        except ServiceError as error:
            return Outcome(False, f"executor: {error}", "execution")
        return outcome_of(reply)

    def do_by_hand(self, plan: HandPlan, obstacles: Sequence[Circle]) -> Outcome:
        return self._do(by_hand_action(plan, obstacles, **self._fields()))

    def grasp(self, tool: PerceivedTool, plan: ToolPlan) -> Outcome:
        seen = list(self._seen.values())
        return self._do(grasp_action(tool, plan, seen, **self._fields()))

    def push_with_tool(
        self,
        tool: PerceivedTool,
        plan: ToolPlan,
        push: ToolPush,
        object_xy: FloatArray,
        obstacles: Sequence[Circle],
    ) -> Outcome:
        return self._do(push_action(tool, plan, push, object_xy, obstacles, **self._fields()))

    def put_back(
        self, tool: PerceivedTool, object_xy: FloatArray, obstacles: Sequence[Circle]
    ) -> Outcome:
        return self._do(put_back_action(tool, object_xy, obstacles, **self._fields()))

    def planner(self) -> StackPlanner:
        """The planner of this world's tasks: perception's tools, augmentation's plans."""
        planner = ServicePlanner(
            self.bus, self.keys, self.info.robot, planning_boxes(self.info.fixtures), self.timeout_s
        )
        return StackPlanner(self, planner)


class StackPlanner:
    """:class:`~toolcog.tooluse.planner.TaskPlanner` through the services."""

    def __init__(self, world: ServiceTaskWorld, planner: ServicePlanner) -> None:
        self.world, self.augmentation = world, planner
        self.asked: dict[str, int] = {}  # plans asked of the augmentation service, by kind

    def _count(self, kind: str) -> None:
        self.asked[kind] = self.asked.get(kind, 0) + 1

    def rack_tools(self, seen: Sequence[SeenObject]) -> RackPerception:
        """The tools perception found among ``seen`` (the objects of its last rack answer)."""
        rack, known = self.world.rack, self.world.seen_labels
        if rack is None or {s.label for s in seen} != known:
            raise ServiceError(self.world.keys.perception_rack, "no rack answer for these objects")
        return rack

    def by_hand(self, task: PlanarTask, motion: Motion) -> HandPlan:
        self._count("hand")
        return self.augmentation.by_hand(task, motion)

    def choose(
        self,
        task: PlanarTask,
        tools: Sequence[PerceivedTool],
        motion: Motion,
        nsim: int,
        seed: int,
        rack: Sequence[RackBody] = (),
    ) -> ToolChoice:
        self._count("choice")
        return self.augmentation.choose(task, tools, motion, nsim, seed, rack)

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
        self._count("replan")
        return self.augmentation.replan(
            task, tool, motion, grasp, orientation, T_tcp_plane, q_grasp, nsim, seed
        )
