"""``stereotrack cell calibrate``: the leader's base and the camera on the follower's flange
from the follower camera's pictures of the marker on the leader's tool
(:mod:`stereotrack.calibration`)."""

from __future__ import annotations

import argparse
import math
from pathlib import Path

from stereotrack.json_figures import dumps as json_dumps

__all__ = ["register_calibrate"]


def register_calibrate(cell: argparse._SubParsersAction) -> None:
    c = cell.add_parser(
        "calibrate", help="calibrate the leader's base and the camera from marker pictures",
        description="Solve, by least squares over the reprojection error of the marker's "
        "corners in all pictures, for the leader's base in the follower's frame and the "
        "camera's pose on the follower's flange (start: OpenCV's calibrateRobotWorldHandEye); "
        "print each value with its standard deviation, the residuals per picture and the "
        "pictures dropped, and the cell file's diff. The marker ([leader.marker]) and the "
        "intrinsics ([follower.camera.intrinsics]) come from the cell file. Needs the extra "
        "'calibrate' (OpenCV).")
    c.add_argument("cell", nargs="?", type=Path, default=None, metavar="CELL",
                   help="the cell file (default: the shipped example, paper_lab.toml)")
    c.add_argument("--simulate", action="store_true",
                      help="on the simulated cell with drawn errors (base 2 cm and 2 deg off, "
                      "camera 5 mm and 1 deg off, in seeded random directions); --images N "
                      "is then the number of pictures (default 20)")
    c.add_argument("--live", action="store_true",
                   help="drive the robots over RSI (stereotrack's RSI sessions, as cell run): "
                   "the leader through the planned poses (its safety layer, on the real cell "
                   "only while the operator's enabling input is held), the follower keeping "
                   "the marker in view under its pointing controller, a picture at each pose "
                   "once both are at rest, at the joints they report; the cell file's robots "
                   "at its addresses (needs --camera), or with --simulated the emulated ones")
    c.add_argument("--simulated", action="store_true",
                   help="with --live: the emulated RSI robots on loopback, each in a process "
                   "of its own (the drawn errors of --simulate as their cell's truth, the "
                   "pictures rendered at the joints measured over RSI)")
    c.add_argument("--in-process", action="store_true",
                   help="with --live: the simulator's robots in this process instead (no RSI; "
                   "--simulate --live means the same)")
    c.add_argument("--camera", default=None, metavar="SOURCE",
                   help="--live on the real cell: the camera, as --video takes it (a V4L2 "
                   "device 0 or /dev/video0, a video file, gst:PIPELINE; extra 'video') or "
                   "MODULE:FACTORY, a callable FACTORY(cell) returning an ImageSource or a "
                   "camera source")
    c.add_argument("--local", action="store_true",
                   help="--live on the real cell: accept datagrams from any sender (emulated "
                   "robots on this machine)")
    c.add_argument("--images", default=None, metavar="DIR|N",
                   help="a folder of pictures with both robots' joints (NAME.png + NAME.json, "
                   "or joints.csv; see stereotrack.calibration.dataset); with --simulate: how "
                   "many pictures (default 20)")
    c.add_argument("--seed", type=int, default=0, help="the drawn errors', poses' and noise's "
                   "seed (--simulate, --live)")
    c.add_argument("--noise-px", type=float, default=0.5, metavar="PX",
                   help="corner noise of the simulated pictures (default 0.5 px)")
    c.add_argument("--blur-px", type=float, default=0.0, metavar="PX",
                   help="Gaussian blur of the simulated pictures (default 0)")
    c.add_argument("--intensity-noise", type=float, default=0.0, metavar="GREY",
                   help="grey-level noise of the simulated pictures (default 0)")
    c.add_argument("--intrinsic-error", type=float, default=0.0, metavar="E",
                   help="the simulated camera's focal lengths off by this share, its centre "
                   "by E * 100 px (default 0)")
    c.add_argument("--tracking-duration-s", type=float, default=None, metavar="S",
                   help="--simulate: the tracking scenario's length for the pointing error "
                   "before and after calibration (default: the scenario's 20 s); 0 skips it. "
                   "--json's pointing_error_deg: from_calibration_max/_rms, the line of sight "
                   "believed against the true one; with_tracking_lag_max, the true pointing "
                   "error with the controller's lag behind the moving target (it stays after "
                   "calibration); each {before, after}")
    c.add_argument("--save-images", type=Path, default=None, metavar="DIR",
                   help="--simulate: keep the pictures and joints (readable by --images)")
    c.add_argument("--out", type=Path, default=None, metavar="PATH",
                   help="write the calibrated cell file here (default: only print its diff)")
    c.add_argument("--json", action="store_true", help="print one JSON object instead")
    c.set_defaults(func=_calibrate)


