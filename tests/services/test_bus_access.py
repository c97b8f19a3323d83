"""Who may do what on the bus, and a large request beside a normal one, across processes.

One stack (a real router with access control, a real service process, on 127.0.0.1) for
the module. Each refusal is shown beside a control: the same act by a session with the
stack's own credentials, whose effect the test waits to see, so that the absence of the
refused act's effect is not just a matter of time.
"""

from __future__ import annotations

import os
import signal
import threading
import time
from collections.abc import Callable, Iterator
from typing import Any

import pytest
from service_helpers import (
    NSIM,
    TASKS,
    TOOLS,
    Recorder,
    Stack,
    comparable,
    load,
    reference,
    request,
    toolcog,
)

from toolcog.errors import ConfigError, ToolcogError
from toolcog.messages import Keys, decode, encode
from toolcog.messages.augmentation import MAX_NSIM, Plan, SolveRequest, ToolSpec
from toolcog.messages.common import Health
from toolcog_services.access import Credentials
from toolcog_services.augmentation.client import request_plan
from toolcog_services.bus import Query
from toolcog_services.zenoh_bus import ZenohBus

pytestmark = pytest.mark.slow
KEYS = Keys("default")
BUDGET_S = 20.0  # the request budget of this module's stack [s]: longer than a normal plan


@pytest.fixture(scope="module")
def stack(module_stack_factory: Any) -> Stack:
    stack = module_stack_factory(
        env={"TOOLCOG_REQUEST_BUDGET": str(BUDGET_S)}, users={"viewer": "reader"}
    )
    done = stack.up()
    assert done.returncode == 0, done.stderr + done.stdout
    return stack


@pytest.fixture
def sessions(stack: Stack) -> Iterator[Callable[[str], ZenohBus]]:
    """Opens sessions logged in as a user; all closed after the test."""
    opened: list[ZenohBus] = []

    def open_as(user: str) -> ZenohBus:
        opened.append(stack.connect(user))
        return opened[-1]

    yield open_as
    for bus in opened:
        bus.close()


def wait_until(predicate: Callable[[], bool], what: str, timeout: float = 20.0) -> None:
    deadline = time.monotonic() + timeout
    while not predicate():
        assert time.monotonic() < deadline, f"{what} did not happen in {timeout} s"
        time.sleep(0.05)


def health_pids(bus: ZenohBus) -> list[int]:
    replies = bus.query(KEYS.augmentation_health, b"", timeout_s=3, all_answers=True)
    return sorted(decode(r.payload, Health).pid for r in replies if r.ok)


def test_without_the_stack_credentials_no_session_opens(stack: Stack) -> None:
    password = stack.credentials("client").password
    for credentials in (None, Credentials("client", "wrong"), Credentials("intruder", password)):
        with pytest.raises(ConfigError, match="refused the login"):
            ZenohBus.connect([stack.endpoint], credentials)


def test_a_client_can_neither_answer_nor_publish_nor_declare_a_token(
    stack: Stack, sessions: Callable[[str], ZenohBus]
) -> None:
    client, forger, control = sessions("client"), sessions("client"), sessions("service")
    service_pid = stack.service_pids()[0]
    plans = Recorder(client, KEYS.augmentation_plan, stack)
    genuine = request_plan(client, KEYS, request(0, [0]), timeout_s=60)
    forged = encode(genuine.model_copy(update={"request_id": "forged", "coordinator": "forger"}))
    genuine_pids = health_pids(client)
    assert genuine_pids == [service_pid]

    template = health_of(client)

    def answer_health(pid: int) -> Callable[[Query], None]:
        reply = encode(template.model_copy(update={"pid": pid}))
        return lambda query: query.reply(reply)

    # the forger and the control both answer health, answer solve, declare tokens, publish
    forger.answer(KEYS.augmentation_health, answer_health(-1))
    control.answer(KEYS.augmentation_health, answer_health(-2))
    forger.answer(KEYS.augmentation_solve, lambda q: q.reply(forged), complete=True)
    forger.declare_alive(KEYS.alive("augmentation", "forged"))
    control.declare_alive(KEYS.alive("augmentation", "control"))
    wait_until(lambda: -2 in health_pids(client), "the control's health answer")
    assert -1 not in health_pids(client)
    wait_until(
        lambda: KEYS.alive("augmentation", "control") in client.alive(KEYS.alive_pattern()),
        "the control's token",
    )
    assert KEYS.alive("augmentation", "forged") not in client.alive(KEYS.alive_pattern())

    marker = b"control"

    def control_seen() -> bool:
        forger.publish(KEYS.augmentation_plan, forged)
        control.publish(KEYS.augmentation_plan, marker)
        return marker in plans.samples

    wait_until(control_seen, "the control's plan")
    assert forged not in plans.samples  # the forger's put: every one refused

    # every solve goes to the real service, though the forger answers the key too
    for _ in range(3):
        plan = request_plan(client, KEYS, request(1, [1]), timeout_s=60)
        assert plan.coordinator == "augmentation"  # the forged plan names "forger"
    done = toolcog(
        "plan", "--run-dir", str(stack.run_dir), "--task", str(TASKS[2]),
        "--tool", str(TOOLS[0]), "--nsim", str(NSIM), "--seed", "1", "--json",
    )  # fmt: skip
    assert done.returncode == 0, done.stderr
    assert "best_tool" in done.stdout


