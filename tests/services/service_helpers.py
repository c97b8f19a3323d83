"""Helpers of the service tests: planar files, free ports, a stack started in processes."""

from __future__ import annotations

import json
import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import yaml

ROOT = Path(__file__).resolve().parents[2]
PLANAR = ROOT / "config" / "planar"
TASKS = [PLANAR / f"task{i}.yaml" for i in (1, 2, 3)]
TOOLS = [PLANAR / "tools" / f"tool{i}.yaml" for i in (1, 2, 3)]
NSIM = 60  # small: the tests check the runtime, the planar tests check the solver


def free_port() -> int:
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return int(sock.getsockname()[1])


def load(path: Path) -> dict[str, Any]:
    return yaml.safe_load(path.read_text())


def comparable(result: dict[str, Any]) -> dict[str, Any]:
    """A solver result without its timing, as it reads after a trip through JSON."""
    return {k: v for k, v in json.loads(json.dumps(result)).items() if k != "elapsed_s"}


def toolcog(*args: str, timeout: float = 120.0) -> subprocess.CompletedProcess[str]:
    env = dict(os.environ, OMP_NUM_THREADS="1")
    return subprocess.run(
        [sys.executable, "-m", "toolcog.cli", *args],
        capture_output=True,
        text=True,
        timeout=timeout,
        cwd=ROOT,
        env=env,
    )


def pid_alive(pid: int) -> bool:
    from services.run_dir import pid_alive as alive

    return alive(pid)


class Stack:
    """A stack started with ``toolcog up`` in a temporary run directory."""

    def __init__(self, run_dir: Path, config: Path, port: int) -> None:
        self.run_dir = run_dir
        self.config = config
        self.port = port
        self.endpoint = f"tcp/127.0.0.1:{port}"
        self.seen_pids: set[int] = set()

    def up(self) -> subprocess.CompletedProcess[str]:
        done = toolcog(
            "up", "--config", str(self.config), "--run-dir", str(self.run_dir),
            "--listen", self.endpoint, "--timeout", "90",
        )  # fmt: skip
        self.remember()
        return done

    def state(self) -> dict[str, Any]:
        state = json.loads((self.run_dir / "state.json").read_text())
        return state

    def remember(self) -> None:
        try:
            state = self.state()
        except (OSError, ValueError):
            return
        self.seen_pids.add(state["pid"])
        self.seen_pids.update(s["pid"] for s in state["services"] if s["pid"])

    def service_pids(self) -> list[int]:
        self.remember()
        return [s["pid"] for s in self.state()["services"]]

    def wait_for(self, predicate: Any, timeout: float = 60.0) -> dict[str, Any]:
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            try:
                state = self.state()
            except (OSError, ValueError):
                state = None
            if state is not None:
                self.remember()
                if predicate(state):
                    return state
            time.sleep(0.05)
        raise AssertionError(f"stack state did not reach the condition in {timeout} s")

    def kill_everything(self) -> None:
        """Teardown: ``toolcog down``, then SIGKILL whatever it missed."""
        self.remember()
        toolcog("down", "--run-dir", str(self.run_dir), timeout=60)
        for pid in self.seen_pids:
            if pid_alive(pid):
                os.kill(pid, signal.SIGKILL)


def write_stack(path: Path, instances: int = 1, **restart: Any) -> Path:
    data = load(ROOT / "config" / "stack.yaml")
    service = data["services"]["augmentation"]
    service["instances"] = instances
    service["restart"].update({"backoff_s": 0.2, **restart})
    path.write_text(yaml.safe_dump(data))
    return path
