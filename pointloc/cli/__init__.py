"""The ``pointloc`` command (top layer: imports pipelines and chapters, nothing imports it).

Each subcommand lives in its own module of this package and exposes
``register(subparsers) -> None``, which adds its parser and sets ``func`` to a handler
``handler(args) -> int``. :data:`COMMANDS` lists those modules in the order ``--help`` shows.

Errors: a :class:`pointloc.errors.PointlocError` (bad file, bad argument) is printed as one
line on stderr, without traceback, and the command exits with status 2. Argument errors from
argparse also exit with status 2.
"""
from __future__ import annotations

import argparse
import importlib
import sys
from collections.abc import Sequence

from .. import __version__
from ..errors import PointlocError

__all__ = ["main", "build_parser", "COMMANDS"]

#: Subcommand modules, relative to this package, in help order.
COMMANDS: list[str] = [
    "demo",
    "run",
    "data",
    "calibrate",
    "locate",
    "fmatrix",
    "disparity",
    "people",
    "drive",
    "bench",
]


def build_parser() -> argparse.ArgumentParser:
    """The top-level parser with every subcommand registered."""
    parser = argparse.ArgumentParser(
        prog="pointloc",
        description="Pointing-based object localisation with a stereo pair, and people "
        "detection from depth frames.",
    )
    parser.add_argument("--version", action="version", version=f"pointloc {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name in COMMANDS:
        importlib.import_module(f"{__name__}.{name}").register(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the exit status."""
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help()
        return 0
    try:
        return int(args.func(args) or 0)
    except PointlocError as e:
        print(f"pointloc {args.command}: error: {e}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"pointloc {args.command}: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:  # e.g. `pointloc people ... --json | head`
        return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
