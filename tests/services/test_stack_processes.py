"""The stack across processes: a real router, real service processes, on 127.0.0.1.

Each stack gets a free port and its own run directory, so these tests can run beside
another stack; every process is killed in teardown, and no PID may survive.
"""

from __future__ import annotations

import json
import math
import os
import signal
import struct
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest
from service_helpers import (
    NSIM,
    ROOT,
    TASKS,
    TOOLS,
    Recorder,
    Stack,
    comparable,
    load,
    pid_alive,
    reference,
    request,
    toolcog,
)

from toolcog.messages import Keys, decode, encode
from toolcog.messages.augmentation import Plan, SolvePart
from toolcog.messages.common import ErrorReport, Health, HealthRequest
from toolcog_services.augmentation.client import request_plan
from toolcog_services.zenoh_bus import ZenohBus

pytestmark = pytest.mark.slow
KEYS = Keys("default")


@pytest.fixture(scope="module")
def stack(module_stack_factory: Any) -> Stack:
    stack = module_stack_factory()
    done = stack.up()
    assert done.returncode == 0, done.stderr + done.stdout
    return stack


@pytest.fixture
def client(stack: Stack) -> Iterator[ZenohBus]:
    bus = stack.connect("client")
    yield bus
    bus.close()


def test_subscriber_receives_the_plan_of_each_task_equal_to_in_process(
    stack: Stack, client: ZenohBus
) -> None:
    plans = Recorder(client, KEYS.augmentation_plan, stack)
    answers = []
    for task in range(3):
        req = request(task, [0, 1, 2])
        answers.append(request_plan(client, KEYS, req, timeout_s=60))
        expected = reference(req)
        assert [comparable(r.result) for r in answers[-1].results] == expected
    received = [decode(p, Plan) for p in plans.wait(3)]
    assert received == answers
    assert any(p.feasible for p in received)


def test_toolcog_plan_prints_the_same_plan(stack: Stack) -> None:
    done = toolcog(
        "plan", "--run-dir", str(stack.run_dir), "--task", str(TASKS[2]),
        "--tool", str(TOOLS[0]), "--tool", str(TOOLS[1]), "--nsim", str(NSIM), "--seed", "1", "--json",
    )  # fmt: skip
    assert done.returncode == 0, done.stderr
    plan = json.loads(done.stdout)
    assert [comparable(r["result"]) for r in plan["results"]] == reference(request(2, [0, 1]))
    text = toolcog(
        "plan", "--connect", stack.endpoint, "--task", str(TASKS[2]), "--tool", str(TOOLS[0]),
        "--nsim", str(NSIM), "--credentials", str(stack.run_dir / "access" / "client.json"),
    )  # fmt: skip
    assert text.returncode == 0 and "best tool: tool1" in text.stdout


def test_bad_request_through_the_cli_exits_2_with_the_reason(stack: Stack) -> None:
    done = toolcog(
        "plan", "--run-dir", str(stack.run_dir), "--task", str(TASKS[0]), "--tool", str(TASKS[1]),
    )  # fmt: skip
    assert done.returncode == 2
    assert "outline" in done.stderr and "Traceback" not in done.stderr


def framed(message: Any, change: Any) -> bytes:
    """``message`` encoded, its header changed by ``change(header)`` (a dict), re-framed."""
    good = encode(message)
    (length,) = struct.unpack_from("<I", good, 4)
    header = json.loads(good[8 : 8 + length])
    change(header)
    text = json.dumps(header).encode()  # NaN and Infinity as JSON's non-standard tokens
    return b"TCM1" + struct.pack("<I", len(text)) + text + good[8 + length :]


def setter(*path: Any, value: Any) -> Any:
    """A ``change`` for ``framed`` that sets the header field at ``path`` below ``body``."""

    def change(header: dict[str, Any]) -> None:
        node = header["body"]
        for step in path[:-1]:
            node = node[step]
        node[path[-1]] = value

    return change


def seventeen_tools(header: dict[str, Any]) -> None:
    body = header["body"]
    body["tools"] = [{"name": f"t{i}", "data": load(TOOLS[0])} for i in range(17)]
    if "indices" in body:
        body["indices"] = list(range(17))