def health_of(bus: ZenohBus) -> Health:
    return decode(bus.query(KEYS.augmentation_health, b"", timeout_s=10)[0].payload, Health)


def test_a_reader_sees_plans_but_cannot_ask(
    stack: Stack, sessions: Callable[[str], ZenohBus]
) -> None:
    viewer, client = sessions("viewer"), sessions("client")
    plans = Recorder(viewer, KEYS.augmentation_plan, stack)
    plan = request_plan(client, KEYS, request(0, [2]), timeout_s=60)
    assert plan in [decode(p, Plan) for p in plans.wait(1)]
    assert KEYS.alive("augmentation", "augmentation") in viewer.alive(KEYS.alive_pattern())
    replies = viewer.query(KEYS.augmentation_solve, encode(request(0, [2])), timeout_s=2)
    assert not [r for r in replies if r.ok]
    with pytest.raises(ToolcogError, match=r"no augmentation instance answered|no answer"):
        request_plan(viewer, KEYS, request(0, [2]), timeout_s=2)


def test_a_token_of_the_services_own_name_does_not_lock_its_restarts_out(
    stack: Stack, sessions: Callable[[str], ZenohBus]
) -> None:
    """A forger with the client's credentials may not declare the token; a stale twin with
    the stack's own may, and still the supervisor's restart serves (it decides by its own
    record of what it started, not by the bus)."""
    client, twin = sessions("client"), sessions("service")
    name = KEYS.alive("augmentation", "augmentation")
    sessions("client").declare_alive(name)
    twin.declare_alive(name)
    old = stack.service_pids()[0]
    restarts = stack.state()["services"][0]["restarts"]
    os.kill(old, signal.SIGKILL)
    stack.wait_for(
        lambda s: (
            s["services"][0]["pid"] not in (None, old)
            and s["services"][0]["restarts"] == restarts + 1
        )
    )
    new = stack.service_pids()[0]
    wait_until(lambda: health_pids(client) == [new], "the restarted instance's health")
    plan = request_plan(client, KEYS, request(2, [2]), timeout_s=60)
    assert [comparable(r.result) for r in plan.results] == reference(request(2, [2]))
    assert stack.state()["services"][0]["starts"] == restarts + 2  # no exit after the restart


def test_a_normal_plan_waits_for_a_maximal_request_at_most_its_budget(stack: Stack) -> None:
    """The issue's case, at the bounds: 16 tools at nsim 200000 sent first; ``toolcog plan``
    sent after it gets its answer well within its timeout. The maximal request holds the
    worker at most for the stack's budget (refused then); since MCTS stops on a closed tree
    it now finishes within it (about 3 s here), and the normal plan is answered right after
    it (0.9 s alone, 2 s behind it): it waits, but not beyond the budget. The refusal itself
    is tested in test_augmentation_logic."""
    tools = [ToolSpec(name=f"t{i}", data=load(TOOLS[i % 3])) for i in range(16)]
    maximal = SolveRequest(task=load(TASKS[1]), tools=tools, nsim=MAX_NSIM, seed=1)
    outcome: dict[str, Any] = {}

    def ask_maximal() -> None:
        bus = stack.connect("client")
        try:
            request_plan(bus, KEYS, maximal, timeout_s=120)
            outcome["error"] = None
        except ToolcogError as error:
            outcome["error"] = str(error)
        finally:
            outcome["at"] = time.monotonic()
            bus.close()

    sent = time.monotonic()
    thread = threading.Thread(target=ask_maximal)
    thread.start()
    time.sleep(1.0)  # the maximal request is being solved
    start = time.monotonic()
    done = toolcog(
        "plan", "--run-dir", str(stack.run_dir), "--task", str(TASKS[0]),
        "--tool", str(TOOLS[0]), "--tool", str(TOOLS[1]), "--timeout", "30",
    )  # fmt: skip
    latency = time.monotonic() - start
    thread.join(timeout=120)
    print(f"normal plan (sent 1 s after the maximal request) answered in {latency:.2f} s; "
          f"maximal request ended after {outcome['at'] - sent:.2f} s: "
          f"{outcome['error'] or 'answered'}")  # fmt: skip
    assert done.returncode == 0, done.stderr
    # the normal plan waited for the maximal one at most for its budget
    assert "best tool" in done.stdout and latency < BUDGET_S + 10
    assert outcome["error"] is None or "request over budget" in outcome["error"]
    assert outcome["at"] - sent < 2 * BUDGET_S + latency
