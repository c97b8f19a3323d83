"""``python -m toolcog_services.augmentation``: one augmentation instance, until SIGTERM/SIGINT."""

from __future__ import annotations

import sys

from toolcog_services.runtime import endpoints, service_arguments, stop_event


def main(argv: list[str] | None = None) -> int:
    parser = service_arguments("Augmentation service: planar problems in, plans out.")
    parser.add_argument(
        "--part-timeout", type=float, default=600.0, help="wait for another instance's share [s]"
    )
    parser.add_argument(
        "--name-wait",
        type=float,
        default=3.0,
        help="wait for a live instance of the same name to vanish before refusing [s]",
    )
    args = parser.parse_args(argv)
    stop = stop_event()

    from toolcog.errors import ToolcogError
    from toolcog.messages import Keys
    from toolcog_services.augmentation.service import AugmentationService
    from toolcog_services.zenoh_bus import ZenohBus

    try:
        keys = Keys(args.namespace)
        bus = ZenohBus.connect(endpoints(args))
    except ToolcogError as error:
        print(f"augmentation: error: {error}", file=sys.stderr)
        return 2
    service = AugmentationService(
        bus, keys, args.instance, part_timeout_s=args.part_timeout, name_free_wait_s=args.name_wait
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
