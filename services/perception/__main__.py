"""``python -m toolcog_services.perception``: the perception service, until SIGTERM/SIGINT.

``--templates`` (env ``TOOLCOG_PERCEPTION_TEMPLATES``, which ``config/stack.yaml`` can set):
the functionality templates, learnt ones (read from the template cache, ``TOOLCOG_CACHE``:
run ``toolcog learn`` or ``toolcog task`` first), the synthetic examples, or both.
"""

from __future__ import annotations

import argparse
import os
import sys
from collections.abc import Callable

from toolcog_services.node import ServiceNode, run_service

ENV_TEMPLATES = "TOOLCOG_PERCEPTION_TEMPLATES"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from toolcog.tooluse.motion_templates import TEMPLATE_SOURCES

    parser.add_argument(
        "--templates",
        choices=TEMPLATE_SOURCES,
        default=os.environ.get(ENV_TEMPLATES, "learnt"),
        help="functionality templates: learnt (from the cache), the synthetic examples, or "
        f"both (env {ENV_TEMPLATES}, default learnt)",
    )


def build(args: argparse.Namespace, node: ServiceNode) -> Callable[[], None] | None:
    from toolcog.tooluse.motion_templates import cached_motion_templates
    from toolcog_services.perception.service import PerceptionService

    PerceptionService(node, cached_motion_templates(args.templates)).declare()
    return None


def main(argv: list[str] | None = None) -> int:
    return run_service(
        "perception",
        "Perception service: the sim's camera frames in, the table and the rack as seen out.",
        build,
        add_arguments,
        argv,
    )


if __name__ == "__main__":
    sys.exit(main())
