"""The full-robot augmentation through the service on the in-process bus (olivia, real
Pinocchio/Coal searches): the answers equal the library's, one instance or two, and bad
input is refused with the reason while the instance keeps serving."""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np
import pytest
from robot_helpers import NSIM, PEG, TASK, TOOLS, same_choice, same_search

from toolcog.errors import ToolcogError
from toolcog.kinematics.poses import SE3
from toolcog.kinematics.robot_config import load_robot_config
from toolcog.layout import WorldLayout
from toolcog.messages import Keys, decode, encode
from toolcog.messages.common import ErrorReport
from toolcog.messages.tooluse import HandRequest, RobotPlan, RobotSolveRequest
from toolcog.messages.tree import to_tree
from toolcog.planar.task import Circle, PlanarTask
from toolcog.tooluse.hand_check import plan_by_hand
from toolcog.tooluse.rack_bodies import RackBody
from toolcog.tooluse.replan import replan_held
from toolcog.tooluse.robot_problem import FAIL_NEIGHBOUR
from toolcog.tooluse.robot_solve import ToolChoice, choose_tool
from toolcog.tooluse.tooluse_robot import ToolUseRobot
from toolcog_services.augmentation.robot_client import ServicePlanner
from toolcog_services.augmentation.service import AugmentationService
from toolcog_services.local_bus import LocalBus

KEYS = Keys("robot")


@pytest.fixture(scope="module")
def robot() -> ToolUseRobot:
    return ToolUseRobot(load_robot_config("olivia"), WorldLayout(), fixtures=[PEG])


@pytest.fixture(scope="module")
def direct(robot: ToolUseRobot) -> ToolChoice:
    """The library's choice in this process, as LocalPlanner asks it."""
    return choose_tool(TASK, TOOLS, robot.with_obstacles(TASK.obstacles), "push", nsim=NSIM)


class Stack:
    """Augmentation instances on one LocalBus, and what they publish."""

    def __init__(self, *names: str) -> None:
        self.bus = LocalBus()
        self.services = [
            AugmentationService(self.bus, KEYS, n, part_timeout_s=120, log=lambda _: None)
            for n in names
        ]
        for service in self.services:
            service.start()
        self.planner = ServicePlanner(self.bus, KEYS, "olivia", [PEG], timeout_s=300)

    def published(self, key: str, cls: type[Any]) -> list[Any]:
        return [decode(p, cls) for k, p in self.bus.published if k == key]

    def stop(self) -> None:
        for service in self.services:
            service.stop()


@pytest.fixture(scope="module")
def one() -> Any:
    stack = Stack("solo")
    yield stack
    stack.stop()


def test_choice_through_the_service_is_the_librarys(one: Stack, direct: ToolChoice) -> None:
    choice = one.planner.choose(TASK, TOOLS, "push", NSIM, 0)
    assert same_choice(choice, direct)
    assert choice.best is not None and choice.best.plan is not None
    reply = one.planner.last_choice
    assert reply is not None and reply.solved_by == ["solo", "solo"]
    [plan] = [p for p in one.published(KEYS.augmentation_plan, RobotPlan) if p.kind == "choice"]
    assert plan.feasible and plan.tool == choice.best.tool and plan.plan is not None
    # the robot was built once for this world, and is kept for the next task
    assert one.services[0].robot.cache.builds == 1
    again = one.planner.choose(TASK, TOOLS[:1], "push", NSIM, 0)
    assert same_search(again.results[0], direct.results[0])
    assert one.services[0].robot.cache.builds == 1


