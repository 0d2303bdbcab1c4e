"""The ``stereotrack`` command-line tool."""

from stereotrack.cli.main import main

__all__ = ["main"]