def problem_fuzz(problem: Any) -> dict[str, bytes]:
    """Bad variants of a SolveRequest or SolvePart, by class: each must be an error reply."""
    good = encode(problem)
    impossible = load(TASKS[1])
    impossible["object"]["position"] = impossible["obstacles"][0]["position"]
    return {
        # malformed
        "garbage": b"\x00\x01garbage",
        "empty": b"",
        "truncated": good[:-10],
        "header cut": good[:12],
        # wrong version or message
        "version 99": framed(problem, lambda h: h.update(version=99)),
        "another message": encode(HealthRequest()),
        # huge and non-finite values
        "NaN position": framed(problem, setter("task", "object", "position", value=[math.nan, 0])),
        "infinite radius": framed(problem, setter("task", "object", "radius", value=math.inf)),
        "1e308 position": framed(problem, setter("task", "target", value=[1e308, 1e308])),
        "nsim 1e12": framed(problem, setter("nsim", value=10**12)),
        "seed -1": framed(problem, setter("seed", value=-1)),
        "17 tools": framed(problem, seventeen_tools),
        "spacing 1e-7": framed(problem, setter("tools", 0, "data", "push_spacing", value=1e-7)),
        "timeout -5": framed(problem, setter("timeout_s", value=-5)),
        # wrong types
        "tools a string": framed(problem, setter("tools", value="tool1")),
        "task a list": framed(problem, setter("task", value=[1, 2])),
        "nsim a word": framed(problem, setter("nsim", value="many")),
        "outline a word": framed(problem, setter("tools", 0, "data", "outline", value="square")),
        # well formed, impossible
        "object in an obstacle": framed(problem, setter("task", value=impossible)),
    }


def health_fuzz() -> dict[str, bytes]:
    good = encode(HealthRequest())
    return {
        "garbage": b"\x00garbage",
        "truncated": good[:-3],
        "version 99": framed(HealthRequest(), lambda h: h.update(version=99)),
        "another message": encode(request(0, [0])),
        "nested too deeply": b"TCM1" + struct.pack("<I", 100_000) + b"[" * 100_000,
    }


def rss_mb(pid: int) -> float:
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1]) / 1024
    raise AssertionError(f"no VmRSS for {pid}")


@pytest.mark.parametrize("key_name", ["solve", "part", "health"])
def test_fuzz_on_each_input_key_gets_an_error_reply_and_the_service_lives(
    stack: Stack, client: ZenohBus, key_name: str
) -> None:
    """Every bad input on the key: an ErrorReport back and on …/error/augmentation, each in
    under 5 s, the instance's PID the same and its memory under 500 MB."""
    service = stack.connect("service")  # the part key is the stack's own: clients may not ask
    try:
        errors = Recorder(client, KEYS.error("augmentation"), stack)
        pid = stack.service_pids()[0]
        before = decode(
            client.query(KEYS.augmentation_health, b"", timeout_s=10)[0].payload, Health
        )
        instance = stack.state()["services"][0]["instance"]
        part = SolvePart(
            request_id="r", task=load(TASKS[0]), tools=request(0, [0]).tools, indices=[0]
        )
        key, payloads = {
            "solve": (KEYS.augmentation_solve, problem_fuzz(request(0, [0]))),
            "part": (KEYS.augmentation_part(instance), problem_fuzz(part)),
            "health": (KEYS.augmentation_health, health_fuzz()),
        }[key_name]
        asker = service if key_name == "part" else client
        slowest = 0.0
        for what, payload in payloads.items():
            start = time.monotonic()
            replies = asker.query(key, payload, timeout_s=20)
            slowest = max(slowest, time.monotonic() - start)
            assert len(replies) == 1 and not replies[0].ok, f"{what} on {key}"
            report = decode(replies[0].payload, ErrorReport)
            assert report.key == key and report.reason, f"{what} on {key}"
        reasons = [decode(p, ErrorReport).reason for p in errors.wait(len(payloads))]
        assert any("version 99" in r for r in reasons)
        if key_name != "health":
            assert any("non-finite" in r for r in reasons) and any("obstacle" in r for r in reasons)
            assert any("at most 16" in r for r in reasons)
        health = [
            decode(r.payload, Health)
            for r in client.query(KEYS.augmentation_health, b"", timeout_s=10)
        ]
        assert [(h.pid, h.rejected) for h in health] == [(pid, before.rejected + len(payloads))]
        assert slowest < 5.0 and rss_mb(pid) < 500
        assert request_plan(client, KEYS, request(0, [1]), timeout_s=60).feasible
    finally:
        service.close()


def test_status_lists_services_and_a_second_up_refuses(stack: Stack) -> None:
    status = toolcog("status", "--run-dir", str(stack.run_dir), "--json")
    assert status.returncode == 0
    state = json.loads(status.stdout)
    assert [(s["instance"], s["state"], s["alive"]) for s in state["services"]] == [
        ("augmentation", "running", True)
    ]
    assert state["bus_reachable"] is True
    assert state["bus_alive"] == [["augmentation", "augmentation"]]
    text = toolcog("status", "--run-dir", str(stack.run_dir))
    assert str(state["services"][0]["pid"]) in text.stdout
    again = stack.up()
    assert again.returncode == 1 and "already running" in again.stderr
    assert stack.state()["pid"] == state["pid"]  # no twin


