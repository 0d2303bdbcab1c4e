"""Entry point of the ``stereotrack`` command: builds the parser from the command modules.

Each command lives in its own module of this package with ``register(subparsers)`` (cheap: no
heavy imports, so ``stereotrack --help`` starts fast) and sets ``func`` to a handler taking the
parsed arguments and returning an exit status. Errors in the user's input (the package's own
exceptions, and argparse's usage errors) print one line and exit with status 2, without a
traceback or the usage block (``--help`` prints that). A closed standard output (``| head``)
ends the command quietly with status 141 (128 + SIGPIPE, as a Unix tool killed by the signal).
Ctrl-C and SIGTERM stop every command as :mod:`stereotrack.stopping` says: the robots braked to
rest and Stop sent where the command drives any, then one line ("stopped by SIGINT: both robots
braked to rest, Stop sent") and status 130 (SIGTERM: 143), without a traceback.
"""

from __future__ import annotations

import argparse
import importlib
import logging
import os
import sys
from collections.abc import Sequence

__all__ = ["COMMANDS", "OneLineParser", "build_parser", "main"]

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
    "robot-urdf",
    "soak",
    "surface",
    "study",
)
"""Command modules, in the order ``--help`` lists them."""

EXIT_USAGE = 2
EXIT_BROKEN_PIPE = 141
EXIT_SIGINT = 130


class OneLineParser(argparse.ArgumentParser):
    """argparse's parser with usage errors in one line (the usage block stays for --help).

    Sub-commands' parsers are of the same class (argparse makes them with ``type(parent)``)."""

    deepest: OneLineParser | None = None
    """The last (innermost) parser that parsed: unknown options are its users' mistake."""

    def parse_known_args(self, args=None, namespace=None):  # noqa: ANN001, ANN201
        OneLineParser.deepest = self
        return super().parse_known_args(args, namespace)

    def error(self, message: str) -> None:  # type: ignore[override]
        self.exit(EXIT_USAGE, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


def build_parser() -> argparse.ArgumentParser:
    parser = OneLineParser(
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
    from stereotrack import stopping

    with stopping.stop_signals():  # from the start: a Ctrl-C while parsing ends quietly too
        try:
            status = _run(argv)
        except KeyboardInterrupt:  # stopping's Interrupted (or raised by hand: as SIGINT)
            status = -1
    stop = stopping.received()
    if stop is not None:
        print(stop.line(), file=sys.stderr, flush=True)
        return stop.exit_status
    if status == -1:
        print("stopped by SIGINT", file=sys.stderr, flush=True)
        return EXIT_SIGINT
    return status


def _run(argv: Sequence[str] | None) -> int:
    parser = build_parser()
    args, unknown = parser.parse_known_args(argv)
    if unknown:  # said by the sub-command's parser, which names the command
        (OneLineParser.deepest or parser).error(f"unrecognized arguments: {' '.join(unknown)}")
    from stereotrack.cli.log_lines import flush_repeated_warnings, install
    from stereotrack.errors import StereotrackError

    install(logging.INFO if args.verbose else logging.WARNING)  # repeated warnings collapsed

    command = " ".join(filter(None, (args.command, getattr(args, "rsi_command", None),
                                    getattr(args, "surface_command", None),
                                    getattr(args, "study_command", None))))
    try:
        status = int(args.func(args) or 0)
        sys.stdout.flush()  # a closed pipe raises here, inside the handler, not at exit
        return status
    except StereotrackError as exc:
        print(f"stereotrack {command}: error: {exc}", file=sys.stderr)
        return EXIT_USAGE  # after a stop signal: the stop's line and status follow
    except BrokenPipeError:
        _silence_stdout()
        return EXIT_BROKEN_PIPE
    finally:
        flush_repeated_warnings()


def _silence_stdout() -> None:
    """Point stdout at /dev/null, so that the interpreter's flush at exit does not raise again on
    the closed pipe (the recipe of Python's signal module documentation)."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    except (OSError, ValueError):
        pass


if __name__ == "__main__":
    sys.exit(main())
