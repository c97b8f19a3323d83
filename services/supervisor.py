"""The supervisor: the stack's Zenoh router, and the parent of every service process.

``python -m toolcog_services.supervisor --config config/stack.yaml --run-dir .toolcog-run``
runs in the foreground until SIGTERM or SIGINT (``toolcog up`` starts it in the
background). It opens the router, starts each service instance as its own process, waits
for each liveliness token, restarts a process that dies (exponential backoff, a limit),
keeps ``state.json`` up to date, and on a signal stops the services first, then the router.
"""

from __future__ import annotations

import argparse
import contextlib
import os
import signal
import subprocess
import sys
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO, Any

from toolcog.errors import ConfigError, ToolcogError
from toolcog.messages import Keys
from toolcog_services.access import STACK_USERS, AccessFiles, access_folder, prepare_access
from toolcog_services.bus import Closeable
from toolcog_services.run_dir import RunDir
from toolcog_services.runtime import (
    ENV_CONNECT,
    ENV_CREDENTIALS,
    ENV_INSTANCE,
    ENV_NAMESPACE,
    ENV_SUPERVISOR_PID,
)
from toolcog_services.stack_config import ServiceConfig, StackConfig, load_stack

ALREADY_RUNNING_EXIT = 3
PROJECT_ROOT = Path(__file__).resolve().parent.parent
ORPHAN_GUARD = Path(__file__).resolve().parent / "orphan_guard.py"
POLL_S = 0.05


def exited(pid: int) -> bool:
    """Whether child ``pid`` has exited, without reaping it (its PID stays taken)."""
    try:
        return os.waitid(os.P_PID, pid, os.WEXITED | os.WNOHANG | os.WNOWAIT) is not None
    except ChildProcessError:
        return True


def signal_group(group: int, signum: int) -> None:
    """Send ``signum`` to process group ``group``; nothing if the group is gone."""
    with contextlib.suppress(ProcessLookupError):
        os.killpg(group, signum)


def local_endpoint(listen: str) -> str:
    """The endpoint a process on this machine connects to, for a router listening on ``listen``."""
    for wildcard in ("0.0.0.0", "[::]"):
        listen = listen.replace(f"/{wildcard}:", "/127.0.0.1:")
    return listen


@dataclass
class Child:
    """One service instance and its history."""

    service: str
    instance: str
    config: ServiceConfig
    process: subprocess.Popen[bytes] | None = None
    state: str = "pending"  # pending, starting, running, backoff, failed, stopped
    starts: int = 0
    restarts: int = 0  # in all
    streak: int = 0  # restarts since the last long enough run: what the limit counts
    started_at: float = 0.0
    due_at: float = 0.0
    last_exit: int | None = None
    alive: bool = False
    ever_alive: bool = False
    log: IO[bytes] | None = field(default=None, repr=False)

    @property
    def pid(self) -> int | None:
        return None if self.process is None else self.process.pid


