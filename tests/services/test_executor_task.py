"""The whole Sec. 4.6 task with the executor service doing every action: Table S3 trial 1
(the object out of the hand's reach, an obstacle) seen by the cameras of the sim service's
world, thought in this process, and done by the executor over the in-process bus — the
tool taken from the rack, pushes with it — succeeds as it does in one process."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pytest

from toolcog.commands.task import motion_templates
from toolcog.kinematics.poses import FloatArray
from toolcog.layout import WorldLayout
from toolcog.messages import Keys, decode, encode
from toolcog.messages.common import ErrorReport
from toolcog.messages.executor import (
    ExecutorAction,
    ExecutorOutcome,
    by_hand_action,
    grasp_action,
    outcome_of,
    push_action,
    put_back_action,
)
from toolcog.messages.sim import LoadScene, SceneInfo
from toolcog.perception.rack import SeenObject
from toolcog.planar.task import Circle
from toolcog.sim.tooluse_task import CLEAR_VIEW, SapienTaskWorld
from toolcog.tooluse.hand_check import HandPlan
from toolcog.tooluse.perceive_tools import TablePerception
from toolcog.tooluse.perceived_tool import PerceivedTool
from toolcog.tooluse.pipeline import Outcome, TaskOptions, run_task
from toolcog.tooluse.planner import LocalPlanner
from toolcog.tooluse.robot_solve import ToolPlan, ToolPush
from toolcog.tooluse.scene import load_scene
from toolcog.tooluse.tooluse_robot import ToolUseRobot
from toolcog_services.executor.service import ExecutorService
from toolcog_services.local_bus import LocalBus
from toolcog_services.node import ServiceNode
from toolcog_services.sim.service import SimRates, SimService

pytestmark = pytest.mark.slow

KEYS = Keys("unit")
ROOT = Path(__file__).resolve().parents[2]


class ExecutorWorld(SapienTaskWorld):
    """Sees through the sim service's world (its lock held), does through the executor."""

    def __init__(self, sim: SimService, bus: LocalBus, info: SceneInfo, seed: int) -> None:
        assert sim.loaded is not None
        super().__init__(sim.loaded.tw, np.random.default_rng(seed))
        self.sim, self.bus, self.info, self.seed = sim, bus, info, seed
        self.actions_sent: list[str] = []
        self.outcomes: list[Outcome] = []

    def _do(self, action: ExecutorAction) -> Outcome:
        self.actions_sent.append(action.kind)
        (reply,) = self.bus.query(KEYS.executor_do, encode(action), timeout_s=600)
        assert reply.ok, decode(reply.payload, ErrorReport).reason
        self.outcomes.append(outcome_of(decode(reply.payload, ExecutorOutcome)))
        return self.outcomes[-1]

    def _fields(self) -> dict[str, object]:
        return {"scene_id": self.info.scene_id, "seed": self.seed + len(self.actions_sent)}

    def see_table(self) -> TablePerception:
        with self.sim.lock:
            return super().see_table()

    def see_object(self) -> FloatArray:
        try:
            with self.sim.lock:
                return super().see_object()
        except Exception:
            if not self._do(ExecutorAction(kind="rise", height_m=CLEAR_VIEW, **self._fields())).ok:
                raise
            with self.sim.lock:
                return super().see_object()

    def see_rack(self) -> Sequence[SeenObject]:
        with self.sim.lock:
            return super().see_rack()

    def snapshot(self, label: str) -> None:
        pass

    def do_by_hand(self, plan: HandPlan, obstacles: Sequence[Circle]) -> Outcome:
        return self._do(by_hand_action(plan, obstacles, **self._fields()))

    def grasp(self, tool: PerceivedTool, plan: ToolPlan) -> Outcome:
        return self._do(grasp_action(tool, plan, list(self._seen.values()), **self._fields()))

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


def test_the_task_with_a_tool_done_by_the_executor() -> None:
    scene = load_scene(ROOT / "config/scenes/s3_trial1.yaml", layout=WorldLayout())
    bus = LocalBus()
    sim_node = ServiceNode(bus, KEYS, "sim", "s", log=lambda _t: None)
    sim = SimService(sim_node, SimRates(step_hz=0.0, joint_hz=0.0, camera_hz=0.0))
    sim.declare()
    sim_node.start()
    node = ServiceNode(bus, KEYS, "executor", "e", log=lambda _t: None)
    ExecutorService(node).declare()
    node.start()
    mapping = {"object": scene.object_xy.tolist(), "target": scene.target_xy.tolist()}
    mapping |= {"obstacles": scene.obstacles_xy.tolist(), "rack": list(scene.rack)}
    (reply,) = bus.query(KEYS.sim_scene, encode(LoadScene(scene=mapping, seed=11)), timeout_s=300)
    world = ExecutorWorld(sim, bus, decode(reply.payload, SceneInfo), seed=11)
    robot = ToolUseRobot(world.world.robot_config, world.layout, fixtures=world.fixtures())
    planner = LocalPlanner(robot, motion_templates("example"))
    report = run_task(scene, world, planner, TaskOptions(nsim=800, seed=11))
    assert report.tool == "l_tool" and report.hand_feasible is False
    # every action the executor did went through: the grasp, then the pushes with the tool
    assert world.actions_sent[0] == "grasp" and "push" in world.actions_sent
    assert all(o.ok for o in world.outcomes), [o.reason for o in world.outcomes]
    assert report.failure_stage not in ("grasp", "execution"), report.reason
    # the pushes moved the object (on the plan's route; whether a re-plan after one finds a
    # route from where it ended depends on where exactly: the executor draws its own IK
    # restarts, so the run differs from one process's)
    moved = world.world.object_pose("object").translation[:2] - scene.object_xy
    assert np.linalg.norm(moved) > 0.1
    assert max(o.slip_mm for o in world.outcomes) < 20.0
