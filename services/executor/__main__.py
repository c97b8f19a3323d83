"""``python -m toolcog_services.executor``: the executor service, until SIGTERM/SIGINT.

Every option defaults to its environment variable, which ``config/stack.yaml`` can set.
"""

from __future__ import annotations

import argparse
import os
import sys
from collections.abc import Callable

from toolcog_services.node import ServiceNode, run_service


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--sim-timeout",
        type=float,
        default=os.environ.get("TOOLCOG_EXECUTOR_SIM_TIMEOUT", "10"),
        help="longest wait for any answer of the sim [s] (env TOOLCOG_EXECUTOR_SIM_TIMEOUT, "
        "default 10)",
    )
    parser.add_argument(
        "--slowdown",
        type=float,
        default=os.environ.get("TOOLCOG_EXECUTOR_SLOWDOWN", "5"),
        help="a robot command's wait grows by this many seconds per simulated second "
        "(env TOOLCOG_EXECUTOR_SLOWDOWN, default 5)",
    )


def build(args: argparse.Namespace, node: ServiceNode) -> Callable[[], None] | None:
    from toolcog_services.executor.service import ExecutorService, ExecutorTimeouts

    service = ExecutorService(node, ExecutorTimeouts(args.sim_timeout, args.slowdown))
    service.declare()
    return None


def main(argv: list[str] | None = None) -> int:
    return run_service(
        "executor",
        "Executor service: plans (OMPL), times (Ruckig) and checks the task's actions and "
        "runs them on the sim's robot.",
        build,
        add_arguments,
        argv,
    )


if __name__ == "__main__":
    sys.exit(main())