class Supervisor:
    """Runs one stack until ``request_stop``."""

    def __init__(self, config: StackConfig, run_dir: RunDir, *, config_path: str = "") -> None:
        self.config = config
        self.run_dir = run_dir
        self.config_path = config_path
        self.keys = Keys(config.namespace)
        self.connect = local_endpoint(config.zenoh.listen[0])
        self.children = [
            Child(name, name if svc.instances == 1 else f"{name}-{i}", svc)
            for name, svc in config.services.items()
            for i in range(svc.instances)
        ]
        self._alive: set[str] = set()
        self._alive_lock = threading.Lock()
        self._alive_changed = threading.Event()
        self._stop = threading.Event()
        self._ready = False
        self._started = time.time()
        self._last_state: dict[str, Any] | None = None
        self.access: AccessFiles | None = None

    def request_stop(self, *_: object) -> None:
        self._stop.set()

    # -- processes -------------------------------------------------------------------------

    def _environment(self, child: Child) -> dict[str, str]:
        env = dict(os.environ)
        env.update(child.config.env)
        env.update(
            {
                ENV_CONNECT: self.connect,
                ENV_NAMESPACE: self.config.namespace,
                ENV_INSTANCE: child.instance,
                ENV_SUPERVISOR_PID: str(os.getpid()),
                "PYTHONUNBUFFERED": "1",
            }
        )
        if self.access is not None:
            env[ENV_CREDENTIALS] = str(self.access.credentials_path("service"))
        return env

    def _spawn(self, child: Child) -> None:
        command = list(child.config.command)
        if command[0] == "python":
            command[0] = sys.executable
        # through the guard: the service dies with this process, whatever its signal handlers
        command = [sys.executable, "-I", "-S", str(ORPHAN_GUARD), str(os.getpid()), *command]
        if child.log is None:
            child.log = open(self.run_dir.log_dir / f"{child.instance}.log", "ab")  # noqa: SIM115
        try:
            child.process = subprocess.Popen(
                command,
                env=self._environment(child),
                stdin=subprocess.DEVNULL,
                stdout=child.log,
                stderr=subprocess.STDOUT,
                # its own session and process group: terminal signals reach the supervisor
                # only, and stopping the group stops whatever the service started too
                start_new_session=True,
            )
        except OSError as error:
            self._log(f"cannot start {child.instance}: {error}")
            child.process = None
            child.last_exit = -1
            self._after_exit(child, time.monotonic())
            return
        child.starts += 1
        child.state = "starting"
        child.started_at = time.monotonic()
        self._log(f"started {child.instance} (pid {child.process.pid})")

    def _after_exit(self, child: Child, now: float) -> None:
        """Decide, after ``child`` exited, whether and when it starts again."""
        policy = child.config.restart
        failed = child.last_exit != 0
        if policy.policy == "never" or (policy.policy == "on-failure" and not failed):
            child.state = "stopped" if not failed else "failed"
            return
        if child.streak >= policy.max_restarts:
            child.state = "failed"
            self._log(f"{child.instance}: gave up after {child.streak} restarts in a row")
            return
        delay = min(policy.backoff_s * 2**child.streak, policy.backoff_max_s)
        child.restarts += 1
        child.streak += 1
        child.state = "backoff"
        child.due_at = now + delay
        self._log(f"{child.instance}: exit {child.last_exit}, restart in {delay:.2f} s")

    def _check(self, child: Child, now: float) -> None:
        alive_key = self.keys.alive(child.service, child.instance)
        with self._alive_lock:
            child.alive = alive_key in self._alive
        if child.state == "backoff" and now >= child.due_at:
            self._spawn(child)
            return
        if child.process is None or child.state not in ("starting", "running"):
            return
        if child.process.returncode is not None or exited(child.process.pid):
            child.last_exit = self._reap(child)
            child.process = None
            child.alive = False
            self._after_exit(child, now)
            return
        if child.state == "starting" and child.alive:
            child.state = "running"
            child.ever_alive = True
            self._log(f"{child.instance} is alive")
        elif child.state == "starting" and now - child.started_at > child.config.ready_timeout_s:
            self._log(
                f"{child.instance}: no liveliness token after {child.config.ready_timeout_s} s"
            )
            self._terminate([child])
        reset = child.config.restart.reset_after_s
        if child.state == "running" and child.streak and now - child.started_at > reset:
            child.streak = 0

    def _terminate(self, children: list[Child]) -> None:
        """SIGTERM each child's process group, wait, SIGKILL what is left, reap every one."""
        running = [c for c in children if c.process is not None and not exited(c.process.pid)]
        for child in running:
            assert child.process is not None
            signal_group(child.process.pid, signal.SIGTERM)
        deadline = time.monotonic() + self.config.supervisor.stop_timeout_s
        while time.monotonic() < deadline and not all(
            exited(c.process.pid) for c in running if c.process is not None
        ):
            time.sleep(0.02)
        for child in running:
            assert child.process is not None
            if not exited(child.process.pid):
                self._log(f"{child.instance} ignored SIGTERM: SIGKILL")
            self._reap(child)

    def _reap(self, child: Child) -> int:
        """Kill what is left of ``child``'s process group, then collect its exit status."""
        assert child.process is not None
        if child.process.returncode is not None:  # reaped already
            return child.process.returncode
        # Before the wait: an unreaped leader keeps its PID, so the group id is still ours.
        signal_group(child.process.pid, signal.SIGKILL)
        return child.process.wait()

    # -- state -----------------------------------------------------------------------------

    def _on_alive(self, key: str, alive: bool) -> None:
        with self._alive_lock:
            if alive:
                self._alive.add(key)
            else:
                self._alive.discard(key)
        self._alive_changed.set()

    def state(self) -> dict[str, Any]:
        return {
            "pid": os.getpid(),
            "started_s": self._started,
            "ready": self._ready,
            "stopping": self._stop.is_set(),
            "namespace": self.config.namespace,
            "listen": list(self.config.zenoh.listen),
            "connect": self.connect,
            "config": self.config_path,
            "access": None if self.access is None else str(self.access.folder),
            "services": [
                {
                    "service": c.service,
                    "instance": c.instance,
                    "pid": c.pid,
                    "state": c.state,
                    "alive": c.alive,
                    "starts": c.starts,
                    "restarts": c.restarts,
                    "last_exit": c.last_exit,
                    "log": str(self.run_dir.log_dir / f"{c.instance}.log"),
                    "keys": c.config.keys.model_dump(),
                }
                for c in self.children
            ],
        }

    def _write_state(self) -> None:
        state = self.state()
        comparable = {k: v for k, v in state.items() if k != "started_s"}
        if comparable != self._last_state:
            self.run_dir.write_state(state)
            self._last_state = comparable

    def _log(self, text: str) -> None:
        stamp = time.strftime("%H:%M:%S")
        print(f"{stamp} supervisor: {text}", file=sys.stderr, flush=True)

    # -- main loop -------------------------------------------------------------------------

    def run(self) -> int:
        """Serve until a stop is requested; returns the exit status."""
        from toolcog_services.zenoh_bus import ZenohBus, open_session, router_config

        self.run_dir.create()
        lock = self.run_dir.try_lock()
        if lock is None:
            self._log(
                f"a stack already runs in {self.run_dir.path} (pid {self.run_dir.supervisor_pid()})"
            )
            return ALREADY_RUNNING_EXIT
        try:
            self.run_dir.pid_path.write_text(f"{os.getpid()}\n")
            if self.config.access.enabled:
                self.access = prepare_access(
                    access_folder(self.run_dir.path),
                    self.config.namespace,
                    {**STACK_USERS, **self.config.access.users},
                )
            session = open_session(
                router_config(
                    list(self.config.zenoh.listen),
                    multicast_scouting=self.config.zenoh.multicast_scouting,
                    dictionary=None if self.access is None else self.access.dictionary,
                    acl=None if self.access is None else self.access.acl,
                ),
                f"router cannot listen on {self.config.zenoh.listen}",
            )
            bus = ZenohBus(session)
            watch: Closeable = bus.watch_alive(self.keys.alive_pattern(), self._on_alive)
            self._log(f"router listening on {self.config.zenoh.listen}")
            try:
                self._loop()
            finally:
                self._stop.set()
                self._write_state()
                self._terminate(self.children)
                for child in self.children:
                    if child.log is not None:
                        child.log.close()
                watch.close()
                bus.close()
                self._log("stopped")
        finally:
            self.run_dir.clear()
            os.close(lock)
        return 0

    def _loop(self) -> None:
        for child in self.children:
            self._spawn(child)
        while not self._stop.is_set():
            now = time.monotonic()
            for child in self.children:
                self._check(child, now)
            if not self._ready and all(c.ever_alive for c in self.children):
                self._ready = True
                self._log("all services alive")
            self._write_state()
            self._alive_changed.wait(POLL_S)
            self._alive_changed.clear()


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description="Run the toolcog stack in the foreground.")
    parser.add_argument("--config", default="config/stack.yaml", help="stack file")
    parser.add_argument("--run-dir", required=True, help="run directory (lock, state, logs)")
    parser.add_argument("--listen", action="append", help="router endpoint(s), overriding the file")
    parser.add_argument("--namespace", help="key namespace, overriding the file")
    args = parser.parse_args(argv)
    try:
        config = configure(load_stack(args.config), listen=args.listen, namespace=args.namespace)
        supervisor = Supervisor(config, RunDir(args.run_dir), config_path=str(args.config))
        signal.signal(signal.SIGTERM, supervisor.request_stop)
        signal.signal(signal.SIGINT, supervisor.request_stop)
        return supervisor.run()
    except ToolcogError as error:
        print(f"supervisor: error: {error}", file=sys.stderr)
        return 2


def configure(
    config: StackConfig, *, listen: list[str] | None = None, namespace: str | None = None
) -> StackConfig:
    """``config`` with the command line's overrides applied."""
    update: dict[str, Any] = {}
    if listen:
        update["zenoh"] = config.zenoh.model_copy(update={"listen": list(listen)})
    if namespace:
        Keys(namespace)
        update["namespace"] = namespace
    if not config.services:
        raise ConfigError("the stack declares no services")
    return config.model_copy(update=update)


if __name__ == "__main__":
    sys.exit(main())
