"""``--record PATH.mcap`` or ``--record DIR`` (and its rates, its pieces) for the commands that
run the cell: one shared option, and the recorder it asks for (:mod:`stereotrack.recording`;
extra ``record``).

``--record DIR`` records a folder of pieces (:mod:`stereotrack.recording.pieces`), a new piece
each ``--record-split-s`` of run time (default 3600) or ``--record-split-mb`` (default 1000);
``--record PATH.mcap`` is one file, unsplit. A file or a folder of pieces already there is
refused (exit 2) unless ``--record-overwrite``."""

from __future__ import annotations

import argparse
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

__all__ = ["DEFAULT_SPLIT_MB", "DEFAULT_SPLIT_S", "add_alternate_argument",
           "add_record_argument", "add_video_record_argument", "cell_text", "check_extra",
           "check_target",
           "per_run_recording", "record_simulation", "recorder_options", "recording",
           "report_line", "simulated_video"]

DEFAULT_SPLIT_S = 3600.0
"""``--record DIR``: a new piece after an hour of run time..."""
DEFAULT_SPLIT_MB = 1000.0
"""... or once a piece reaches 1 GB (1e9 bytes), whichever comes first."""


def add_record_argument(parser: argparse.ArgumentParser, *, image_hz: float = 0.0) -> None:
    """``--record PATH.mcap|DIR``, ``--record-split-s``, ``--record-split-mb``,
    ``--record-overwrite``, ``--record-tf-hz``, ``--record-image-hz``."""
    parser.add_argument("--record", type=Path, default=None, metavar="PATH.mcap|DIR",
                        help="record every cycle of both robots, the target, the timing, the "
                        "link transforms, the log and the configuration in an MCAP file "
                        "(open it in Foxglove; see docs/recording.md; extra 'record'); DIR (a "
                        "name without .mcap): a folder of pieces DIR/DIR_0.mcap, DIR_1.mcap, "
                        "..., each complete and readable alone (long runs)")
    parser.add_argument("--record-split-s", type=float, default=None, metavar="S",
                        help=f"--record DIR: a new piece after S s of run time (default "
                        f"{DEFAULT_SPLIT_S:g}; 0: no limit)")
    parser.add_argument("--record-split-mb", type=float, default=None, metavar="MB",
                        help=f"--record DIR: a new piece once a piece reaches MB megabytes "
                        f"(default {DEFAULT_SPLIT_MB:g}; 0: no limit)")
    parser.add_argument("--record-overwrite", action="store_true",
                        help="--record: replace the file, or the pieces in the folder, if "
                        "there (else refused)")
    parser.add_argument("--record-tf-hz", type=float, default=50.0, metavar="HZ",
                        help="--record: link transforms at this rate of run time (default 50)")
    parser.add_argument("--record-image-hz", type=float, default=image_hz, metavar="HZ",
                        help="--record: the follower camera's picture at this rate, rendered "
                        f"by the recorder (CPU-heavy; 0: none; default {image_hz:g})")


def add_video_record_argument(parser: argparse.ArgumentParser) -> None:
    """``--record-video`` and its size and rate (``simulate``: the stereo test pattern)."""
    parser.add_argument("--record-video", action="store_true",
                        help="--record: the camera's video too, H.264 per eye (Foxglove's "
                        "CompressedVideo, with calibration and transforms: docs/recording.md); "
                        "simulate records a stereo test pattern (frame number and capture time "
                        "in its pixels)")
    parser.add_argument("--record-video-size", type=_size, default=(640, 480), metavar="WxH",
                        help="--record-video: each eye's size (default 640x480)")
    parser.add_argument("--record-video-fps", type=_fps, default=25.0, metavar="FPS",
                        help="--record-video: frames per second of run time (default 25)")