def test_the_rack_bodies_reach_the_search(one: Stack, robot: ToolUseRobot) -> None:
    # Every seen rack object travels with the request: a slab 3 cm above the hung L (rack0)
    # leaves its pick no room to lift, as in the library's search with the same bodies.
    xs, ys = np.meshgrid(np.arange(-0.1, 0.4, 0.005), np.arange(-1.03, -1.0, 0.005))
    slab = np.column_stack([xs.ravel(), ys.ravel(), np.full(xs.size, 1.23)])
    rack = [RackBody(t.label, t.points) for t in TOOLS] + [RackBody("rack2", slab)]
    choice = one.planner.choose(TASK, TOOLS[:1], "push", NSIM, 0, rack)
    among = robot.with_obstacles(TASK.obstacles)
    assert same_choice(choice, choose_tool(TASK, TOOLS[:1], among, "push", nsim=NSIM, rack=rack))
    assert choice.best is None and FAIL_NEIGHBOUR in choice.reason


def test_two_instances_give_the_choice_one_gives(direct: ToolChoice) -> None:
    stack = Stack("a", "b")
    try:
        choice = stack.planner.choose(TASK, TOOLS, "push", NSIM, 0)
        reply = stack.planner.last_choice
    finally:
        stack.stop()
    assert reply is not None and sorted(reply.solved_by) == ["a", "b"]  # one tool each
    assert same_choice(choice, direct)


def test_hand_and_replan_are_the_librarys(
    one: Stack, robot: ToolUseRobot, direct: ToolChoice
) -> None:
    hand = one.planner.by_hand(TASK, "push")
    local = plan_by_hand(TASK, robot.config, "push", robot.layout)
    assert (hand.feasible, hand.reason, hand.frame) == (local.feasible, local.reason, local.frame)
    assert direct.best is not None and direct.best.plan is not None
    plan = direct.best.plan
    tool = next(t for t in TOOLS if t.label == plan.tool)
    moved = PlanarTask("now", Circle(np.array([0.9, 0.1]), 0.04), TASK.target)
    slipped = plan.T_tcp_plane @ SE3.from_translation([0.004, 0.0, 0.0])
    args = (moved, tool)
    held = (plan.grasp, plan.orientation, slipped, plan.q_grasp)
    via = one.planner.replan(*args, "push", *held, NSIM, 1)
    here = replan_held(*args, robot.with_obstacles(()), "push", *held, nsim=NSIM, seed=1)
    assert same_search(via, here) and via.plan is not None
    kinds = [p.kind for p in one.published(KEYS.augmentation_plan, RobotPlan)]
    assert "hand" in kinds and "replan" in kinds


def _solve_request(**change: Any) -> bytes:
    fields: dict[str, Any] = {
        "task": to_tree(TASK),
        "tools": [to_tree(TOOLS[0])],
        "motion": "push",
        "nsim": 5,
    }
    return encode(RobotSolveRequest(**{**fields, **change}))


def _bad_tool_tree(**change: Any) -> dict[str, Any]:
    return to_tree(dataclasses.replace(TOOLS[0], **change))


@pytest.mark.parametrize(
    ("payload", "why"),
    [
        (b"not a message", "does not start with"),
        (_solve_request(robot="no_such_robot"), "no_such_robot"),
        (_solve_request(tools=[{"label": "x", "points": 3}]), "tools[0]"),
        (
            _solve_request(tools=[_bad_tool_tree(functional={"push": np.ones(3, dtype=bool)})]),
            "functional",
        ),
        (_solve_request(tools=[_bad_tool_tree(points=np.zeros((4, 2)))]), "points"),
        (_solve_request(task={**to_tree(TASK), "target": [1.0]}), "task.target"),
        (
            _solve_request(rack=[{"label": "rack5", "points": to_tree(np.full((20, 3), np.nan))}]),
            "rack[0]",
        ),
    ],
)
def test_bad_input_is_refused_and_the_instance_serves_on(
    one: Stack, payload: bytes, why: str
) -> None:
    [reply] = one.bus.query(KEYS.augmentation_robot_solve, payload, timeout_s=60)
    assert not reply.ok
    report = decode(reply.payload, ErrorReport)
    assert why in report.reason and report.key == KEYS.augmentation_robot_solve
    published = one.published(KEYS.error("augmentation"), ErrorReport)
    assert published[-1].reason == report.reason
    # the same instance answers the next (good) request
    good = HandRequest(task=to_tree(TASK), motion="push")
    [after] = one.bus.query(KEYS.augmentation_robot_hand, encode(good), timeout_s=60)
    assert after.ok


