"""What every service process does around its loop: options and signals.

Binding a service to its supervisor's life is not the service's job: the supervisor starts
each one through ``toolcog_services.orphan_guard``, so a service need not cooperate (see there).
"""

from __future__ import annotations

import argparse
import os
import re
import signal
import socket
import threading

from toolcog_services.access import Credentials, read_credentials

ENV_CONNECT = "TOOLCOG_CONNECT"
ENV_NAMESPACE = "TOOLCOG_NAMESPACE"
ENV_INSTANCE = "TOOLCOG_INSTANCE"
ENV_SUPERVISOR_PID = "TOOLCOG_SUPERVISOR_PID"
ENV_CREDENTIALS = "TOOLCOG_CREDENTIALS"
DEFAULT_ENDPOINT = "tcp/127.0.0.1:17447"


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
    parser.add_argument(
        "--credentials",
        default=os.environ.get(ENV_CREDENTIALS) or None,
        help=f"the stack's credentials file, {{user, password}} (env {ENV_CREDENTIALS}); "
        "needed when the router authenticates (see docs/distributed.md)",
    )
    return parser


def endpoints(args: argparse.Namespace) -> list[str]:
    """Router endpoints from ``--connect``, else the environment, else the default."""
    if args.connect:
        return list(args.connect)
    env = os.environ.get(ENV_CONNECT, "")
    return [e.strip() for e in env.split(",") if e.strip()] or [DEFAULT_ENDPOINT]


def credentials(args: argparse.Namespace) -> Credentials | None:
    """The credentials from ``--credentials`` (or its environment variable), if any."""
    return read_credentials(args.credentials) if args.credentials else None


def supervised() -> bool:
    """Whether this process was started by a supervisor (which keeps its instance names)."""
    return bool(os.environ.get(ENV_SUPERVISOR_PID))


def default_instance() -> str:
    """``<host>-<pid>``, reduced to characters a key chunk allows."""
    host = re.sub(r"[^A-Za-z0-9_.\-]", "-", socket.gethostname()) or "host"
    return f"{host}-{os.getpid()}"


def stop_event() -> threading.Event:
    """An event set on SIGTERM or SIGINT (call from the main thread)."""
    event = threading.Event()

    def on_signal(signum: int, frame: object) -> None:
        event.set()

    signal.signal(signal.SIGTERM, on_signal)
    signal.signal(signal.SIGINT, on_signal)
    return event
