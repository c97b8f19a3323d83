"""The run directory of a stack: lock, PID file, state file and logs.

Default ``.toolcog-run/`` under the current directory, or ``$TOOLCOG_RUN_DIR``. The
supervisor holds an exclusive ``flock`` on ``lock`` for its whole life, so a second
``toolcog up`` finds it held (also after a crash: the kernel drops a dead process's lock).
"""

from __future__ import annotations

import fcntl
import json
import os
from pathlib import Path
from typing import Any

from toolcog.errors import ConfigError

ENV_RUN_DIR = "TOOLCOG_RUN_DIR"
DEFAULT_RUN_DIR = ".toolcog-run"


def default_run_dir() -> Path:
    return Path(os.environ.get(ENV_RUN_DIR) or DEFAULT_RUN_DIR)


class RunDir:
    """Paths and state of one run directory."""

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path).resolve()

    @property
    def lock_path(self) -> Path:
        return self.path / "lock"

    @property
    def pid_path(self) -> Path:
        return self.path / "supervisor.pid"

    @property
    def state_path(self) -> Path:
        return self.path / "state.json"

    @property
    def log_dir(self) -> Path:
        return self.path / "logs"

    @property
    def supervisor_log(self) -> Path:
        return self.path / "supervisor.log"

    def create(self) -> None:
        """Make the folders, or raise ConfigError (one line) when the run folder cannot be."""
        if self.path.exists() and not self.path.is_dir():
            raise ConfigError(f"run folder {self.path}: exists and is not a folder")
        try:
            self.log_dir.mkdir(parents=True, exist_ok=True)
        except OSError as error:
            raise ConfigError(
                f"run folder {self.path}: cannot write there ({error.strerror})"
            ) from None

    def try_lock(self) -> int | None:
        """An open descriptor holding the lock, or None if another process holds it."""
        self.create()
        fd = os.open(self.lock_path, os.O_RDWR | os.O_CREAT, 0o644)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            os.close(fd)
            return None
        return fd

    def is_locked(self) -> bool:
        """Whether a live supervisor holds this run directory."""
        if not self.lock_path.exists():
            return False
        fd = self.try_lock()
        if fd is None:
            return True
        os.close(fd)
        return False

    def supervisor_pid(self) -> int | None:
        try:
            return int(self.pid_path.read_text().strip())
        except (OSError, ValueError):
            return None

    def write_state(self, state: dict[str, Any]) -> None:
        """Replace the state file atomically, so a reader never sees half of it."""
        tmp = self.state_path.with_suffix(".tmp")
        tmp.write_text(json.dumps(state, indent=1))
        os.replace(tmp, self.state_path)

    def read_state(self) -> dict[str, Any] | None:
        try:
            data = json.loads(self.state_path.read_text())
        except (OSError, ValueError):
            return None
        return data if isinstance(data, dict) else None

    def clear(self) -> None:
        """Remove the PID and state files (the lock file stays: it is harmless)."""
        for path in (self.pid_path, self.state_path):
            path.unlink(missing_ok=True)


def pid_alive(pid: int) -> bool:
    """Whether ``pid`` is a running (not zombie) process."""
    try:
        with open(f"/proc/{pid}/stat") as stat:
            fields = stat.read().rsplit(")", 1)[1].split()
    except OSError:
        return False
    return fields[0] != "Z"


def started_by(pid: int, supervisor_pid: int) -> bool:
    """Whether ``pid`` is a service a supervisor of pid ``supervisor_pid`` started.

    Checked through the process environment, so a PID reused by an unrelated program is
    never taken for a service.
    """
    try:
        environ = Path(f"/proc/{pid}/environ").read_bytes()
    except OSError:
        return False
    return f"TOOLCOG_SUPERVISOR_PID={supervisor_pid}".encode() in environ.split(b"\0")


def process_group(pid: int) -> int | None:
    """The process group of ``pid``, or None if it is gone."""
    try:
        return os.getpgid(pid)
    except ProcessLookupError:
        return None


def leftovers(supervisor_pid: int, groups: list[int]) -> list[int]:
    """Live processes of a dead supervisor's services: in one of their process ``groups``
    (each service leads its own) and started by it, the services' own children included."""
    wanted = set(groups)
    found = []
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        pid = int(entry.name)
        if process_group(pid) in wanted and pid_alive(pid) and started_by(pid, supervisor_pid):
            found.append(pid)
    return sorted(found)
