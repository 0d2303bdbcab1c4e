"""Entry point of the ``stereotrack`` command: builds the parser from the command modules.

Each command lives in its own module of this package with ``register(subparsers)`` (cheap: no
heavy imports, so ``stereotrack --help`` starts fast) and sets ``func`` to a handler taking the
parsed arguments and returning an exit status. Errors in the user's input (the package's own
exceptions) print one line and exit with status 2, without a traceback.
"""

from __future__ import annotations

import argparse
import importlib
import logging
import sys
from collections.abc import Sequence

__all__ = ["COMMANDS", "build_parser", "main"]

COMMANDS: tuple[str, ...] = (
    "demo",
    "fk",
    "tasks",
    "bench",
    "simulate",
    "singularity",
    "report",
    "compare",
    "rsi",
    "view",
    "cell",
    "replay",
    "inspect",
    "station",
)
"""Command modules, in the order ``--help`` lists them."""

EXIT_USAGE = 2


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="stereotrack",
        description="Keep a robot-held camera pointed at a moving point (stereographic task, "
        "pseudoinverse redundancy resolution).",
    )
    parser.add_argument("-v", "--verbose", action="store_true", help="log progress at INFO level")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for name in COMMANDS:
        importlib.import_module(f"stereotrack.cli.{name.replace('-', '_')}").register(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    logging.basicConfig(level=logging.INFO if args.verbose else logging.WARNING,
                        format="%(levelname)s %(name)s: %(message)s")
    from stereotrack.errors import StereotrackError

    command = " ".join(filter(None, (args.command, getattr(args, "rsi_command", None))))
    try:
        return int(args.func(args) or 0)
    except StereotrackError as exc:
        print(f"stereotrack {command}: error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    except KeyboardInterrupt:
        print(f"stereotrack {command}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