def test_a_replan_with_a_grasp_the_tool_lacks_is_refused(one: Stack) -> None:
    tool = TOOLS[0]
    with pytest.raises(ToolcogError, match="not a grasp candidate"):
        one.planner.replan(
            TASK, tool, "push", tool.tool2d.n_grasp, 0, SE3.identity(), np.zeros(9), NSIM, 0
        )


def test_no_instance_is_a_one_line_error() -> None:
    planner = ServicePlanner(LocalBus(), KEYS, "olivia", [], timeout_s=0.5)
    with pytest.raises(ToolcogError, match="no augmentation instance serves"):
        planner.by_hand(TASK, "push")


@pytest.mark.parametrize(
    "key",
    [
        KEYS.augmentation_robot_solve,
        KEYS.augmentation_robot_part("solo"),
        KEYS.augmentation_robot_hand,
        KEYS.augmentation_robot_replan,
    ],
)
def test_a_malformed_message_on_every_robot_key_is_refused(one: Stack, key: str) -> None:
    for payload in (b"\x00junk", encode(HandRequest(task={"name": "t"}, motion="push"))):
        [reply] = one.bus.query(key, payload, timeout_s=60)
        assert not reply.ok and decode(reply.payload, ErrorReport).key == key
    health = one.services[0].health()
    assert key in health.answers and health.rejected >= 2


def test_a_replan_with_joints_of_another_robot_is_refused(one: Stack, direct: ToolChoice) -> None:
    assert direct.best is not None and direct.best.plan is not None
    plan = direct.best.plan
    tool = next(t for t in TOOLS if t.label == plan.tool)
    with pytest.raises(ToolcogError, match="q_grasp: expected shape"):
        one.planner.replan(
            TASK, tool, "push", plan.grasp, 0, plan.T_tcp_plane, np.zeros(3), NSIM, 0
        )


def test_a_planar_only_instance_is_passed_over(
    monkeypatch: pytest.MonkeyPatch, direct: ToolChoice
) -> None:
    """An instance without the robot's extras serves the planar keys only; a split robot
    solve finds no part key there and searches every tool itself."""
    import toolcog_services.augmentation.service as service_module

    stack = Stack("full")
    monkeypatch.setattr(service_module, "missing_library", lambda: "needs trimesh")
    planar_only = AugmentationService(stack.bus, KEYS, "core", log=lambda _: None)
    monkeypatch.undo()
    assert planar_only.robot is None
    assert KEYS.augmentation_robot_solve not in planar_only.health().answers
    planar_only.start()
    try:
        assert stack.services[0].live_instances() == ["full", "core"]
        choice = stack.planner.choose(TASK, TOOLS, "push", NSIM, 0)
        reply = stack.planner.last_choice
    finally:
        planar_only.stop()
        stack.stop()
    assert reply is not None and reply.solved_by == ["full", "full"]
    assert same_choice(choice, direct)


def test_the_kept_robots_and_tools_are_bounded() -> None:
    from toolcog.tooluse.robot_problem import RobotToolProblem
    from toolcog_services.augmentation.robot_solver import RobotCache, world_of

    cache = RobotCache(tools=1)
    world = world_of("olivia", None, [])
    first = cache.tool(to_tree(TOOLS[0]))
    assert cache.tool(to_tree(TOOLS[0])) is first  # the same content, the same object
    robot = cache.among(world, TASK)
    RobotToolProblem(TASK, first, robot, "push")  # the robot keeps the tool's pieces
    assert [entry[0] for entry in robot.tool_cache.values()] == [first]
    cache.tool(to_tree(TOOLS[1]))  # the first tool is no longer kept ...
    assert cache.among(world, TASK) is robot and cache.builds == 1
    assert robot.tool_cache == {}  # ... nor its pieces
