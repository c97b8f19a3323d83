"""Helpers of the service tests: planar files, free ports, a stack started in processes."""

from __future__ import annotations

import json
import os
import signal
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path
from typing import Any

import yaml

ROOT = Path(__file__).resolve().parents[2]
PLANAR = ROOT / "config" / "planar"
TASKS = [PLANAR / f"task{i}.yaml" for i in (1, 2, 3)]
TOOLS = [PLANAR / "tools" / f"tool{i}.yaml" for i in (1, 2, 3)]
NSIM = 60  # small: the tests check the runtime, the planar tests check the solver


def request(task: int, tools: list[int], **extra: Any) -> Any:
    """A SolveRequest of planar task ``task`` with ``tools`` (indices), small nsim, seed 1."""
    from toolcog.messages.augmentation import SolveRequest, ToolSpec

    return SolveRequest(
        task=load(TASKS[task]),
        tools=[ToolSpec(name=TOOLS[t].stem, data=load(TOOLS[t])) for t in tools],
        nsim=NSIM,
        seed=1,
        **extra,
    )


def free_port() -> int:
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return int(sock.getsockname()[1])


def load(path: Path) -> dict[str, Any]:
    return yaml.safe_load(path.read_text())


TIMING_FIELDS = ("elapsed_s", "pushes_checked")  # wall time, and work the solver's caches saved


def comparable(result: dict[str, Any]) -> dict[str, Any]:
    """A solver result without its timing fields, as it reads after a trip through JSON."""
    return {k: v for k, v in json.loads(json.dumps(result)).items() if k not in TIMING_FIELDS}


def reference(request: Any) -> list[dict[str, Any]]:
    """Each tool of ``request`` solved by the planar library itself, here, comparable.

    Straight from ``toolcog.planar``, not through the service's code, so a request field the
    service fails to forward (method, nsim, seed) shows as a difference.
    """
    from toolcog.planar.solve import solve
    from toolcog.planar.task import parse_task
    from toolcog.planar.tool2d import parse_tool

    task = parse_task(request.task)
    return [
        comparable(
            solve(
                task,
                parse_tool(spec.data, spec.name),
                method=request.method,
                nsim=request.nsim,
                seed=request.seed,
            ).to_dict()
        )
        for spec in request.tools
    ]


PROBE = b"probe"


def wait_subscribed(
    probed: Any, key: str, endpoint: str, credentials: Any = None, timeout: float = 20.0
) -> None:
    """Wait until a subscription on ``key`` gets what the router routes to it.

    Publishes PROBE on ``key`` from a session of its own (a session's own samples never
    leave it, and it logs in with ``credentials``, which must allow the put) until
    ``probed()`` says the subscriber saw one; the subscriber must set that on PROBE and
    otherwise ignore probes.
    """
    from toolcog_services.zenoh_bus import ZenohBus

    prober = ZenohBus.connect([endpoint], credentials)
    try:
        deadline = time.monotonic() + timeout
        while not probed():
            if time.monotonic() > deadline:
                raise AssertionError(f"no sample on {key} reached the subscriber in {timeout} s")
            prober.publish(key, PROBE)
            time.sleep(0.05)
    finally:
        prober.close()


class Recorder:
    """Every sample on a key, decoded later; returns once the router routes the key to it."""

    def __init__(self, bus: Any, key: str, stack: Stack) -> None:
        self.samples: list[bytes] = []
        self._lock = threading.Lock()
        self._probed = threading.Event()
        bus.subscribe(key, self._on_sample)
        wait_subscribed(self._probed.is_set, key, stack.endpoint, stack.credentials("service"))

    def _on_sample(self, key: str, payload: bytes) -> None:
        if payload == PROBE:
            self._probed.set()
            return
        with self._lock:
            self.samples.append(payload)

    def wait(self, n: int, timeout: float = 30.0) -> list[bytes]:
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            with self._lock:
                if len(self.samples) >= n:
                    return list(self.samples)
            time.sleep(0.02)
        raise AssertionError(f"{len(self.samples)} samples arrived, expected {n}")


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
    from toolcog_services.run_dir import pid_alive as alive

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

    def credentials(self, user: str = "client") -> Any:
        """The credentials ``toolcog up`` made for ``user`` (service, client)."""
        from toolcog_services.access import access_folder, credentials_file, read_credentials

        return read_credentials(credentials_file(access_folder(self.run_dir), user))

    def connect(self, user: str = "client") -> Any:
        """A bus logged in to this stack as ``user``."""
        from toolcog_services.zenoh_bus import ZenohBus

        return ZenohBus.connect([self.endpoint], self.credentials(user))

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


def write_stack(
    path: Path,
    instances: int = 1,
    *,
    env: dict[str, str] | None = None,
    users: dict[str, str] | None = None,
    **restart: Any,
) -> Path:
    """The shipped stack file's augmentation service alone, with ``instances``, extra service
    ``env``, access ``users`` and restart options changed."""
    data = load(ROOT / "config" / "stack.yaml")
    service = data["services"]["augmentation"]
    data["services"] = {"augmentation": service}  # the planar runtime alone: no simulator
    service["instances"] = instances
    service["env"].update(env or {})
    data["access"]["users"] = users or {}
    service["restart"].update({"backoff_s": 0.2, **restart})
    path.write_text(yaml.safe_dump(data))
    return path