def test_killed_service_is_restarted_and_serves_the_next_request(
    stack: Stack, client: ZenohBus
) -> None:
    old = stack.service_pids()[0]
    restarts = stack.state()["services"][0]["restarts"]
    os.kill(old, signal.SIGKILL)
    state = stack.wait_for(
        lambda s: (
            s["services"][0]["pid"] not in (None, old)
            and s["services"][0]["alive"]
            and s["services"][0]["restarts"] == restarts + 1
        )
    )
    assert not pid_alive(old)
    plan = request_plan(client, KEYS, request(2, [2]), timeout_s=60)
    assert [comparable(r.result) for r in plan.results] == reference(request(2, [2]))
    health = decode(client.query(KEYS.augmentation_health, b"", timeout_s=10)[0].payload, Health)
    assert health.pid == state["services"][0]["pid"]


def test_down_leaves_no_process(stack_factory: Any) -> None:
    stack = stack_factory()
    assert stack.up().returncode == 0
    pids = [stack.state()["pid"], *stack.service_pids()]
    assert all(pid_alive(p) for p in pids)
    done = toolcog("down", "--run-dir", str(stack.run_dir))
    assert done.returncode == 0, done.stderr
    assert not [p for p in pids if pid_alive(p)]
    assert toolcog("status", "--run-dir", str(stack.run_dir)).returncode == 1


def test_killed_supervisor_takes_its_services_along(stack_factory: Any) -> None:
    stack = stack_factory()
    assert stack.up().returncode == 0
    supervisor, services = stack.state()["pid"], stack.service_pids()
    os.kill(supervisor, signal.SIGKILL)
    deadline = time.monotonic() + 20
    while any(pid_alive(p) for p in services) and time.monotonic() < deadline:
        time.sleep(0.05)
    assert not [p for p in services if pid_alive(p)]
    done = toolcog("down", "--run-dir", str(stack.run_dir))
    assert done.returncode == 0 and "no stack is running" in done.stdout


def test_two_instances_give_the_plan_one_instance_gives(stack_factory: Any) -> None:
    stack = stack_factory(instances=2)
    assert stack.up().returncode == 0
    bus = stack.connect("client")
    try:
        split = request_plan(bus, KEYS, request(0, [0, 1, 2]), timeout_s=60)
        whole = request_plan(bus, KEYS, request(0, [0, 1, 2], split=False), timeout_s=60)
    finally:
        bus.close()
    assert sorted(split.instances) == ["augmentation-0", "augmentation-1"]
    assert len({r.instance for r in split.results}) == 2 and len(whole.instances) == 1
    assert [comparable(r.result) for r in split.results] == [
        comparable(r.result) for r in whole.results
    ]
    assert (split.best_tool, split.best) == (whole.best_tool, whole.best)


def test_an_instance_started_elsewhere_joins_by_connecting(stack: Stack, client: ZenohBus) -> None:
    """What docs/distributed.md tells another machine to do, done on this one."""
    env = dict(os.environ, OMP_NUM_THREADS="1")
    env.pop("TOOLCOG_SUPERVISOR_PID", None)
    outside = subprocess.Popen(
        [sys.executable, "-m", "toolcog_services.augmentation", "--connect", stack.endpoint,
         "--namespace", "default", "--instance", "elsewhere-1",
         "--credentials", str(stack.run_dir / "access" / "service.json")],
        cwd=ROOT, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
    )  # fmt: skip
    try:
        deadline = time.monotonic() + 30
        while "toolcog/default/alive/augmentation/elsewhere-1" not in client.alive(
            KEYS.alive_pattern("augmentation")
        ):
            assert time.monotonic() < deadline and outside.poll() is None
            time.sleep(0.05)
        status = toolcog("status", "--run-dir", str(stack.run_dir))
        assert "augmentation/elsewhere-1  (not started by this supervisor)" in status.stdout
        split = request_plan(client, KEYS, request(1, [0, 1, 2]), timeout_s=60)
        assert sorted(split.instances) == ["augmentation", "elsewhere-1"]
        assert [comparable(r.result) for r in split.results] == reference(request(1, [0, 1, 2]))
    finally:
        outside.terminate()
        outside.wait(timeout=20)


def test_an_instance_may_not_take_a_live_instance_name(stack: Stack) -> None:
    done = subprocess.run(
        [sys.executable, "-m", "toolcog_services.augmentation", "--connect", stack.endpoint,
         "--namespace", "default", "--instance", "augmentation", "--name-wait", "0.3",
         "--credentials", str(stack.run_dir / "access" / "service.json")],
        cwd=ROOT, env=dict(os.environ, OMP_NUM_THREADS="1"), capture_output=True, text=True,
        timeout=60,
    )  # fmt: skip
    assert done.returncode == 2
    assert "instance name 'augmentation' is already live" in done.stderr
    assert stack.state()["services"][0]["alive"]
