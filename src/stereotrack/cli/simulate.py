"""``stereotrack simulate``: one run of the leader-follower cell simulator."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from stereotrack.cli.arguments import output_dir, seed, tcp_port
from stereotrack.cli.record_option import (
    add_record_argument,
    add_video_record_argument,
    record_simulation,
)
from stereotrack.cli.robot_arguments import add_robot_arguments

__all__ = ["add_sim_arguments", "cell_from_args", "config_from_args", "register"]

PROGRESS_FROM_CYCLES = 20000
"""Runs with at least this many control cycles report progress on stderr."""


def add_sim_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--scenario", default="approach",
                   choices=("static", "approach", "tracking", "crossing"),
                   help="static target, the paper's approach (Fig. 4) or tracking (Fig. 5), or "
                   "crossing (the leader's arm sweeps through the follower)")
    p.add_argument("--task", default="stereographic", help="task parametrization (see `tasks`)")
    p.add_argument("--gain", type=float, default=4.0, metavar="1/s", help="Kp (default 4)")
    p.add_argument("--period-ms", type=float, default=12.0, help="control period (default 12)")
    p.add_argument("--delay-ms", type=float, default=0.0, help="measurement delay (default 0)")
    p.add_argument("--noise-mm", type=float, default=0.0, help="measurement noise, 1 sigma")
    p.add_argument("--duration-s", type=float, default=None, help="default: the scenario's")
    p.add_argument("--seed", type=seed, default=0, help="seed of the leader motion and noise")
    p.add_argument("--q0-deg", "--q-deg", type=float, nargs="+", default=None, metavar="A",
                   help="follower start joints in degrees, one per joint (default: the "
                   "scenario's for the KR 16-2, mid-range for another robot)")
    p.add_argument("--target-m", type=float, nargs=3, default=None, metavar=("X", "Y", "Z"),
                   help="static target in the follower's base frame (static scenario)")
    p.add_argument("--leader-speed", type=float, default=0.5, metavar="M/S",
                   help="tracking: the leader's top speed (default 0.5)")
    p.add_argument("--estimator", default="none",
                   help="target estimate: none (the paper: delayed position, P = 0), exact "
                   "(oracle), or an installed estimator")
    p.add_argument("--target", choices=("leader", "vision", "fused"), default="leader",
                   help="where the follower's target comes from: leader (the leader's measured "
                   "point through --estimator), vision (the follower's stereo camera measuring "
                   "the marker on the leader's tool, alone) or fused (the images, the leader's "
                   "joints and its commanded motion in one filter) (default leader)")
    p.add_argument("--leader-base-error", type=float, nargs=2, default=(0.0, 0.0),
                   metavar=("MM", "DEG"),
                   help="the leader's base believed MM along x and DEG about z off the truth "
                   "(an uncalibrated cell): it moves what the joints say, not the images")
    p.add_argument("--marker-covered", type=float, nargs=2, default=None,
                   metavar=("START_S", "END_S"),
                   help="vision, fused: the marker covered from START_S to END_S")
    p.add_argument("--leader-data-cut", type=float, nargs=2, default=None,
                   metavar=("START_S", "END_S"),
                   help="fused: the leader's joints and commands cut from START_S to END_S "
                   "(its link silent): the images alone carry the target")
    p.add_argument("--camera-hz", type=float, default=27.8,
                   help="vision, fused: the camera's frame rate (default 27.8: every third "
                   "12 ms cycle)")
    p.add_argument("--vision-latency-ms", type=float, nargs=2, default=(40.0, 80.0),
                   metavar=("MIN", "MAX"),
                   help="vision, fused: capture-to-result time, drawn per frame (default 40 80: "
                   "a slow frame can arrive after the next)")
    p.add_argument("--avoid", choices=("on", "off"), default="off",
                   help="collision avoidance against the leader and the cell (default off)")
    p.add_argument("--level-camera", choices=("on", "off"), default="on",
                   help="keep the camera's picture level (world up is image up) with the "
                   "null-space roll lock; the pointing task leaves the roll free (paper, "
                   "Section V), off is the paper's controller (default on)")
    add_robot_arguments(p, role="follower")


def config_from_args(args: argparse.Namespace):  # noqa: ANN201
    from stereotrack.objectives import LEVEL_GAIN_PER_S
    from stereotrack.sim import SimConfig

    return SimConfig(
        scenario=args.scenario, task=args.task, gain_per_s=args.gain,
        period_s=args.period_ms / 1000.0, delay_s=args.delay_ms / 1000.0,
        noise_m=args.noise_mm / 1000.0, duration_s=args.duration_s, seed=args.seed,
        q0_deg=None if args.q0_deg is None else tuple(args.q0_deg),
        target_m=None if args.target_m is None else tuple(args.target_m),
        estimator=args.estimator, leader_speed_m_s=args.leader_speed,
        avoid=args.avoid == "on",
        target=args.target, leader_base_error=tuple(args.leader_base_error),
        marker_covered_s=None if args.marker_covered is None else tuple(args.marker_covered),
        leader_data_cut_s=(None if args.leader_data_cut is None
                           else tuple(args.leader_data_cut)),
        camera_period_s=_camera_period_s(args.camera_hz),
        vision_latency_s=tuple(v / 1000.0 for v in args.vision_latency_ms),
        level_camera_gain_per_s=LEVEL_GAIN_PER_S if args.level_camera == "on" else 0.0,
    )


def _camera_period_s(hz: float) -> float:
    from stereotrack.errors import InvalidInputError

    if not (hz == hz and 1.0 <= hz <= 200.0):
        raise InvalidInputError("--camera-hz", "a frame rate of 1 to 200 Hz", f"{hz}")
    return 1.0 / hz


def cell_from_args(args: argparse.Namespace):  # noqa: ANN201
    """The cell of the run: the follower the robot options name (the KR 16-2 by default), the
    leader on the gantry where the scenario puts it."""
    from stereotrack.cli.robot_arguments import joints_deg_to_rad, robot_from_args
    from stereotrack.robot import load_robot
    from stereotrack.sim.cell import DEFAULT_LEADER_BASE_M, Cell, gantry_pose
    from stereotrack.sim.scenarios import scenario_defaults

    base = scenario_defaults(args.scenario).leader_base_m or DEFAULT_LEADER_BASE_M
    follower = robot_from_args(args)
    joints_deg_to_rad(follower, args.q0_deg, "--q0-deg")  # the count and range, named
    return Cell(follower, load_robot("kr16_2", T_world_base=gantry_pose(base)))


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("simulate", help="simulate the leader-follower cell",
                       description="Simulate the follower tracking a target; print a summary, "
                       "optionally write CSV and plots.")
    add_sim_arguments(p)
    p.add_argument("--out", type=Path, default=None, help="write run.csv and plots here")
    p.add_argument("--json", action="store_true", help="print the summary as one JSON object")
    p.add_argument("--view", action="store_true",
                   help="play the run back in the browser viewer (extra 'view'; Ctrl-C stops)")
    p.add_argument("--port", type=tcp_port, default=8080,
                   help="viewer port on 127.0.0.1 (--view)")
    p.add_argument("--no-browser", action="store_true", help="do not open a browser (--view)")
    p.add_argument("--view-seconds", type=float, default=None, help=argparse.SUPPRESS)
    add_record_argument(p, image_hz=2.0)
    add_video_record_argument(p)
    p.set_defaults(func=run)


def _progress(k: int, total: int) -> None:
    if k:
        print(f"simulate: {100 * k // total}% ({k} of {total} cycles)", file=sys.stderr)


def run(args: argparse.Namespace) -> int:
    from stereotrack.sim import simulate, summarize

    config = config_from_args(args)
    cell = cell_from_args(args)
    if args.out is not None:
        output_dir(args.out, "--out")
    cycles = (config.duration_s or 0.0) / config.period_s
    result = simulate(config, cell,
                      progress=_progress if cycles >= PROGRESS_FROM_CYCLES else None)
    summary = summarize(result)
    if args.out is not None:
        write_outputs(result, summary, args.out, settings=settings_of(args))
    if args.record is not None:
        record_simulation(args, result, summary, cell)
    for line in summary.warnings:
        print(f"stereotrack simulate: warning: {line}", file=sys.stderr)
    if args.json:
        print(json.dumps(summary.to_dict()))
    else:
        print_summary(summary.to_dict())
    if args.view:
        _view(result, cell, args)
    return 0


def print_summary(values: dict[str, object]) -> None:
    """Key-value lines: floats to 6 significant digits, None as '-', lists joined."""
    for key, value in values.items():
        if value is None:
            text = "-"
        elif isinstance(value, float):
            text = f"{value:.6g}"
        elif isinstance(value, (list, tuple)):
            text = "; ".join(str(v) for v in value) if value else "none"
        else:
            text = str(value)
        print(f"{key:28s} {text}")


def settings_of(args: argparse.Namespace) -> dict[str, object]:
    """The run's settings as given (the simulator's options and the robot's), for summary.json."""
    names = ("scenario", "task", "gain", "period_ms", "delay_ms", "noise_mm", "duration_s",
             "seed", "q0_deg", "target_m", "leader_speed", "estimator", "avoid", "level_camera",
             "robot", "camera_frame", "camera_link", "camera_xyz_rpy", "lock_joints", "target",
             "leader_base_error", "marker_covered", "leader_data_cut", "camera_hz",
             "vision_latency_ms")
    out: dict[str, object] = {}
    for name in names:
        value = getattr(args, name, None)
        out[name] = list(value) if isinstance(value, tuple) else value
    return out


