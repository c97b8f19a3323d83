"""What ``toolcog up``, ``down`` and ``status`` do, from outside the supervisor."""

from __future__ import annotations

import contextlib
import os
import signal
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from toolcog.errors import ToolcogError
from toolcog_services.access import Credentials, credentials_file, read_credentials
from toolcog_services.run_dir import RunDir, leftovers, pid_alive, started_by
from toolcog_services.runtime import ENV_CREDENTIALS
from toolcog_services.supervisor import ALREADY_RUNNING_EXIT, signal_group


class AlreadyRunning(ToolcogError):
    """A supervisor already holds the run directory."""


@dataclass(frozen=True)
class UpResult:
    ok: bool
    message: str
    state: dict[str, Any] | None


def _last_line(path: Path, start: int = 0) -> str:
    """The last non-empty line written to ``path`` after byte ``start`` (this run's, not
    an earlier run's appended to the same log), or "" when there is none."""
    try:
        with open(path, "rb") as f:
            f.seek(start)
            text = f.read().decode(errors="replace")
    except OSError:
        return ""
    lines = [line.strip() for line in text.splitlines() if line.strip()]
    return lines[-1] if lines else ""


def _log_size(path: Path) -> int:
    try:
        return path.stat().st_size
    except OSError:
        return 0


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
        "toolcog_services.supervisor",
        "--config",
        str(Path(config_path).resolve()),
        "--run-dir",
        str(run_dir.path),
    ]
    for endpoint in listen or []:
        command += ["--listen", endpoint]
    if namespace:
        command += ["--namespace", namespace]
    stale = clean_stale(run_dir)  # before the state that names them goes
    log_start = _log_size(run_dir.supervisor_log)
    with open(run_dir.supervisor_log, "ab") as log:
        process = subprocess.Popen(
            command,
            stdin=subprocess.DEVNULL,
            stdout=log,
            stderr=subprocess.STDOUT,
            start_new_session=True,  # outlives this command, away from its terminal
        )
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        code = process.poll()
        if code is not None:
            if code == ALREADY_RUNNING_EXIT:
                raise AlreadyRunning(already_running_message(run_dir))
            last = _last_line(run_dir.supervisor_log, log_start) or "no output"
            return UpResult(
                False,
                f"supervisor exited with status {code}: {last} (log: {run_dir.supervisor_log})",
                None,
            )
        state = run_dir.read_state()
        if state is not None and state.get("pid") == process.pid:
            if state.get("ready"):
                return UpResult(True, f"stack up in {run_dir.path}{stale}", state)
            failed = [
                s["instance"] for s in state["services"] if s["state"] in ("failed", "stopped")
            ]
            if failed:
                why = "; ".join(
                    f"{s['instance']}: {_last_line(Path(s['log'])) or 'no output'}"
                    for s in state["services"]
                    if s["instance"] in failed
                )
                return UpResult(
                    False, f"services failed to start: {why} (logs in {run_dir.path})", state
                )
        time.sleep(0.05)
    return UpResult(False, f"not every service was alive after {timeout_s} s", run_dir.read_state())


def service_pids(state: dict[str, Any] | None) -> list[int]:
    if not state:
        return []
    return [s["pid"] for s in state.get("services", []) if s.get("pid")]


def kill_leftovers(run_dir: RunDir) -> int:
    """SIGKILL what a dead supervisor's services left running; how many processes."""
    state = run_dir.read_state()
    supervisor = run_dir.supervisor_pid() or (state or {}).get("pid")
    if not supervisor:
        return 0
    found = leftovers(supervisor, service_pids(state))
    for pid in found:
        with contextlib.suppress(ProcessLookupError):
            os.kill(pid, signal.SIGKILL)
    return len(found)


def clean_stale(run_dir: RunDir) -> str:
    """With no supervisor holding ``run_dir``: kill leftovers, clear its files; a note on it."""
    killed = kill_leftovers(run_dir)
    run_dir.clear()
    return f" (killed {killed} leftover processes of a dead stack)" if killed else ""


def _wait_for_pid(run_dir: RunDir, timeout_s: float) -> int | None:
    """The supervisor's PID; a starting one holds the lock a moment before writing it."""
    deadline = time.monotonic() + timeout_s
    while (pid := run_dir.supervisor_pid()) is None and run_dir.is_locked():
        if time.monotonic() >= deadline:
            return None
        time.sleep(0.05)
    return pid


def _signal(pid: int, signum: int) -> None:
    with contextlib.suppress(ProcessLookupError):  # it exited meanwhile: what down wants anyway
        os.kill(pid, signum)


def down(run_dir: RunDir, *, timeout_s: float = 30.0) -> str:
    """Stop the supervisor (which stops its services first); leave no process behind."""
    if not run_dir.is_locked():
        return f"no stack is running in {run_dir.path}" + clean_stale(run_dir)
    supervisor = _wait_for_pid(run_dir, min(timeout_s, 5.0))
    if supervisor is None:
        if not run_dir.is_locked():
            return f"no stack is running in {run_dir.path}" + clean_stale(run_dir)
        raise ToolcogError(
            f"a supervisor holds {run_dir.lock_path} but wrote no PID to {run_dir.pid_path}: "
            "it may be starting; run 'toolcog down' again in a moment"
        )
    state = run_dir.read_state()
    children = [p for p in service_pids(state) if started_by(p, supervisor)]
    _signal(supervisor, signal.SIGTERM)
    deadline = time.monotonic() + timeout_s
    while run_dir.is_locked() and time.monotonic() < deadline:
        time.sleep(0.05)
    if run_dir.is_locked():
        _signal(supervisor, signal.SIGKILL)
        for pid in children:
            signal_group(pid, signal.SIGKILL)
    while pid_alive(supervisor) and time.monotonic() < deadline + 5.0:
        time.sleep(0.02)
    left = [p for p in [supervisor, *children] if pid_alive(p)]
    if left:
        raise ToolcogError(f"processes still alive after down: {left}")
    if run_dir.is_locked():
        raise ToolcogError(
            f"{run_dir.lock_path} is still held after supervisor {supervisor} was stopped: "
            "another process holds it (see 'fuser' or 'lsof' on it)"
        )
    run_dir.clear()
    return f"stack stopped ({len(children)} services and the supervisor)"


def status(run_dir: RunDir) -> dict[str, Any] | None:
    """The supervisor's state with each instance's liveliness, or None if nothing runs."""
    if not run_dir.is_locked():
        return None
    return run_dir.read_state()


def client_credentials(
    given: str | None, state: dict[str, Any] | None = None
) -> Credentials | None:
    """The credentials a local command logs in with: ``given`` (``--credentials``), else
    ``$TOOLCOG_CREDENTIALS``, else the client file of the stack whose ``state`` is given,
    else none (a stack without access control)."""
    path = given or os.environ.get(ENV_CREDENTIALS)
    if not path and state is not None and state.get("access"):
        path = str(credentials_file(Path(state["access"]), "client"))
    return read_credentials(path) if path else None
