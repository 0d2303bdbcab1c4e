"""``stereotrack view``: the cell live in the browser, the leader driven by a device or a script."""

from __future__ import annotations

import argparse
import sys
from contextlib import ExitStack, contextmanager
from pathlib import Path

from stereotrack.cli.arguments import tcp_port

__all__ = ["DEMO_SCRIPT", "register"]

INPUTS = ("none", "keyboard", "gamepad", "scripted")

DEMO_SCRIPT: tuple[tuple[float, tuple[float, float, float]], ...] = (
    (1.5, (0.0, 0.2, 0.0)), (1.5, (0.0, 0.0, 0.2)), (1.5, (0.0, -0.2, 0.0)),
    (1.5, (0.0, 0.0, -0.2)), (1.0, (-0.2, 0.0, 0.0)), (1.0, (0.2, 0.0, 0.0)),
)
"""``--input scripted``: a square in the y-z plane, then back and forth in x, repeated (m/s)."""


def register(sub: argparse._SubParsersAction) -> None:
    from stereotrack.cli.simulate import add_sim_arguments

    p = sub.add_parser(
        "view", help="live 3D view of the cell in the browser, with teleoperation",
        description="Serve a page on localhost with both robots, the target, the follower "
        "camera's frustum, line of sight and image, and live figures, while the cell runs in "
        "real time. The leader follows the scenario, or a gamepad / the keyboard (--input). "
        "Needs the 'view' extra (and 'teleop' for a gamepad).")
    add_sim_arguments(p)
    p.set_defaults(scenario="tracking")
    p.add_argument("--port", type=tcp_port, default=8080,
                   help="TCP port on 127.0.0.1 (default 8080; 0: any free port)")
    p.add_argument("--no-browser", action="store_true", help="do not open a browser")
    p.add_argument("--input", default="none", choices=INPUTS,
                   help="what drives the leader: none (the scenario), keyboard (keys in this "
                   "terminal: w/s a/d r/f, space stops), gamepad (SDL), scripted (a demo path)")
    p.add_argument("--speed", type=float, default=0.25, metavar="M/S",
                   help="teleoperation top speed (default 0.25)")
    p.add_argument("--fov-deg", type=float, default=60.0,
                   help="camera horizontal field of view (default 60)")
    p.add_argument("--image-size", type=int, nargs=2, default=(640, 480), metavar=("W", "H"),
                   help="camera image size in pixels (default 640 480)")
    p.add_argument("--record", type=Path, default=None, metavar="DIR|PATH.mcap",
                   help="save the camera image of the first run as PNG frames and run.gif in "
                   "DIR; or, ending in .mcap, record every frame (both robots, the target, "
                   "the link transforms, the camera at 2 Hz) in an MCAP file (extra "
                   "'record'; docs/recording.md)")
    p.add_argument("--record-overwrite", action="store_true",
                   help="--record PATH.mcap may replace an existing file")
    p.add_argument("--record-fps", type=float, default=10.0, help="frames per second of run time")
    p.add_argument("--once", action="store_true",
                   help="stop at the end of the run instead of starting it over")
    p.add_argument("--realtime-factor", type=float, default=1.0,
                   help="run time per wall time (default 1)")
    p.set_defaults(func=run)


def _device(args: argparse.Namespace):  # noqa: ANN202
    if args.input == "keyboard":
        from stereotrack.teleop import TerminalKeyboard

        return TerminalKeyboard(max_speed_m_s=args.speed)
    if args.input == "gamepad":
        from stereotrack.teleop import Gamepad

        return Gamepad(max_speed_m_s=args.speed)
    if args.input == "scripted":
        from stereotrack.teleop import ScriptedInput

        scale = args.speed / 0.2
        return ScriptedInput([(d, tuple(scale * c for c in v)) for d, v in DEMO_SCRIPT],
                             loop=True)
    return None


def _announce(url: str) -> None:
    print(f"stereotrack view: {url}  (Ctrl-C to stop)", file=sys.stderr, flush=True)


@contextmanager
def _frame_recording(args: argparse.Namespace, config, cell):  # noqa: ANN001, ANN202
    """``--record PATH.mcap``: the viewer's cell and the recording of its frames."""
    from stereotrack.cli.record_option import check_extra

    check_extra()
    from stereotrack.recording.frames import FrameRecording

    with FrameRecording(args.record, cell, config=config) as rec:
        yield cell, rec
    print(f"stereotrack view: recorded {rec.frames} frames to {args.record}", file=sys.stderr)


def run(args: argparse.Namespace) -> int:
    import math

    from stereotrack.cli.arguments import output_dir
    from stereotrack.cli.simulate import cell_from_args, config_from_args
    from stereotrack.errors import InvalidInputError
    from stereotrack.view import PinholeCamera, serve_live

    config = config_from_args(args)
    cell = cell_from_args(args)
    if not (math.isfinite(args.speed) and args.speed > 0):
        raise InvalidInputError("--speed", "a finite speed > 0 m/s", f"{args.speed}")
    if config.target != "leader" or any(config.leader_base_error):
        raise InvalidInputError("--target / --leader-base-error", "the leader's point in the "
                                "live viewer (vision and fused: stereotrack simulate --view)",
                                f"{config.target}, {list(config.leader_base_error)}")
    mcap = args.record is not None and args.record.suffix == ".mcap"
    if args.record is not None and not mcap:
        output_dir(args.record, "--record")
    if mcap:
        from stereotrack.cli.record_option import check_target

        check_target(args)  # an existing recording is kept unless --record-overwrite
    camera = PinholeCamera(width_px=args.image_size[0], height_px=args.image_size[1],
                           fov_deg=args.fov_deg)
    device = _device(args)
    if args.input == "keyboard":
        print("keys: w/s forward/back, a/d left/right, r/f up/down, space stop, +/- speed",
              file=sys.stderr)
    with ExitStack() as stack:
        frames = stack.enter_context(_frame_recording(args, config, cell)) if mcap else None
        stats = serve_live(config, device, port=args.port, open_browser=not args.no_browser,
                           camera=camera, loop=not args.once,
                           realtime_factor=args.realtime_factor,
                           record_dir=None if mcap else args.record, record_fps=args.record_fps,
                           announce=_announce, cell=cell,
                           wrap_source=None if frames is None else frames[1].wrap)
    print(f"stereotrack view: {stats.steps} steps in {stats.wall_time_s:.1f} s "
          f"({stats.late_restarts} late)", file=sys.stderr)
    return 0
