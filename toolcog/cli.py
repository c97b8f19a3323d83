"""The ``toolcog`` command.

Each sub-command lives in its own module under ``toolcog/commands/`` and exposes
``register(subparsers)``, which adds its parser and sets ``handler`` to a function
``(args) -> int``. Modules are found automatically, so adding a command touches no other file.
"""

from __future__ import annotations

import argparse
import importlib
import importlib.metadata
import pkgutil
import re
import sys
from collections.abc import Sequence
from typing import NoReturn

from toolcog import __version__, commands
from toolcog.errors import ToolcogError

USER_ERROR_EXIT = 2


class _Parser(argparse.ArgumentParser):
    """argparse with its usage errors in one line (sub-command parsers inherit the class)."""

    def error(self, message: str) -> NoReturn:
        self.exit(USER_ERROR_EXIT, f"{self.prog}: error: {message} (see --help)\n")


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="toolcog", description="First-time tool use for robots (see README.md).")
    parser.add_argument("--version", action="version", version=f"toolcog {__version__}")
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND")
    for info in sorted(pkgutil.iter_modules(commands.__path__), key=lambda m: m.name):
        module = importlib.import_module(f"{commands.__name__}.{info.name}")
        register = getattr(module, "register", None)
        if register is not None:
            register(subparsers)
    return parser


def extras_providing(module: str) -> list[str]:
    """toolcog's extras that install the distribution named like top-level ``module``."""
    try:
        requires = importlib.metadata.requires("toolcog") or []
    except importlib.metadata.PackageNotFoundError:
        return []
    wanted = module.lower().replace("_", "-")
    extras = []
    for requirement in requires:
        name = re.match(r"[A-Za-z0-9._-]*", requirement)
        extra = re.search(r"extra\s*==\s*[\"']([^\"']+)", requirement)
        if name and extra and name.group(0).lower().replace("_", "-") == wanted:
            extras.append(extra.group(1))
    return extras


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    handler = getattr(args, "handler", None)
    if handler is None:
        parser.print_help()
        return USER_ERROR_EXIT
    try:
        return int(handler(args) or 0)
    except ToolcogError as error:
        print(f"toolcog {args.command}: error: {error}", file=sys.stderr)
        return USER_ERROR_EXIT
    except ModuleNotFoundError as error:
        # A command of an extra that this install left out (docs/install.md).
        module = (error.name or "").split(".")[0]
        extras = extras_providing(module)
        if not extras:
            raise
        print(
            f"toolcog {args.command}: error: needs {module}, which is not installed; it comes "
            f"with toolcog's extra {' or '.join(repr(e) for e in extras)} (pip install "
            f"'toolcog[{extras[-1]}]', or 'toolcog[full]' for everything)",
            file=sys.stderr,
        )
        return USER_ERROR_EXIT
    except KeyboardInterrupt:
        return 130


if __name__ == "__main__":
    sys.exit(main())
