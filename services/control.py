"""What ``toolcog up``, ``down`` and ``status`` do, from outside the supervisor."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from services.run_dir import RunDir, pid_alive, started_by
from services.supervisor import ALREADY_RUNNING_EXIT, PROJECT_ROOT
from toolcog.errors import ToolcogError


class AlreadyRunning(ToolcogError):
    """A supervisor already holds the run directory."""


@dataclass(frozen=True)
class UpResult:
    ok: bool
    message: str
    state: dict[str, Any] | None


def _tail(path: Path, lines: int = 15) -> str:
    try:
        return "\n".join(path.read_text(errors="replace").splitlines()[-lines:])
    except OSError:
        return ""


def already_running_message(run_dir: RunDir) -> str:
    state = run_dir.read_state() or {}
    pid = run_dir.supervisor_pid()
    return (
        f"a stack is already running in {run_dir.path} (supervisor pid {pid}, router "
        f"{state.get('listen')}); use 'toolcog status' or 'toolcog down'"
    )


def up(
    run_dir: RunDir,
    config_path: str,
    *,
    listen: list[str] | None = None,
    namespace: str | None = None,
    timeout_s: float = 120.0,
) -> UpResult:
    """Start a supervisor in the background; wait until every service is alive."""
    if run_dir.is_locked():
        raise AlreadyRunning(already_running_message(run_dir))
    run_dir.create()
    command = [
        sys.executable,
        "-m",
        "services.supervisor",
        "--config",
        str(Path(config_path).resolve()),
        "--run-dir",
        str(run_dir.path),
    ]
    for endpoint in listen or []:
        command += ["--listen", endpoint]
    if namespace:
        command += ["--namespace", namespace]
    env = dict(os.environ)
    env["PYTHONPATH"] = ":".join(filter(None, [str(PROJECT_ROOT), env.get("PYTHONPATH", "")]))
    run_dir.state_path.unlink(missing_ok=True)
    with open(run_dir.supervisor_log, "ab") as log:
        process = subprocess.Popen(
            command,
            stdin=subprocess.DEVNULL,
            stdout=log,
            stderr=subprocess.STDOUT,
            env=env,
            start_new_session=True,  # outlives this command, away from its terminal
        )
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        code = process.poll()
        if code is not None:
            if code == ALREADY_RUNNING_EXIT:
                raise AlreadyRunning(already_running_message(run_dir))
            return UpResult(
                False,
                f"supervisor exited with status {code}:\n{_tail(run_dir.supervisor_log)}",
                None,
            )
        state = run_dir.read_state()
        if state is not None and state.get("pid") == process.pid:
            if state.get("ready"):
                return UpResult(True, f"stack up in {run_dir.path}", state)
            failed = [
                s["instance"] for s in state["services"] if s["state"] in ("failed", "stopped")
            ]
            if failed:
                logs = "\n".join(_tail(Path(s["log"])) for s in state["services"])
                return UpResult(False, f"services failed to start: {failed}; logs:\n{logs}", state)
        time.sleep(0.05)
    return UpResult(False, f"not every service was alive after {timeout_s} s", run_dir.read_state())


def service_pids(state: dict[str, Any] | None) -> list[int]:
    if not state:
        return []
    return [s["pid"] for s in state.get("services", []) if s.get("pid")]


def down(run_dir: RunDir, *, timeout_s: float = 30.0) -> str:
    """Stop the supervisor (which stops its services first); leave no process behind."""
    state = run_dir.read_state()
    supervisor = run_dir.supervisor_pid() or (state or {}).get("pid")
    if not run_dir.is_locked():
        leftovers = [p for p in service_pids(state) if supervisor and started_by(p, supervisor)]
        for pid in leftovers:  # a supervisor killed by SIGKILL: its services got SIGTERM
            os.kill(pid, signal.SIGKILL)
        run_dir.clear()
        return f"no stack is running in {run_dir.path}" + (
            f" (killed {len(leftovers)} leftover services)" if leftovers else ""
        )
    assert supervisor is not None
    children = [p for p in service_pids(state) if started_by(p, supervisor)]
    os.kill(supervisor, signal.SIGTERM)
    deadline = time.monotonic() + timeout_s
    while run_dir.is_locked() and time.monotonic() < deadline:
        time.sleep(0.05)
    if run_dir.is_locked():
        os.kill(supervisor, signal.SIGKILL)
        for pid in children:
            if pid_alive(pid):
                os.kill(pid, signal.SIGKILL)
    while pid_alive(supervisor) and time.monotonic() < deadline + 5.0:
        time.sleep(0.02)
    left = [p for p in [supervisor, *children] if pid_alive(p)]
    if left:
        raise ToolcogError(f"processes still alive after down: {left}")
    run_dir.clear()
    return f"stack stopped ({len(children)} services and the supervisor)"


def status(run_dir: RunDir) -> dict[str, Any] | None:
    """The supervisor's state with each instance's liveliness, or None if nothing runs."""
    if not run_dir.is_locked():
        return None
    return run_dir.read_state()
