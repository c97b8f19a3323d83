"""The sim and perception services as processes under ``toolcog up``: a real router, a
scene loaded over Zenoh, frames streamed across processes, the table and the rack
perceived from them; perception killed is restarted by the supervisor and serves again; bad input is
answered on the error keys by the same PID.
"""

from __future__ import annotations

import os
import signal
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml
from service_helpers import ROOT, Recorder, Stack, free_port, load, pid_alive

from toolcog.messages import Keys, decode, encode
from toolcog.messages.common import ErrorReport
from toolcog.messages.perception import PerceptionRequest, RackSeen, TableSeen, rack_of, table_of
from toolcog.messages.sensors import RgbdFrame
from toolcog.messages.sim import LoadScene, SceneInfo

pytestmark = pytest.mark.slow
KEYS = Keys("default")
SCENE = {"object": [0.8, 0.1], "target": [1.05, -0.25], "rack": ["l_tool", "mug"]}

SERVICES = {
    "sim": {
        "command": ["python", "-m", "toolcog_services.sim"],
        # a small world and slow idle ticks: the test checks the runtime, not the sensors
        "env": {"TOOLCOG_SIM_STEP_HZ": "10", "TOOLCOG_SIM_CAMERA_HZ": "2"},
        "keys": {
            "answers": ["sim/scene", "sim/truth", "sim/robot/<op>", "sim/health"],
            "publishes": ["sim/joint_states", "sim/camera/<name>", "error/sim"],
        },
    },
    "perception": {
        "command": ["python", "-m", "toolcog_services.perception"],
        "env": {"TOOLCOG_PERCEPTION_TEMPLATES": "example"},
        "keys": {
            "answers": ["perception/table", "perception/object", "perception/rack"],
            "subscribes": ["sim/camera/*"],
            "publishes": ["perception/found", "error/perception"],
        },
    },
}


@pytest.fixture(scope="module")
def stack(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Stack]:
    base = tmp_path_factory.mktemp("simstack")
    data = load(ROOT / "config" / "stack.yaml")
    restart = {"policy": "on-failure", "max_restarts": 3, "backoff_s": 0.2}
    data["services"] = {n: {**s, "restart": restart} for n, s in SERVICES.items()}
    config = base / "stack.yaml"
    config.write_text(yaml.safe_dump(data))
    stack = Stack(base / "run", config, free_port())
    try:
        done = stack.up()
        assert done.returncode == 0, done.stderr + done.stdout
        yield stack
    finally:
        stack.kill_everything()
        left = [pid for pid in stack.seen_pids if pid_alive(pid)]
        assert not left, f"processes left behind: {left}"


def _ask(bus: Any, key: str, payload: bytes, timeout_s: float = 90.0) -> Any:
    replies = bus.query(key, payload, timeout_s=timeout_s)
    assert replies, f"no answer on {key}"
    return replies[0]


def _pid(stack: Stack, service: str) -> int:
    (pid,) = [s["pid"] for s in stack.state()["services"] if s["service"] == service]
    return int(pid)


def test_a_scene_over_zenoh_is_seen_and_perception_comes_back_after_a_kill(stack: Stack) -> None:
    bus = stack.connect("client")
    try:
        frames = Recorder(bus, KEYS.sim_camera("table"), stack)
        reply = _ask(bus, KEYS.sim_scene, encode(LoadScene(scene=SCENE, seed=1)))
        assert reply.ok, decode(reply.payload, ErrorReport).reason
        info = decode(reply.payload, SceneInfo)
        first = decode(frames.wait(1)[0], RgbdFrame)
        assert first.rgb.shape == (480, 640, 3) and first.camera == "table"

        def table() -> TableSeen:
            reply = _ask(bus, KEYS.perception_table, encode(PerceptionRequest(timeout_s=20.0)))
            assert reply.ok, decode(reply.payload, ErrorReport).reason
            return decode(reply.payload, TableSeen)

        seen = table()
        assert seen.scene_id == info.scene_id
        reply = _ask(bus, KEYS.perception_rack, encode(PerceptionRequest(timeout_s=20.0)))
        assert reply.ok, decode(reply.payload, ErrorReport).reason
        rack = decode(reply.payload, RackSeen)
        assert rack.labels == ["rack0", "rack1"] and len(rack.points) > 10_000
        assert [t.label for t in rack_of(rack).tools if t.functional["push"].any()] == ["rack0"]
        assert np.linalg.norm(table_of(seen).object_xy - SCENE["object"]) < 0.02
        # perception killed: the supervisor starts another, which serves the next query
        old = _pid(stack, "perception")
        os.kill(old, signal.SIGKILL)
        stack.wait_for(
            lambda s: any(
                x["service"] == "perception" and x["pid"] not in (None, old) and x["alive"]
                for x in s["services"]
            ),
            timeout=60.0,
        )
        time.sleep(0.5)
        again = table()
        assert np.linalg.norm(table_of(again).object_xy - table_of(seen).object_xy) < 0.005
        # bad input: answered on the error keys by the same processes
        sim_pid, perception_pid = _pid(stack, "sim"), _pid(stack, "perception")
        for key, service in [(KEYS.sim_scene, "sim"), (KEYS.perception_rack, "perception")]:
            errors = Recorder(bus, KEYS.error(service), stack)
            assert not _ask(bus, key, b"junk").ok
            assert "too short" in decode(errors.wait(1)[0], ErrorReport).reason
        assert (_pid(stack, "sim"), _pid(stack, "perception")) == (sim_pid, perception_pid)
    finally:
        bus.close()


def test_the_proposed_stack_block_is_a_valid_stack_file(tmp_path: Path) -> None:
    from toolcog_services.stack_config import load_stack

    data = load(ROOT / "config" / "stack.yaml")
    data["services"].update(SERVICES)
    path = tmp_path / "stack.yaml"
    path.write_text(yaml.safe_dump(data))
    assert set(load_stack(path).services) >= {"sim", "perception"}
