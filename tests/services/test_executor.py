"""The executor service on the in-process bus with the real sim service: a bare-hand plan
done through it moves the object to the target; progress and the outcome are published;
an action for another scene, a bad action and a busy executor are refused or fail with
their reason; a sim that stops answering mid-action ends the action with the reason,
never a hang."""

from __future__ import annotations

import time

import numpy as np
import pytest
from robot_helpers import TOOLS

from toolcog.kinematics.robot_config import load_robot_config
from toolcog.layout import WorldLayout
from toolcog.messages import Keys, decode, encode
from toolcog.messages.common import ErrorReport
from toolcog.messages.executor import (
    ExecutorAction,
    ExecutorOutcome,
    ExecutorStatus,
    by_hand_action,
    outcome_of,
)
from toolcog.messages.robot_io import PoseReading
from toolcog.messages.sim import LoadScene, SceneInfo, Truth
from toolcog.messages.tree import to_tree
from toolcog.planar.task import Circle, PlanarTask
from toolcog.tooluse.hand_check import HandPlan, plan_by_hand
from toolcog.tooluse.scene import OBJECT_RADIUS, default_motion
from toolcog_services.executor.service import ExecutorService, ExecutorTimeouts
from toolcog_services.local_bus import LocalBus
from toolcog_services.node import ServiceNode
from toolcog_services.sim.service import SimRates, SimService

pytestmark = pytest.mark.slow

KEYS = Keys("unit")
#: Table S2, trial 2: within the bare hand's reach.
SCENE = {"name": "s2_trial2", "object": [0.75, -0.47], "target": [0.90, -0.33], "rack": ["mug"]}


class Stack:
    """The sim and executor services on one local bus, a scene loaded."""

    def __init__(self) -> None:
        self.bus = LocalBus()
        self.sim_node = ServiceNode(self.bus, KEYS, "sim", "s", log=lambda _t: None)
        still = SimRates(step_hz=0.0, joint_hz=0.0, camera_hz=0.0)
        self.sim = SimService(self.sim_node, still, camera_size=(64, 48))
        self.sim.declare()
        self.sim_node.start()
        node = ServiceNode(self.bus, KEYS, "executor", "e", log=lambda _t: None)
        self.executor = ExecutorService(node, ExecutorTimeouts(query_s=30.0))
        self.executor.declare()
        node.start()
        (reply,) = self.bus.query(KEYS.sim_scene, encode(LoadScene(scene=SCENE)), timeout_s=120)
        self.info = decode(reply.payload, SceneInfo)

    def do(self, action: ExecutorAction) -> ExecutorOutcome:
        (reply,) = self.bus.query(KEYS.executor_do, encode(action), timeout_s=300)
        assert reply.ok, decode(reply.payload, ErrorReport).reason
        return decode(reply.payload, ExecutorOutcome)

    def statuses(self, request_id: str) -> list[ExecutorStatus]:
        found = [
            decode(p, ExecutorStatus) for k, p in self.bus.published if k == KEYS.executor_status
        ]
        return [s for s in found if s.request_id == request_id]

    def distance(self) -> float:
        (reply,) = self.bus.query(KEYS.sim_truth, b"", timeout_s=10)
        return decode(reply.payload, Truth).object_to_target_m


@pytest.fixture(scope="module")
def stack() -> Stack:
    return Stack()


def hand_plan() -> HandPlan:
    task = PlanarTask(
        "s2_trial2", Circle(np.array(SCENE["object"]), OBJECT_RADIUS), np.array(SCENE["target"])
    )
    plan = plan_by_hand(task, load_robot_config("olivia"), default_motion(task), WorldLayout())
    assert plan.feasible, plan.reason
    return plan


@pytest.fixture(scope="module")
def plan() -> HandPlan:
    return hand_plan()