def _view(result, cell, args: argparse.Namespace) -> None:  # noqa: ANN001
    from stereotrack.view import serve_run

    serve_run(result, cell=cell, port=args.port, open_browser=not args.no_browser,
              max_wall_s=args.view_seconds,
              announce=lambda url: print(f"stereotrack simulate: viewer at {url} (Ctrl-C stops)",
                                         file=sys.stderr, flush=True))


def write_outputs(result, summary, out: Path,  # noqa: ANN001
                  settings: dict[str, object] | None = None) -> None:
    """run.csv, summary.json (the summary, and the run's settings under "settings"), plots."""
    from stereotrack.sim.plots import plot_angle_error, plot_tracking
    from stereotrack.sim.record import write_csv

    out.mkdir(parents=True, exist_ok=True)
    cfg = result.config
    write_csv(result, out / "run.csv")
    document = {**summary.to_dict(), "settings": settings if settings is not None
                else _config_settings(cfg)}
    (out / "summary.json").write_text(json.dumps(document, indent=2) + "\n")
    plot_angle_error([result], [cfg.task], out / "angle_error.png",
                     title=f"{cfg.scenario}: angle error")
    if cfg.scenario == "tracking":
        plot_tracking(result, out / "tracking.png", title=f"tracking, task {cfg.task}")


def _config_settings(config) -> dict[str, object]:  # noqa: ANN001
    """A SimConfig's plain fields (for callers without the command line's arguments)."""
    from dataclasses import fields

    out: dict[str, object] = {}
    for f in fields(config):
        value = getattr(config, f.name)
        if isinstance(value, (int, float, str, bool, type(None))):
            out[f.name] = value
        elif isinstance(value, tuple) and all(isinstance(v, (int, float)) for v in value):
            out[f.name] = list(value)
    return out
