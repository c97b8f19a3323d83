"""``python -m services.augmentation``: one augmentation instance, until SIGTERM/SIGINT."""

from __future__ import annotations

import sys

from services.runtime import endpoints, exit_with_supervisor, service_arguments, stop_event


def main(argv: list[str] | None = None) -> int:
    exit_with_supervisor()
    parser = service_arguments("Augmentation service: planar problems in, plans out.")
    parser.add_argument(
        "--part-timeout", type=float, default=600.0, help="wait for another instance's share [s]"
    )
    args = parser.parse_args(argv)
    stop = stop_event()

    from services.augmentation.service import AugmentationService
    from services.zenoh_bus import ZenohBus
    from toolcog.errors import ToolcogError
    from toolcog.messages import Keys

    try:
        keys = Keys(args.namespace)
        bus = ZenohBus.connect(endpoints(args))
    except ToolcogError as error:
        print(f"augmentation: error: {error}", file=sys.stderr)
        return 2
    service = AugmentationService(bus, keys, args.instance, part_timeout_s=args.part_timeout)
    service.start()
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
