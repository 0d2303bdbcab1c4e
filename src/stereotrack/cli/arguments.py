"""Checks of command-line values shared by the commands: seeds, and output paths.

``seed`` is an argparse ``type`` (a bad value is argparse's usage error, exit 2). The path
checks run at the start of a command, before any work, so that a run of minutes does not end
in a traceback because its output cannot be written; they raise
:class:`~stereotrack.errors.InvalidInputError` naming the option.
"""

from __future__ import annotations

import argparse
from pathlib import Path

__all__ = ["output_dir", "output_file", "seed"]


def seed(text: str) -> int:
    """A random seed: an integer >= 0 (numpy refuses negative seeds)."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer >= 0, got {text!r}") from None
    if value < 0:
        raise argparse.ArgumentTypeError(f"expected an integer >= 0, got {value}")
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
