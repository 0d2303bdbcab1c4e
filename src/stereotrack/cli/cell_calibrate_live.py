"""``stereotrack cell calibrate --live``: which drive the options name, the real cell's drive
(its preconditions first), and the drive's lines in the text output.

    --images DIR                  pictures taken before                            "images"
    --simulate                    the simulated cell, pictures placed at the poses "simulate"
    --live --in-process           the simulator's robots in process (no RSI);      "in_process"
      (--simulate --live)           the name it had first
    --live --simulated            the emulated RSI robots on loopback              "emulated_rsi"
    --live                        the cell file's robots over RSI                  "rsi"
"""

from __future__ import annotations

import argparse
import importlib
import sys
from typing import Any

from stereotrack.errors import InvalidInputError

__all__ = ["calibrate_real_cell", "drive_text", "live_mode"]


def live_mode(args: argparse.Namespace) -> str:
    """The drive the options name (module docstring); refuses contradictions."""
    if not args.live:
        for name in ("simulated", "in_process", "camera", "local"):
            if getattr(args, name) not in (False, None):
                raise InvalidInputError(f"--{name.replace('_', '-')}", "with --live",
                                        "without --live")
        return "simulate" if args.simulate else "images"
    if args.simulated and (args.in_process or args.simulate):
        raise InvalidInputError("--simulated", "--live --simulated (the emulated RSI robots) or "
                                "--live --in-process (the simulator in process), not both",
                                "both")
    if args.in_process or args.simulate:
        mode = "in_process"
    elif args.simulated:
        mode = "emulated_rsi"
    else:
        mode = "rsi"
    if mode != "rsi":
        for name in ("camera", "local"):
            if getattr(args, name) not in (False, None):
                raise InvalidInputError(f"--{name}", "--live on the real cell (without "
                                        "--simulated or --in-process)", f"--{name}")
    return mode


def _camera(spec: str, cell: Any) -> Any:
    """The pictures of ``--camera SPEC``: any camera source ``--video`` takes (a device, a
    video file, ``gst:PIPELINE``: :func:`stereotrack.video.open_source.open_source`, at the
    cell file's camera size; its left or only eye) or ``MODULE:FACTORY``, a callable
    FACTORY(cell) returning an :class:`~stereotrack.calibration.image_source.ImageSource`
    (``take``, ``frames``, ``close``) or a camera source (``read``, ``close``)."""
    from stereotrack.calibration.image_source import CameraImages
    from stereotrack.video.plugin_source import PLUGIN_SPEC

    if spec.startswith("gst:") or not PLUGIN_SPEC.fullmatch(spec):
        from stereotrack.video.open_source import open_source
        from stereotrack.video.source_errors import CameraSourceError

        try:
            return CameraImages(open_source(spec, cell=cell))
        except CameraSourceError as exc:
            raise InvalidInputError("--camera", "a camera (a device, a video file, "
                                    "gst:PIPELINE) or MODULE:FACTORY", str(exc)) from None
    module, _, name = spec.partition(":")
    try:
        factory = getattr(importlib.import_module(module), name)
    except (ImportError, AttributeError) as exc:
        raise InvalidInputError("--camera", "an importable MODULE:FACTORY", f"{spec}: {exc}"
                                ) from None
    source = factory(cell)
    if all(callable(getattr(source, m, None)) for m in ("take", "frames", "close")):
        return source
    if all(callable(getattr(source, m, None)) for m in ("read", "close")):
        return CameraImages(source)
    raise InvalidInputError("--camera", "a factory returning an ImageSource (take, frames, "
                            "close) or a camera source (read, close)", type(source).__name__)


def calibrate_real_cell(args: argparse.Namespace, cell: Any, n_images: int
                        ) -> tuple[Any, Any]:
    """The live drive over the cell file's robots through ``n_images`` planned poses, then the
    solve: (Calibration, RsiLiveDrive).
    Refuses, before any socket is bound, without an enabling input (the dead-man: the cell
    file's gamepad or keyboard, as ``cell run``) or without a camera."""
    from stereotrack.calibration.cell_model import CellModel
    from stereotrack.calibration.procedure import calibrate_frames
    from stereotrack.calibration.rsi_live import plan_rsi_poses, run_live_rsi
    from stereotrack.cell.operator_input import require_human_input
    from stereotrack.cell.run import operator_input

    require_human_input(cell.operator.input, f"{cell.source}: [operator] input",
                        "--live --simulated drives the emulated cell")
    if args.camera is None:
        raise InvalidInputError("--camera", "the camera for --live on the real cell (a device "
                                "such as 0 or /dev/video0, gst:PIPELINE, or MODULE:FACTORY; "
                                "--live --simulated runs on the emulated cell)", "none")
    model = CellModel(cell)
    follower, leader = model.follower(model.Z_nominal), model.leader(model.X_nominal)
    poses = plan_rsi_poses(cell, follower, leader, n_images, args.seed)
    source = _camera(args.camera, cell)
    try:
        operator = operator_input(cell)
        try:
            print(f"stereotrack cell calibrate --live: follower {cell.follower.server_ip}:"
                  f"{cell.follower.port}, leader {cell.leader.server_ip}:{cell.leader.port}, "
                  f"{len(poses)} poses; the leader moves while the enabling input is held",
                  file=sys.stderr, flush=True)  # stdout: the result (one JSON object)
            drive = run_live_rsi(cell, poses, source, follower=follower, leader=leader,
                                 emulated=False, operator=operator, local=args.local)
        finally:
            operator.close()
    finally:
        source.close()
    return calibrate_frames(cell, list(drive.frames), model), drive


def drive_text(drive: Any) -> str:
    """The drive's figures in a few lines."""
    d = drive.to_dict()
    lines = [f"live drive over {d['over']}: {d['pictures_taken']} pictures in "
             f"{d['duration_s']:.1f} s, marker in view {d['in_view_share']:.1%} of the samples, "
             f"aim error at the pictures at most {d['max_aim_error_deg']:.3f} deg"]
    for role, r in d["robots"].items():
        cycles = r.get("robot_cycles", r["datagrams"])
        lines.append(f"  {role}: {cycles} cycles, {r['late_packets']} late, "
                     f"{r['lost_robot_packets']} lost, clamps {r['clamps'] or 'none'}")
    return "\n".join(lines)
