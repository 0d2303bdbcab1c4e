"""Checks of command-line values shared by the commands: seeds, ports, and output paths.

``seed`` and ``tcp_port`` are argparse ``type``s (a bad value is argparse's usage error, exit 2,
before any work). The path
checks run at the start of a command, before any work, so that a run of minutes does not end
in a traceback because its output cannot be written; they raise
:class:`~stereotrack.errors.InvalidInputError` naming the option.
"""

from __future__ import annotations

import argparse
from pathlib import Path

__all__ = ["output_dir", "output_file", "seed", "tcp_port"]


def seed(text: str) -> int:
    """A random seed: an integer >= 0 (numpy refuses negative seeds)."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer >= 0, got {text!r}") from None
    if value < 0:
        raise argparse.ArgumentTypeError(f"expected an integer >= 0, got {value}")
    return value


def tcp_port(text: str) -> int:
    """A TCP port to listen on: 0..65535 (0: any free port)."""
    try:
        value = int(text)
    except ValueError:
        value = -1
    if not 0 <= value <= 65535:
        raise argparse.ArgumentTypeError(f"expected a port 0..65535, got {text!r}")
    return value


def output_dir(path: Path, option: str) -> Path:
    """Create the folder ``path`` (and its parents) now; refuse one that cannot be written."""
    from stereotrack.errors import InvalidInputError

    try:
        path.mkdir(parents=True, exist_ok=True)
        probe = path / ".stereotrack-write-check"
        probe.touch()
        probe.unlink()
    except OSError as exc:
        raise InvalidInputError(option, "a folder that can be created and written",
                                f"{path} ({exc.strerror or exc})") from None
    return path


def output_file(path: Path, option: str) -> Path:
    """Check that the file ``path`` can be written (its folder exists); leaves no new file."""
    from stereotrack.errors import InvalidInputError

    existed = path.exists()
    try:
        with path.open("a"):
            pass
        if not existed:
            path.unlink()
    except OSError as exc:
        raise InvalidInputError(option, "a file that can be written",
                                f"{path} ({exc.strerror or exc})") from None
    return path
