"""The executor as its own process: one bare-hand action through Zenoh against the same
action in one process, and a sim killed mid-action.

Processes: a Zenoh router (this script), ``python -m toolcog_services.sim`` (idle physics
off, so the world moves only when commanded) and ``python -m toolcog_services.executor``,
on loopback. The scene is Table S2 trial 2 (within the bare hand's reach); the hand's plan
is computed here (:func:`toolcog.tooluse.hand_check.plan_by_hand`) and sent as one
``ExecutorAction``.

* stack: wall time of the action as the asker sees it [s], the executor's own wall time,
  the time it waited for the robot's operations and how many it asked (each one Zenoh
  query), the mean round trip per operation [ms]; the object's final distance to the
  target (the sim's truth) [m].
* peer (the same run): the same plan done by :class:`~toolcog.tooluse.task_actions.
  TaskActions` over a :class:`~toolcog.sim.sim_robot_io.SimRobotIO` in this process, in a
  world built from the same scene and seed: wall time [s], final distance [m].
* kill: the sim process killed (SIGKILL) at the action's first robot command: time from
  the kill to the executor's outcome [s], and its reason.

Run: OMP_NUM_THREADS=1 .venv/bin/python benchmarks/executor_remote.py
"""

from __future__ import annotations

import os
import signal
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np
import zenoh

from toolcog.kinematics.robot_config import load_robot_config
from toolcog.layout import WorldLayout
from toolcog.messages import Keys, decode, encode
from toolcog.messages.common import ErrorReport
from toolcog.messages.executor import ExecutorOutcome, ExecutorStatus, by_hand_action, outcome_of
from toolcog.messages.sim import LoadScene, SceneInfo, Truth
from toolcog.planar.task import Circle, PlanarTask
from toolcog.sim.tooluse_task import SapienTaskWorld
from toolcog.sim.tooluse_world import tooluse_world
from toolcog.tooluse.hand_check import HandPlan, plan_by_hand
from toolcog.tooluse.scene import OBJECT_RADIUS, default_motion
from toolcog_services.zenoh_bus import ZenohBus, router_config

ROOT = Path(__file__).resolve().parents[1]
SCENE = {"name": "s2_trial2", "object": [0.75, -0.47], "target": [0.90, -0.33], "rack": ["mug"]}
SEED = 2
CAMERA = (64, 48)
KEYS = Keys("bench")


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def hand_plan() -> HandPlan:
    task = PlanarTask(
        "s2", Circle(np.array(SCENE["object"]), OBJECT_RADIUS), np.array(SCENE["target"])
    )
    return plan_by_hand(task, load_robot_config("olivia"), default_motion(task), WorldLayout())


def start(module: str, endpoint: str, *extra: str) -> subprocess.Popen[bytes]:
    command = [sys.executable, "-m", module, "--connect", endpoint, "--namespace", "bench", *extra]
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    return subprocess.Popen(command, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)


def wait_alive(bus: ZenohBus, services: tuple[str, ...], timeout: float = 120.0) -> None:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        alive = {p[0] for k in bus.alive(KEYS.alive_pattern()) if (p := KEYS.parse_alive(k))}
        if set(services) <= alive:
            return
        time.sleep(0.2)
    raise SystemExit(f"services not alive after {timeout} s: {services}")


def load(bus: ZenohBus) -> SceneInfo:
    (reply,) = bus.query(KEYS.sim_scene, encode(LoadScene(scene=SCENE, seed=SEED)), timeout_s=120)
    if not reply.ok:
        raise SystemExit(f"LoadScene failed: {decode(reply.payload, ErrorReport).reason}")
    return decode(reply.payload, SceneInfo)


def act(bus: ZenohBus, plan: HandPlan, scene_id: str) -> tuple[ExecutorOutcome, float]:
    started = time.perf_counter()
    (reply,) = bus.query(
        KEYS.executor_do, encode(by_hand_action(plan, (), scene_id=scene_id)), timeout_s=300
    )
    if not reply.ok:
        raise SystemExit(f"executor refused: {decode(reply.payload, ErrorReport).reason}")
    return decode(reply.payload, ExecutorOutcome), time.perf_counter() - started


def in_process(plan: HandPlan) -> tuple[float, float]:
    """(wall time [s], final distance [m]) of the same plan in this process."""
    rng = np.random.default_rng(SEED)
    tw = tooluse_world(
        SCENE["object"], SCENE["target"], np.zeros((0, 2)), SCENE["rack"], rng, camera_size=CAMERA
    )
    actions = SapienTaskWorld(tw, rng).actions
    actions.rng = np.random.default_rng(0)  # as the executor seeds an action of seed 0
    started = time.perf_counter()
    outcome = actions.do_by_hand(plan, ())
    wall = time.perf_counter() - started
    assert outcome.ok, outcome.reason
    xy = tw.world.object_pose("object").translation[:2]
    return wall, float(np.linalg.norm(xy - tw.truth.target_xy))


def main() -> None:
    endpoint = f"tcp/127.0.0.1:{free_port()}"
    router = zenoh.open(router_config([endpoint]))
    sim_args = ("--step-hz", "0", "--joint-hz", "0", "--camera-hz", "0", "--camera-size", "64x48")
    procs = [
        start("toolcog_services.sim", endpoint, *sim_args),
        start("toolcog_services.executor", endpoint),
    ]
    bus = ZenohBus.connect([endpoint])
    try:
        wait_alive(bus, ("sim", "executor"))
        plan = hand_plan()
        info = load(bus)
        done, asked_s = act(bus, plan, info.scene_id)
        outcome = outcome_of(done)
        (truth,) = bus.query(KEYS.sim_truth, b"", timeout_s=10)
        distance = decode(truth.payload, Truth).object_to_target_m
        print(
            f"stack: ok={outcome.ok} asked {asked_s:.2f} s, executor {done.wall_s:.2f} s, "
            f"robot {done.robot_s:.2f} s over {done.robot_queries} queries "
            f"({1e3 * done.robot_s / max(done.robot_queries, 1):.1f} ms each incl. the sim's work), "
            f"final distance {distance:.6f} m"
        )
        peer_s, peer_distance = in_process(plan)
        print(f"peer (one process): {peer_s:.2f} s, final distance {peer_distance:.6f} m")

        # the sim killed at the action's first robot command
        info = load(bus)
        killed = threading.Event()
        kill_at: list[float] = []

        def on_status(_key: str, payload: bytes) -> None:
            if decode(payload, ExecutorStatus).phase == "progress" and not killed.is_set():
                killed.set()
                procs[0].send_signal(signal.SIGKILL)
                kill_at.append(time.perf_counter())

        watch = bus.subscribe(KEYS.executor_status, on_status)
        done, _ = act(bus, plan, info.scene_id)
        watch.close()
        outcome = outcome_of(done)
        after = time.perf_counter() - kill_at[0] if kill_at else float("nan")
        print(f"kill: outcome {after:.2f} s after the kill: ok={outcome.ok}, {outcome.reason}")
    finally:
        bus.close()
        for p in procs:
            if p.poll() is None:
                p.send_signal(signal.SIGTERM)
        for p in procs:
            try:
                p.wait(timeout=10)
            except subprocess.TimeoutExpired:
                p.kill()
        router.close()


if __name__ == "__main__":
    main()