def test_an_action_for_another_scene_is_not_done(stack: Stack, plan: HandPlan) -> None:
    before = stack.distance()
    done = stack.do(by_hand_action(plan, (), scene_id="another-scene"))
    outcome = outcome_of(done)
    assert not outcome.ok and f"has scene {stack.info.scene_id} loaded" in outcome.reason
    assert stack.distance() == before  # nothing moved


def test_the_hand_rises(stack: Stack) -> None:
    def hand_z() -> float:
        (reply,) = stack.bus.query(KEYS.sim_robot("tcp_pose"), b"", timeout_s=10)
        return float(decode(reply.payload, PoseReading).T[2, 3])

    before = hand_z()
    assert outcome_of(stack.do(ExecutorAction(kind="rise", height_m=0.1))).ok
    assert hand_z() - before == pytest.approx(0.1, abs=0.005)


def test_with_nothing_in_the_hand_nothing_is_put_back(stack: Stack) -> None:
    tool = to_tree(TOOLS[0])
    action = ExecutorAction(kind="put_back", tool=tool, object_xy=(0.9, 0.1))
    outcome = outcome_of(stack.do(action))
    assert not outcome.ok and "no tool in the hand" in outcome.reason


def test_the_bare_hand_pushes_the_object_to_the_target(stack: Stack, plan: HandPlan) -> None:
    assert stack.distance() > 0.15
    action = by_hand_action(plan, (), scene_id=stack.info.scene_id, seed=0)
    done = stack.do(action)
    outcome = outcome_of(done)
    assert outcome.ok, outcome.reason
    assert done.scene_id == stack.info.scene_id and done.robot_queries > 5
    assert 0 < done.robot_s < done.wall_s
    assert stack.distance() < 0.02  # the pipeline's success radius
    phases = [s.phase for s in stack.statuses(action.request_id)]
    assert phases[0] == "started" and phases[-1] == "outcome" and "progress" in phases
    assert stack.statuses(action.request_id)[-1].ok is True


def test_a_bad_action_is_refused_with_its_reason(stack: Stack) -> None:
    cases = [
        (b"\x00garbage", "does not start with"),
        (
            encode(ExecutorAction.model_construct(kind="push", request_id="r")),
            "a push action needs",
        ),
        (encode(ExecutorAction(kind="by_hand", hand_plan={"feasible": True})), "HandPlan needs"),
        (encode(ExecutorAction.model_construct(kind="rise", height_m=5.0)), "height_m"),
        (
            encode(ExecutorAction.model_construct(kind="put_back", request_id="r")),
            "a put_back action needs tool, object_xy",
        ),
    ]
    for payload, says in cases:
        (reply,) = stack.bus.query(KEYS.executor_do, payload, timeout_s=10)
        assert not reply.ok and says in decode(reply.payload, ErrorReport).reason
    errors = [decode(p, ErrorReport) for k, p in stack.bus.published if k == KEYS.error("executor")]
    assert len(errors) >= len(cases)


def test_one_action_at_a_time(stack: Stack, plan: HandPlan) -> None:
    with stack.executor._busy:  # as while an action runs
        (reply,) = stack.bus.query(KEYS.executor_do, encode(by_hand_action(plan, ())), timeout_s=10)
    assert not reply.ok
    assert "doing another action" in decode(reply.payload, ErrorReport).reason


def test_a_sim_that_stops_answering_mid_action_ends_it_with_the_reason(
    stack: Stack, plan: HandPlan
) -> None:
    def stop_the_sim(_key: str, payload: bytes) -> None:
        if decode(payload, ExecutorStatus).phase == "progress":
            stack.sim_node.stop()

    watch = stack.bus.subscribe(KEYS.executor_status, stop_the_sim)
    started = time.perf_counter()
    try:
        outcome = outcome_of(stack.do(by_hand_action(plan, ())))
    finally:
        watch.close()
    assert not outcome.ok and outcome.stage == "execution"
    assert outcome.reason.startswith("sim: robot/") and "no service serves" in outcome.reason
    assert time.perf_counter() - started < 60.0