def _size(text: str) -> tuple[int, int]:
    try:
        w, h = (int(v) for v in text.lower().split("x"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected WxH (640x480), got {text!r}") from None
    if not (128 <= w <= 4096 and 64 <= h <= 4096 and w % 2 == 0 and h % 2 == 0):
        raise argparse.ArgumentTypeError(f"expected an even size 128x64 .. 4096x4096, got {text}")
    return w, h


def _fps(text: str) -> float:
    import math

    try:
        fps = float(text)
    except ValueError:
        fps = math.nan
    if not (math.isfinite(fps) and 1.0 <= fps <= 120.0):
        raise argparse.ArgumentTypeError(f"expected 1 .. 120 frames per second, got {text!r}")
    return fps


def simulated_video(args: argparse.Namespace) -> Any:
    """``--record-video``'s :class:`~stereotrack.recording.simulation.SimulatedVideo` (None:
    without it)."""
    from stereotrack.recording.simulation import SimulatedVideo

    if not getattr(args, "record_video", False):
        return None
    return SimulatedVideo(args.record_video_size, args.record_video_fps)


def add_alternate_argument(parser: argparse.ArgumentParser) -> None:
    """``--record-alternate CYCLES`` (a benchmark's: :mod:`stereotrack.recording.alternation`)."""
    parser.add_argument("--record-alternate", type=int, default=0, metavar="CYCLES",
                        help="--record, for benchmarks: record only every other block of "
                        "CYCLES follower cycles (the first block is recorded), to compare "
                        "recorded and unrecorded cycles within one run; the writer then drains "
                        "every 10 ms (0: every cycle; benchmarks/recording_latency_within.py)")


def recorder_options(args: argparse.Namespace) -> Any:
    from stereotrack.errors import InvalidInputError
    from stereotrack.recording.pieces import is_folder
    from stereotrack.recording.writer import RecorderOptions

    alternate = getattr(args, "record_alternate", 0)
    split_s, split_mb = getattr(args, "record_split_s", None), getattr(args, "record_split_mb",
                                                                        None)
    if is_folder(args.record):
        split_s = DEFAULT_SPLIT_S if split_s is None else split_s
        split_mb = DEFAULT_SPLIT_MB if split_mb is None else split_mb
    elif split_s is not None or split_mb is not None:
        raise InvalidInputError("--record-split-s/--record-split-mb", "--record DIR (a folder "
                                "of pieces: a name without .mcap)", f"--record {args.record}")
    # alternating blocks: the writer drains every 10 ms (not its 50), so that its work on a
    # recorded block's last rows is over within the next block's first few cycles
    return RecorderOptions(tf_rate_hz=args.record_tf_hz, image_rate_hz=args.record_image_hz,
                           alternate_cycles=alternate, split_s=split_s or 0.0,
                           split_mb=split_mb or 0.0, **({"poll_s": 0.01} if alternate else {}))


def check_target(args: argparse.Namespace, path: Path | None = None) -> None:
    """``--record``'s path (or ``path``): refused (one line, exit 2) where it would lose a
    recording or cannot be made (:func:`stereotrack.recording.pieces.check_target`)."""
    from stereotrack.recording.pieces import check_target as check

    check(args.record if path is None else path, getattr(args, "record_overwrite", False))


def report_line(report: Any, path: Path) -> str:
    """What the recording wrote, in one line (and whether it ended early, and when)."""
    n = sum(report.counts.values())
    pieces = "1 piece" if report.pieces == 1 else f"{report.pieces} pieces"
    where = f"{path}/ ({pieces})" if report.pieces > 1 or path.is_dir() else path
    if report.ended_early:
        return (f"the recording ended early, {report.ended_after_s:.3f} s into the run: "
                f"{report.ended_early}; {n} messages in {where}, readable up to their last "
                "complete chunk")
    return (f"recorded {n} messages to {where} ({sum(report.dropped.values())} samples "
            f"dropped; the writer used {report.cpu_s:.1f} s of CPU, "
            f"{report.placement or 'in this process'})")


def check_extra() -> None:
    import importlib.util

    from stereotrack.errors import StereotrackError
    from stereotrack.extra_install import install_command

    if importlib.util.find_spec("mcap") is None:
        raise StereotrackError(f"--record needs the extra 'record': install it with "
                               f"{install_command('record')}")


@contextmanager
def recording(args: argparse.Namespace, command: str, config: Any = None,
              **texts: str) -> Iterator[Any]:
    """The recorder of ``--record`` (None without it), closed on every path."""
    if getattr(args, "record", None) is None:
        yield None
        return
    check_extra()
    from stereotrack.recording.recorder import Recorder, run_metadata

    check_target(args)
    with Recorder(args.record, metadata=run_metadata(command, config, **texts),
                  options=recorder_options(args)) as rec:
        yield rec
    if rec.report is not None:
        import sys

        print(report_line(rec.report, args.record), file=sys.stderr)


def record_simulation(args: argparse.Namespace, result: Any, summary: Any,
                      cell: Any = None) -> None:
    """``simulate --record``: the finished run (in ``cell``, default the paper's) into the file."""
    import sys

    check_extra()
    from stereotrack.recording.simulation import write_simulation

    check_target(args)
    report = write_simulation(args.record, result, cell, summary=summary,
                              options=recorder_options(args), video=simulated_video(args))
    print(report_line(report, args.record), file=sys.stderr)


def cell_text(path: Path | None) -> str:
    """The cell file's text, for the recording's metadata (None: the shipped example)."""
    if path is not None:
        return Path(path).read_text(encoding="utf-8")
    from importlib import resources

    from stereotrack.cell.cell_file import DEFAULT_FILE

    return (resources.files("stereotrack.cell") / "cells" / DEFAULT_FILE).read_text("utf-8")


def per_run_recording(args: argparse.Namespace, command: str, cell_path: Path | None,
                      estimates: tuple[str, ...] = ("commanded", "kalman", "none")) -> Any:
    """``cell check --record PATH.mcap``: one file (or folder) per run of the dry run's
    ``estimates``, ``PATH-<estimate>.mcap``; returns the factory the dry run calls with each
    estimate (None without ``--record``)."""
    if getattr(args, "record", None) is None:
        return None
    base: Path = args.record

    def path(estimate: str) -> Path:
        return base.with_name(f"{base.stem}-{estimate}{base.suffix}")

    for estimate in estimates:  # every run's before the first run
        check_target(args, path(estimate))
    recorder_options(args)  # its checks (a split of one file), before the first run
    text = cell_text(cell_path)

    def record(estimate: str) -> Any:
        run = argparse.Namespace(**{**vars(args), "record": path(estimate)})
        return recording(run, f"{command} ({estimate})", {"estimate": estimate},
                         cell_file=text)

    return record
