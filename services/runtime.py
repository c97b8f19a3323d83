"""What every service process does around its loop: options, parent binding, signals."""

from __future__ import annotations

import argparse
import ctypes
import os
import re
import signal
import socket
import sys
import threading

ENV_CONNECT = "TOOLCOG_CONNECT"
ENV_NAMESPACE = "TOOLCOG_NAMESPACE"
ENV_INSTANCE = "TOOLCOG_INSTANCE"
ENV_SUPERVISOR_PID = "TOOLCOG_SUPERVISOR_PID"
DEFAULT_ENDPOINT = "tcp/127.0.0.1:17447"
_PR_SET_PDEATHSIG = 1


def service_arguments(description: str) -> argparse.ArgumentParser:
    """The options every service takes; each defaults to its environment variable."""
    parser = argparse.ArgumentParser(description=description)
    parser.add_argument(
        "--connect",
        action="append",
        help=f"router endpoint(s) to connect to (env {ENV_CONNECT}, comma-separated; "
        f"default {DEFAULT_ENDPOINT})",
    )
    parser.add_argument(
        "--namespace", default=os.environ.get(ENV_NAMESPACE, "default"), help="key namespace"
    )
    parser.add_argument(
        "--instance",
        default=os.environ.get(ENV_INSTANCE) or default_instance(),
        help="instance id, unique among the live instances of this service",
    )
    return parser


def endpoints(args: argparse.Namespace) -> list[str]:
    """Router endpoints from ``--connect``, else the environment, else the default."""
    if args.connect:
        return list(args.connect)
    env = os.environ.get(ENV_CONNECT, "")
    return [e.strip() for e in env.split(",") if e.strip()] or [DEFAULT_ENDPOINT]


def default_instance() -> str:
    """``<host>-<pid>``, reduced to characters a key chunk allows."""
    host = re.sub(r"[^A-Za-z0-9_.\-]", "-", socket.gethostname()) or "host"
    return f"{host}-{os.getpid()}"


def exit_with_supervisor() -> None:
    """If started by a supervisor, get SIGTERM when it dies, so no service outlives it."""
    supervisor = os.environ.get(ENV_SUPERVISOR_PID)
    if not supervisor or not sys.platform.startswith("linux"):
        return
    libc = ctypes.CDLL(None, use_errno=True)
    libc.prctl(_PR_SET_PDEATHSIG, signal.SIGTERM, 0, 0, 0)
    if os.getppid() != int(supervisor):  # it died before prctl took effect
        sys.exit(0)


def stop_event() -> threading.Event:
    """An event set on SIGTERM or SIGINT (call from the main thread)."""
    event = threading.Event()

    def on_signal(signum: int, frame: object) -> None:
        event.set()

    signal.signal(signal.SIGTERM, on_signal)
    signal.signal(signal.SIGINT, on_signal)
    return event
