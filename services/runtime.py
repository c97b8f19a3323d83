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

ENV_CONNECT = "TOOLCOG_CONNECT"
ENV_NAMESPACE = "TOOLCOG_NAMESPACE"
ENV_INSTANCE = "TOOLCOG_INSTANCE"
ENV_SUPERVISOR_PID = "TOOLCOG_SUPERVISOR_PID"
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


def stop_event() -> threading.Event:
    """An event set on SIGTERM or SIGINT (call from the main thread)."""
    event = threading.Event()

    def on_signal(signum: int, frame: object) -> None:
        event.set()

    signal.signal(signal.SIGTERM, on_signal)
    signal.signal(signal.SIGINT, on_signal)
    return event
