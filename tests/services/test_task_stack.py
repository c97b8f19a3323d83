"""The whole stack in processes (`toolcog up` on loopback: router, sim, perception,
augmentation, executor): a task run by the coordinator through the services only, the plan
and the executor's outcome seen by a subscriber; perception killed mid-task and restarted;
the sim killed mid-action (the executor says why, nothing hangs, the stack recovers); junk
on every input key answered on the error keys by the same processes; `toolcog down` leaves
no process."""

from __future__ import annotations

import os
import signal
import threading
import time
from pathlib import Path
from typing import Any

import pytest
import yaml
from service_helpers import ROOT, Recorder, Stack, free_port, load, pid_alive, toolcog

from toolcog.layout import WorldLayout
from toolcog.messages import Keys, decode, peek_type
from toolcog.messages.common import ErrorReport
from toolcog.messages.executor import ExecutorStatus
from toolcog.messages.tooluse import RobotPlan
from toolcog.tooluse.pipeline import TaskOptions
from toolcog.tooluse.scene import load_scene
from toolcog_services.coordinator.session import StackSession
from toolcog_services.run_dir import RunDir

pytestmark = pytest.mark.slow
KEYS = Keys("default")
#: Table S2's fifth placement: out of the hand's reach, the L tool on the rack (done with the
#: example templates, which need no learning).
TOOL_SCENE = ROOT / "config" / "scenes" / "s2_trial5.yaml"
#: Near the robot: done by the bare hand (object and target within x <= 0.6 m).
HAND_SCENE = {"object": [0.543, -0.122], "target": [0.588, -0.012], "rack": ["l_tool"]}
OPTIONS = TaskOptions(nsim=800, seed=0)  # as toolcog demo and toolcog task


@pytest.fixture(scope="module")
def stack(tmp_path_factory: pytest.TempPathFactory) -> Any:
    base = tmp_path_factory.mktemp("taskstack")
    data = load(ROOT / "config" / "stack.yaml")
    data["services"]["perception"]["env"]["TOOLCOG_PERCEPTION_TEMPLATES"] = "example"
    for service in data["services"].values():
        service["restart"].update({"backoff_s": 0.2, "max_restarts": 3})
    (base / "stack.yaml").write_text(yaml.safe_dump(data))
    stack = Stack(base / "run", base / "stack.yaml", free_port())
    done = stack.up()
    assert done.returncode == 0, done.stderr + done.stdout
    yield stack
    stack.kill_everything()
    left = [pid for pid in stack.seen_pids if pid_alive(pid)]
    assert not left, f"processes left behind: {left}"


@pytest.fixture(scope="module")
def session(stack: Stack) -> Any:
    session = StackSession.connect(RunDir(stack.run_dir), timeout_s=600)
    yield session
    session.close()


def scene_file(tmp_path: Path, mapping: dict[str, Any]) -> Path:
    path = tmp_path / "scene.yaml"
    path.write_text(yaml.safe_dump(mapping))
    return path


def run(session: StackSession, path: Path, folder: Path) -> dict[str, Any]:
    scene = load_scene(path, layout=WorldLayout())
    seed = scene.seed or 0
    options = TaskOptions(nsim=OPTIONS.nsim, seed=seed)
    return session.run_scene(scene, seed, options, folder, record=None)


def service_pid(stack: Stack, service: str) -> int:
    [pid] = [s["pid"] for s in stack.state()["services"] if s["service"] == service]
    return int(pid)


def statuses(recorder: Recorder) -> list[ExecutorStatus]:
    return [decode(p, ExecutorStatus) for p in list(recorder.samples)]


def restarted(stack: Stack, service: str, old_pid: int) -> dict[str, Any]:
    """The stack's state once ``service`` runs again under a new PID, alive."""
    return stack.wait_for(
        lambda s: any(
            x["service"] == service and x["pid"] not in (None, old_pid) and x["alive"]
            for x in s["services"]
        ),
        timeout=120,
    )


def task_until(
    session: StackSession, path: Path, folder: Path, status: Recorder, phase: str
) -> tuple[threading.Thread, dict[str, Any]]:
    """A task started on a thread, returned once the executor has published ``phase``."""
    result: dict[str, Any] = {}
    task = threading.Thread(target=lambda: result.update(run(session, path, folder)))
    task.start()
    deadline = time.monotonic() + 300
    while not any(s.phase == phase for s in statuses(status)):
        assert time.monotonic() < deadline and task.is_alive(), result
        time.sleep(0.02)
    return task, result


