"""``--record PATH.mcap`` (and its rates) for the commands that run the cell: one shared option,
and the recorder it asks for (:mod:`stereotrack.recording`; extra ``record``)."""

from __future__ import annotations

import argparse
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

__all__ = ["add_record_argument", "check_extra", "recorder_options", "recording"]


def add_record_argument(parser: argparse.ArgumentParser, *, image_hz: float = 0.0) -> None:
    """``--record PATH.mcap``, ``--record-tf-hz``, ``--record-image-hz``."""
    parser.add_argument("--record", type=Path, default=None, metavar="PATH.mcap",
                        help="record every cycle of both robots, the target, the timing, the "
                        "link transforms, the log and the configuration in an MCAP file "
                        "(open it in Foxglove; see docs/recording.md; extra 'record')")
    parser.add_argument("--record-tf-hz", type=float, default=50.0, metavar="HZ",
                        help="--record: link transforms at this rate of run time (default 50)")
    parser.add_argument("--record-image-hz", type=float, default=image_hz, metavar="HZ",
                        help="--record: the follower camera's picture at this rate, rendered "
                        f"by the recorder (CPU-heavy; 0: none; default {image_hz:g})")


def recorder_options(args: argparse.Namespace) -> Any:
    from stereotrack.recording.writer import RecorderOptions

    return RecorderOptions(tf_rate_hz=args.record_tf_hz, image_rate_hz=args.record_image_hz)


def check_extra() -> None:
    import importlib.util

    from stereotrack.errors import StereotrackError

    if importlib.util.find_spec("mcap") is None:
        raise StereotrackError("--record needs the extra 'record': pip install "
                               "'stereotrack[record]'")


@contextmanager
def recording(args: argparse.Namespace, command: str, config: Any = None,
              **texts: str) -> Iterator[Any]:
    """The recorder of ``--record`` (None without it), closed on every path."""
    if getattr(args, "record", None) is None:
        yield None
        return
    check_extra()
    from stereotrack.recording.recorder import Recorder, run_metadata

    with Recorder(args.record, metadata=run_metadata(command, config, **texts),
                  options=recorder_options(args)) as rec:
        yield rec
    report = rec.report
    if report is not None:
        import sys

        print(f"recorded {sum(report.counts.values())} messages to {args.record} "
              f"({sum(report.dropped.values())} samples dropped)", file=sys.stderr)
