"""``python -m toolcog_services.sim``: the sim service, until SIGTERM/SIGINT.

Every option defaults to its environment variable, which ``config/stack.yaml`` can set.
"""

from __future__ import annotations

import argparse
import os
import sys
from collections.abc import Callable

from toolcog.errors import ConfigError
from toolcog_services.node import ServiceNode, run_service


def camera_size(text: str) -> tuple[int, int]:
    """``WIDTHxHEIGHT`` [px], e.g. ``640x480``."""
    try:
        width, height = (int(v) for v in text.lower().split("x"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"camera size {text!r} is not WIDTHxHEIGHT") from None
    if not (16 <= width <= 4096 and 16 <= height <= 4096):
        raise argparse.ArgumentTypeError(f"camera size {text!r}: 16 to 4096 px each way")
    return width, height


def camera_rates(text: str) -> dict[str, float]:
    """``NAME=HZ,NAME=HZ``, e.g. ``table=1,rack=0.2``."""
    rates: dict[str, float] = {}
    for item in (i.strip() for i in text.split(",")):
        if not item:
            continue
        name, sep, value = item.partition("=")
        try:
            rates[name.strip()] = float(value)
        except ValueError:
            raise argparse.ArgumentTypeError(f"camera rate {item!r} is not NAME=HZ") from None
        if not sep or not name.strip():
            raise argparse.ArgumentTypeError(f"camera rate {item!r} is not NAME=HZ")
    return rates


OPTIONS: dict[str, tuple[str, Callable[[str], object], str, str]] = {
    # dest: (environment variable, type, default, help)
    "robot": ("TOOLCOG_SIM_ROBOT", str, "olivia", "robot configuration of scenes that name none"),
    "camera_size": ("TOOLCOG_SIM_CAMERA_SIZE", camera_size, "640x480", "camera images, WxH [px]"),
    "step_hz": (
        "TOOLCOG_SIM_STEP_HZ",
        float,
        "50",
        "idle physics ticks per second, real time (0: the world stands still between commands)",
    ),
    "joint_hz": ("TOOLCOG_SIM_JOINT_HZ", float, "20", "joint states per simulated second"),
    "camera_hz": (
        "TOOLCOG_SIM_CAMERA_HZ",
        float,
        "0.5",
        "frames of each camera per simulated second (0: only after loads and commands)",
    ),
    "camera_rates": (
        "TOOLCOG_SIM_CAMERA_RATES",
        camera_rates,
        "",
        "per-camera rates overriding --camera-hz, NAME=HZ,... (e.g. table=1,rack=0.2)",
    ),
    "settle_s": (
        "TOOLCOG_SIM_SETTLE_S",
        float,
        "0.1",
        "a command's frames wait this long for the next command [s]",
    ),
}


def add_arguments(parser: argparse.ArgumentParser) -> None:
    for dest, (env, kind, default, text) in OPTIONS.items():
        parser.add_argument(
            "--" + dest.replace("_", "-"),
            dest=dest,
            type=kind,
            default=os.environ.get(env, default),
            help=f"{text} (env {env}, default {default or 'none'})",
        )


def build(args: argparse.Namespace, node: ServiceNode) -> Callable[[], None]:
    from toolcog_services.sim.service import SimRates, SimService

    # a default from the environment comes as a string; argparse converts it too
    rates = SimRates(
        step_hz=args.step_hz,
        joint_hz=args.joint_hz,
        camera_hz=args.camera_hz,
        camera_rates=args.camera_rates,
        settle_s=args.settle_s,
    )
    if not args.robot:
        raise ConfigError("sim: --robot names no robot configuration")
    service = SimService(node, rates, robot=args.robot, camera_size=args.camera_size)
    service.declare()
    service.start()
    return service.stop


def main(argv: list[str] | None = None) -> int:
    return run_service(
        "sim",
        "Sim service: the SAPIEN world of a tool-use scene, its cameras and its robot.",
        build,
        add_arguments,
        argv,
    )


if __name__ == "__main__":
    sys.exit(main())