def test_a_tool_task_through_the_services(
    stack: Stack, session: StackSession, tmp_path: Path
) -> None:
    client = stack.connect("client")
    try:
        plans = Recorder(client, KEYS.augmentation_plan, stack)
        status = Recorder(client, KEYS.executor_status, stack)
        outcome = run(session, TOOL_SCENE, tmp_path / "report")
        assert outcome["success"], outcome["reason"]
        assert outcome["tool"] == "l_tool" and outcome["hand_feasible"] is False
        assert outcome["final_distance_m"] <= 0.02
        robot_plans = [
            decode(p, RobotPlan) for p in plans.samples if peek_type(p)[0] == "RobotPlan"
        ]
        assert [p.kind for p in robot_plans][:2] == ["hand", "choice"]
        done = [s for s in statuses(status) if s.phase == "outcome"]
        assert [s.kind for s in done][:2] == ["grasp", "push"] and all(s.ok for s in done)
        assert (tmp_path / "report" / "outcome.json").is_file()
    finally:
        client.close()


def test_perception_killed_mid_task_is_restarted_and_the_next_task_succeeds(
    stack: Stack, session: StackSession, tmp_path: Path
) -> None:
    client = stack.connect("client")
    try:
        status = Recorder(client, KEYS.executor_status, stack)
        before = service_pid(stack, "perception")
        path = scene_file(tmp_path, HAND_SCENE)
        # the executor's first action has started: perception has answered the table
        task, _ = task_until(session, path, tmp_path / "a", status, "started")
        os.kill(before, signal.SIGKILL)
        task.join(timeout=300)
        assert not task.is_alive()
        state = restarted(stack, "perception", before)
        assert [x["restarts"] for x in state["services"] if x["service"] == "perception"] == [1]
        again = run(session, path, tmp_path / "b")
        assert again["success"] and again["tool"] is None, again["reason"]  # by hand
    finally:
        client.close()


def test_sim_killed_mid_action_fails_with_a_reason_and_the_stack_recovers(
    stack: Stack, session: StackSession, tmp_path: Path
) -> None:
    client = stack.connect("client")
    try:
        status = Recorder(client, KEYS.executor_status, stack)
        sim = service_pid(stack, "sim")
        path = scene_file(tmp_path, HAND_SCENE)
        task, result = task_until(session, path, tmp_path / "a", status, "progress")  # moving
        killed = time.monotonic()
        os.kill(sim, signal.SIGKILL)
        task.join(timeout=120)
        assert not task.is_alive(), "the task hangs after the sim died"
        assert time.monotonic() - killed < 60
        assert result["success"] is False and result["failure_stage"] == "execution"
        assert "sim" in result["reason"], result["reason"]
        [failed] = [s for s in statuses(status) if s.phase == "outcome"][-1:]
        assert failed.ok is False and failed.reason
        restarted(stack, "sim", sim)
        again = run(session, path, tmp_path / "b")  # the scene loads into the new sim
        assert again["success"], again["reason"]
    finally:
        client.close()


#: Every queryable input of the task services.
INPUT_KEYS = {
    "sim": [KEYS.sim_scene, KEYS.sim_truth, KEYS.sim_robot("execute"), KEYS.health("sim")],
    "perception": [
        KEYS.perception_table,
        KEYS.perception_object,
        KEYS.perception_rack,
        KEYS.health("perception"),
    ],
    "augmentation": [
        KEYS.augmentation_robot_solve,
        KEYS.augmentation_robot_hand,
        KEYS.augmentation_robot_replan,
        KEYS.augmentation_solve,
    ],
    "executor": [KEYS.executor_do, KEYS.health("executor")],
}


def test_junk_on_every_input_key_is_refused_by_the_same_processes(stack: Stack) -> None:
    service = stack.connect("service")  # the sim's robot keys are the stack's own
    try:
        errors = {name: Recorder(service, KEYS.error(name), stack) for name in INPUT_KEYS}
        pids = {name: service_pid(stack, name) for name in INPUT_KEYS}
        for keys in INPUT_KEYS.values():
            for key in keys:
                [reply] = service.query(key, b"junk", timeout_s=30)
                assert not reply.ok, key
                assert decode(reply.payload, ErrorReport).key == key
        # a subscribed input: junk among the camera frames perception reads
        service.publish(KEYS.sim_camera("table"), b"junk")
        for name, keys in INPUT_KEYS.items():
            reports = [decode(p, ErrorReport) for p in errors[name].wait(len(keys))]
            assert {r.key for r in reports} >= set(keys)
        perception = [
            decode(p, ErrorReport)
            for p in errors["perception"].wait(len(INPUT_KEYS["perception"]) + 1)
        ]
        assert KEYS.sim_camera("table") in {r.key for r in perception}
        assert {name: service_pid(stack, name) for name in INPUT_KEYS} == pids
    finally:
        service.close()


def test_down_leaves_no_process(stack: Stack) -> None:
    pids = [*stack.service_pids(), stack.state()["pid"]]
    assert len(pids) == 5 and all(pid_alive(p) for p in pids)
    done = toolcog("down", "--run-dir", str(stack.run_dir), timeout=60)
    assert done.returncode == 0, done.stderr
    assert not [p for p in pids if pid_alive(p)]
