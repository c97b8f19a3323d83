"""The stack file and the restart policy, with short-lived real processes."""

from __future__ import annotations

import json
import os
import sys
from pathlib import Path

import pytest
import yaml
from service_helpers import free_port, pid_alive, toolcog

from toolcog.errors import ConfigError
from toolcog_services.run_dir import RunDir
from toolcog_services.stack_config import load_stack, parse_stack
from toolcog_services.supervisor import local_endpoint

ROOT = Path(__file__).resolve().parents[2]


def test_the_shipped_stack_file_loads() -> None:
    config = load_stack(ROOT / "config" / "stack.yaml")
    assert config.zenoh.listen[0].startswith("tcp/127.0.0.1:")
    assert not config.zenoh.multicast_scouting
    assert config.services["augmentation"].command[:3] == [
        "python",
        "-m",
        "toolcog_services.augmentation",
    ]


@pytest.mark.parametrize(
    ("data", "message"),
    [
        (
            {"zenoh": {"lisen": ["tcp/127.0.0.1:1"]}},
            "unknown field 'zenoh.lisen'; did you mean 'listen'",
        ),
        ({"services": {"a": {"command": ["x"], "restrat": {}}}}, "did you mean 'restart'"),
        ({"services": {"a": {"command": ["x"], "restart": {"policy": "sometimes"}}}}, "policy"),
        ({"services": {"a/b": {"command": ["x"]}}}, "not a valid key chunk"),
        ({"services": {"a": {"command": []}}}, "services.a.command"),
        ({"version": 2}, "version"),
        ({"access": {"users": {"client": "reader"}}}, "the stack's own"),
        ({"access": {"users": {"x": "admin"}}}, "access.users"),
        ({"access": {"enable": True}}, "did you mean 'enabled'"),
        ([1, 2], "mapping"),
    ],
)
def test_bad_stack_files_name_the_field(data: object, message: str) -> None:
    with pytest.raises(ConfigError, match=message):
        parse_stack(data, "stack.yaml")


def test_wildcard_listen_addresses_are_reached_on_loopback() -> None:
    assert local_endpoint("tcp/0.0.0.0:17447") == "tcp/127.0.0.1:17447"
    assert local_endpoint("tcp/192.168.1.5:17447") == "tcp/192.168.1.5:17447"


@pytest.mark.parametrize(
    ("code", "restart", "ready_timeout_s", "expected"),
    [
        # dies at once, again and again: restarted twice, then given up
        (
            "import sys; sys.exit(3)",
            {"policy": "on-failure", "max_restarts": 2},
            30.0,
            ("failed", 3, 2, 3),
        ),
        # exits cleanly: on-failure does not restart it
        ("pass", {"policy": "on-failure", "max_restarts": 2}, 30.0, ("stopped", 1, 0, 0)),
        # exits cleanly under 'always': restarted anyway
        ("pass", {"policy": "always", "max_restarts": 1}, 30.0, ("failed", 2, 1, 0)),
        # runs but never declares its token: stopped after its ready timeout (SIGTERM)
        (
            "import time; time.sleep(60)",
            {"policy": "on-failure", "max_restarts": 0},
            1.0,
            ("failed", 1, 0, -15),
        ),
    ],
)
def test_restart_policy(
    tmp_path: Path, code: str, restart: dict, ready_timeout_s: float, expected: tuple
) -> None:
    config = {
        "services": {
            "flaky": {
                "command": [sys.executable, "-c", code],
                "restart": {**restart, "backoff_s": 0.05},
                "ready_timeout_s": ready_timeout_s,
            }
        }
    }
    (tmp_path / "stack.yaml").write_text(yaml.safe_dump(config))
    run_dir = tmp_path / "run"
    done = toolcog(
        "up", "--config", str(tmp_path / "stack.yaml"), "--run-dir", str(run_dir),
        "--listen", f"tcp/127.0.0.1:{free_port()}", "--timeout", "60",
    )  # fmt: skip
    supervisor = json.loads((run_dir / "state.json").read_text())["pid"]
    try:
        assert done.returncode == 1 and "failed to start: flaky: " in done.stderr
        assert len(done.stderr.strip().splitlines()) == 1, done.stderr
        state = json.loads(toolcog("status", "--run-dir", str(run_dir), "--json").stdout)
        flaky = state["services"][0]
        assert (flaky["state"], flaky["starts"], flaky["restarts"], flaky["last_exit"]) == expected
    finally:
        assert toolcog("down", "--run-dir", str(run_dir)).returncode == 0
        assert not pid_alive(supervisor)


def test_a_taken_port_is_reported(tmp_path: Path) -> None:
    import socket

    with socket.socket() as busy:
        busy.bind(("127.0.0.1", 0))
        busy.listen()
        port = busy.getsockname()[1]
        done = toolcog(
            "up", "--run-dir", str(tmp_path / "run"), "--listen", f"tcp/127.0.0.1:{port}",
        )  # fmt: skip
    assert done.returncode == 2 and "cannot listen on" in done.stderr
    assert len(done.stderr.strip().splitlines()) == 1
    assert toolcog("status", "--run-dir", str(tmp_path / "run")).returncode == 1


def test_status_says_when_the_bus_cannot_be_reached(tmp_path: Path) -> None:
    """A held run dir whose router does not answer: status names the endpoint, exits 1."""
    run_dir = RunDir(tmp_path / "run")
    endpoint = f"tcp/127.0.0.1:{free_port()}"  # nothing listens there
    lock = run_dir.try_lock()  # stands for a live supervisor
    assert lock is not None
    try:
        run_dir.write_state(
            {"pid": os.getpid(), "listen": [endpoint], "connect": endpoint,
             "namespace": "default", "ready": True, "services": []}
        )  # fmt: skip
        text = toolcog("status", "--run-dir", str(run_dir.path))
        as_json = toolcog("status", "--run-dir", str(run_dir.path), "--json")
    finally:
        os.close(lock)
    said = f"toolcog status: cannot reach the stack's bus at {endpoint}: "
    assert text.returncode == 1 and f"supervisor pid {os.getpid()}" in text.stdout
    assert text.stderr.splitlines() == [said + "which services are alive on it is unknown"]
    assert as_json.returncode == 1 and as_json.stderr.startswith(said)
    state = json.loads(as_json.stdout)
    assert state["bus_reachable"] is False and state["bus_alive"] is None