def _count(value: str | None) -> int:
    from stereotrack.errors import InvalidInputError

    if value is None:
        return 20
    try:
        n = int(value)
    except ValueError:
        raise InvalidInputError("--images", "a number of pictures (with --simulate)",
                                repr(value)) from None
    if not 4 <= n <= 500:
        raise InvalidInputError("--images", "4..500 pictures", str(n))
    return n


def _check(args: argparse.Namespace) -> None:
    from stereotrack.errors import InvalidInputError

    for name in ("noise_px", "blur_px", "intensity_noise"):
        v = getattr(args, name)
        if not (math.isfinite(v) and 0.0 <= v <= 50.0):
            raise InvalidInputError(f"--{name.replace('_', '-')}", "a value in [0, 50]", f"{v}")
    if not (math.isfinite(args.intrinsic_error) and abs(args.intrinsic_error) <= 0.2):
        raise InvalidInputError("--intrinsic-error", "a share in [-0.2, 0.2]",
                                f"{args.intrinsic_error}")
    d = args.tracking_duration_s
    if d is not None and not (math.isfinite(d) and 0.0 <= d <= 600.0):
        raise InvalidInputError("--tracking-duration-s", "0..600 s", f"{d}")
    from stereotrack.cli.cell_calibrate_live import live_mode

    args.mode = live_mode(args)
    if args.mode in ("in_process", "emulated_rsi"):
        args.simulate = True
    if not args.simulate and args.images is None and args.mode != "rsi":
        raise InvalidInputError("--images", "a folder of pictures (or --simulate)", "nothing")


def _calibrate(args: argparse.Namespace) -> int:
    from stereotrack.calibration.format import calibration_dict, calibration_text
    from stereotrack.cell import load_cell_file
    from stereotrack.cli.arguments import output_file

    _check(args)
    if args.out is not None:
        output_file(args.out, "--out")
    cell = load_cell_file(args.cell)
    simulated = drive = None
    if args.simulate:
        from stereotrack.calibration.render import ImageDefects
        from stereotrack.calibration.simulated import simulate_calibration

        ImageDefects(args.noise_px, args.blur_px, args.intensity_noise)
        d = args.tracking_duration_s
        simulated = simulate_calibration(
            cell, seed=args.seed, n_images=_count(args.images), noise_px=args.noise_px,
            blur_px=args.blur_px, intensity_noise=args.intensity_noise,
            intrinsic_error=args.intrinsic_error, pointing=d != 0.0,
            tracking_duration_s=d or None, save_images=args.save_images, live=args.live,
            over_rsi=args.mode == "emulated_rsi")
        calibration = simulated.calibration
    elif args.mode == "rsi":
        from stereotrack.cli.cell_calibrate_live import calibrate_real_cell

        calibration, drive = calibrate_real_cell(args, cell, _count(args.images))
    else:
        from stereotrack.calibration.dataset import read_dataset
        from stereotrack.calibration.procedure import calibrate_frames

        calibration = calibrate_frames(cell, read_dataset(Path(args.images)))
    from stereotrack.calibration.writeback import updated_cell_text

    original = (args.cell.read_text(encoding="utf-8") if args.cell is not None
                else _shipped_text())
    update = updated_cell_text(original, calibration, cell.source)
    if args.out is not None:
        args.out.write_text(update.text, encoding="utf-8")
    if args.json:
        out = simulated.to_dict() if simulated is not None else {}
        if drive is not None:
            out["live"] = drive.to_dict()
        out.update(calibration_dict(calibration))
        out["cell_file_written"] = None if args.out is None else str(args.out)
        print(json_dumps(out))
    else:
        print(calibration_text(calibration, simulated))
        live = drive if drive is not None else getattr(simulated, "live", None)
        if live is not None and hasattr(live, "to_dict"):
            from stereotrack.cli.cell_calibrate_live import drive_text

            print(drive_text(live))
        print(update.diff if update.diff else "(the cell file is unchanged)")
        print(f"calibrated cell file written to {args.out}" if args.out is not None
              else "calibrated cell file not written (--out PATH writes it)")
    return 0


def _shipped_text() -> str:
    from importlib import resources

    return (resources.files("stereotrack.cell") / "cells" / "paper_lab.toml").read_text(
        encoding="utf-8")
