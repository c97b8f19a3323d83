"""``python -m toolcog_services.augmentation``: one augmentation instance, until SIGTERM/SIGINT."""

from __future__ import annotations

import argparse
import os
import sys

from toolcog_services.runtime import (
    credentials,
    endpoints,
    service_arguments,
    stop_event,
    supervised,
)

BOUNDS = {  # RequestBounds field: option, environment variable, type, help
    "max_tools": ("--max-tools", "TOOLCOG_MAX_TOOLS", int, "most tools in one request"),
    "budget_s": (
        "--request-budget",
        "TOOLCOG_REQUEST_BUDGET",
        float,
        "worker time one request may hold [s]",
    ),
    "max_pending": (
        "--max-pending",
        "TOOLCOG_MAX_PENDING",
        int,
        "requests taken in at once; more are refused as busy",
    ),
    "workers": ("--workers", "TOOLCOG_WORKERS", int, "tools solved at the same time"),
}


def bounds_arguments(parser: argparse.ArgumentParser) -> None:
    """How much one request may ask (``RequestBounds``, whose defaults apply); each option
    defaults to its environment variable, which ``config/stack.yaml`` can set."""
    for field, (option, env, kind, text) in BOUNDS.items():
        # a string default goes through ``type`` too, so a bad variable is a usage error
        parser.add_argument(
            option, dest=field, type=kind, default=os.environ.get(env), help=f"{text} (env {env})"
        )


def main(argv: list[str] | None = None) -> int:
    parser = service_arguments(
        "Augmentation service: planar problems and full-robot tool choices in, plans out."
    )
    parser.add_argument(
        "--part-timeout", type=float, default=600.0, help="wait for another instance's share [s]"
    )
    parser.add_argument(
        "--name-wait",
        type=float,
        default=3.0,
        help="wait for a live instance of the same name to vanish before refusing [s]",
    )
    bounds_arguments(parser)
    args = parser.parse_args(argv)
    stop = stop_event()

    from toolcog.errors import ToolcogError
    from toolcog.messages import Keys
    from toolcog_services.augmentation.service import AugmentationService, RequestBounds
    from toolcog_services.zenoh_bus import ZenohBus

    try:
        given = {field: getattr(args, field) for field in BOUNDS}
        bounds = RequestBounds(**{k: v for k, v in given.items() if v is not None})
        keys = Keys(args.namespace)
        bus = ZenohBus.connect(endpoints(args), credentials(args))
    except (ToolcogError, ValueError) as error:
        print(f"augmentation: error: {error}", file=sys.stderr)
        return 2
    service = AugmentationService(
        bus,
        keys,
        args.instance,
        part_timeout_s=args.part_timeout,
        name_free_wait_s=args.name_wait,
        check_name=not supervised(),  # the supervisor's record decides for its own instances
        bounds=bounds,
    )
    try:
        service.start()
    except ToolcogError as error:
        print(f"augmentation: error: {error}", file=sys.stderr)
        service.stop()
        bus.close()
        return 2
    print(f"augmentation[{args.instance}]: serving {keys.augmentation_solve}", file=sys.stderr)
    try:
        while not stop.wait(0.5):
            pass
    finally:
        service.stop()
        bus.close()
    return 0


if __name__ == "__main__":
    sys.exit(main())
