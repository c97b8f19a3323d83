"""The full-robot augmentation in a real stack (router and two augmentation processes on
loopback, `toolcog up`): a client's tool choice equals the library's, its plan is
published, and a malformed request is refused on the error key by the same process."""

from __future__ import annotations

from typing import Any

import pytest
from robot_helpers import PEG, TASK, TOOLS, library_choice, same_choice
from service_helpers import Recorder, Stack

from toolcog.messages import Keys, decode, peek_type
from toolcog.messages.common import ErrorReport, Health
from toolcog.messages.tooluse import RobotPlan
from toolcog_services.augmentation.robot_client import ServicePlanner

pytestmark = pytest.mark.slow
KEYS = Keys("default")


@pytest.fixture(scope="module")
def stack(module_stack_factory: Any) -> Stack:
    stack = module_stack_factory(instances=2)
    done = stack.up()
    assert done.returncode == 0, done.stderr + done.stdout
    return stack


def pids(bus: Any) -> dict[str, int]:
    replies = bus.query(KEYS.augmentation_health, b"", timeout_s=5, all_answers=True)
    return {h.instance: h.pid for h in (decode(r.payload, Health) for r in replies if r.ok)}


def test_a_client_gets_the_librarys_choice_split_over_two_processes(stack: Stack) -> None:
    client = stack.connect("client")
    try:
        plans = Recorder(client, KEYS.augmentation_plan, stack)
        errors = Recorder(client, KEYS.error("augmentation"), stack)
        before = pids(client)
        assert len(before) == 2
        planner = ServicePlanner(client, KEYS, "olivia", [PEG], timeout_s=300)
        choice = planner.choose(TASK, TOOLS, "push", 30, 0)
        assert planner.last_choice is not None
        assert sorted(planner.last_choice.solved_by) == sorted(before)  # a tool each
        assert same_choice(choice, library_choice())
        [published] = [p for p in plans.wait(1) if peek_type(p)[0] == "RobotPlan"]
        assert decode(published, RobotPlan).tool == choice.best.tool  # type: ignore[union-attr]

        [reply] = client.query(KEYS.augmentation_robot_hand, b"junk", timeout_s=30)
        assert not reply.ok
        [report] = [decode(p, ErrorReport) for p in errors.wait(1)]
        assert report.key == KEYS.augmentation_robot_hand
        assert pids(client) == before  # the same processes serve on
        assert planner.by_hand(TASK, "push").reason
    finally:
        client.close()
