"""No process outlives the stack: stubborn services, a killed supervisor, a stale run dir."""

from __future__ import annotations

import os
import signal
import time
from collections.abc import Iterator
from pathlib import Path

import pytest
import yaml
from service_helpers import Stack, free_port, pid_alive, toolcog

from toolcog.errors import ToolcogError
from toolcog_services import control
from toolcog_services.run_dir import RunDir

pytestmark = pytest.mark.slow
STUBBORN = Path(__file__).resolve().parent / "stubborn_service.py"


@pytest.fixture
def stubborn(tmp_path: Path) -> Iterator[tuple[Stack, Path]]:
    """A stack whose one service ignores SIGTERM and has a child; everything killed after."""
    child_file = tmp_path / "child.pid"
    config = {
        "supervisor": {"stop_timeout_s": 0.5},
        "services": {
            "stubborn": {
                "command": ["python", str(STUBBORN)],
                "env": {"STUBBORN_CHILD_FILE": str(child_file)},
                "restart": {"policy": "never"},
            }
        },
    }
    (tmp_path / "stack.yaml").write_text(yaml.safe_dump(config))
    stack = Stack(tmp_path / "run", tmp_path / "stack.yaml", free_port())
    children: list[int] = []
    stack.children = children  # type: ignore[attr-defined]
    yield stack, child_file
    stack.kill_everything()
    for pid in children:
        if pid_alive(pid):
            os.kill(pid, signal.SIGKILL)


def up_with_child(stack: Stack, child_file: Path) -> tuple[int, int]:
    """``toolcog up``; the PIDs of the service and of the child it started."""
    child_file.unlink(missing_ok=True)
    done = stack.up()
    assert done.returncode == 0, done.stderr + done.stdout
    child = int(child_file.read_text())
    stack.children.append(child)  # type: ignore[attr-defined]
    return stack.service_pids()[0], child


def wait_gone(pids: list[int], timeout: float = 20.0) -> list[int]:
    deadline = time.monotonic() + timeout
    while any(pid_alive(p) for p in pids) and time.monotonic() < deadline:
        time.sleep(0.05)
    return [p for p in pids if pid_alive(p)]


def test_down_stops_a_service_ignoring_sigterm_and_its_child(
    stubborn: tuple[Stack, Path],
) -> None:
    stack, child_file = stubborn
    service, child = up_with_child(stack, child_file)
    supervisor = stack.state()["pid"]
    done = toolcog("down", "--run-dir", str(stack.run_dir))
    assert done.returncode == 0, done.stderr
    assert wait_gone([supervisor, service, child], timeout=5) == []


def test_killed_supervisor_takes_a_stubborn_service_along_and_up_cleans_the_rest(
    stubborn: tuple[Stack, Path],
) -> None:
    stack, child_file = stubborn
    service, child = up_with_child(stack, child_file)
    os.kill(stack.state()["pid"], signal.SIGKILL)
    assert wait_gone([service]) == []  # the kernel kills it: it ignores SIGTERM
    assert pid_alive(child)  # orphaned, but in the service's process group
    again = stack.up()
    assert again.returncode == 0, again.stderr
    assert "killed 1 leftover processes of a dead stack" in again.stdout
    assert wait_gone([child], timeout=5) == []


def test_down_while_a_supervisor_starts_says_so(tmp_path: Path) -> None:
    run_dir = RunDir(tmp_path / "run")
    lock = run_dir.try_lock()  # a supervisor that has the lock but no PID file yet
    assert lock is not None
    try:
        with pytest.raises(ToolcogError, match=r"wrote no PID .* may be starting"):
            control.down(run_dir, timeout_s=0.3)
        run_dir.pid_path.write_text("999999999\n")  # and one that is gone already
        with pytest.raises(ToolcogError, match="still held after supervisor 999999999"):
            control.down(run_dir, timeout_s=0.3)
    finally:
        os.close(lock)


def test_up_that_fails_says_why_in_one_line(tmp_path: Path) -> None:
    """A service that dies at start (never restarted): `up` exits 1 with one stderr line
    naming the service and its last log line (this run's, not an earlier run's); `down`
    then leaves nothing."""
    config = {
        "services": {
            "broken": {
                "command": ["python", "-c", "import sys; print('boom: no config'); sys.exit(3)"],
                "restart": {"policy": "never"},
                "ready_timeout_s": 5.0,
            }
        },
    }
    (tmp_path / "stack.yaml").write_text(yaml.safe_dump(config))
    stack = Stack(tmp_path / "run", tmp_path / "stack.yaml", free_port())
    run_dir = RunDir(stack.run_dir)
    try:
        (tmp_path / "run").mkdir()
        (tmp_path / "run" / "supervisor.log").write_text("stale line of an earlier run\n")
        done = stack.up()
        assert done.returncode == 1
        lines = done.stderr.strip().splitlines()
        assert len(lines) == 1, done.stderr
        assert "broken" in lines[0] and "boom: no config" in lines[0], lines[0]
        assert "stale line" not in lines[0] and "toolcog down" in lines[0]
        pid = run_dir.supervisor_pid()
        assert toolcog("down", "--run-dir", str(stack.run_dir)).returncode == 0
        assert pid is None or wait_gone([pid]) == []
        assert not run_dir.is_locked()
    finally:
        stack.kill_everything()
