"""``stereotrack simulate``: one run of the leader-follower cell simulator."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from stereotrack.cli.arguments import output_dir, seed, tcp_port
from stereotrack.cli.record_option import add_record_argument, record_simulation

__all__ = ["add_sim_arguments", "config_from_args", "register"]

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
    p.add_argument("--q0-deg", type=float, nargs="+", default=None, metavar="A",
                   help="follower start joints in degrees")
    p.add_argument("--target-m", type=float, nargs=3, default=None, metavar=("X", "Y", "Z"),
                   help="static target in the follower's base frame (static scenario)")
    p.add_argument("--leader-speed", type=float, default=0.5, metavar="M/S",
                   help="tracking: the leader's top speed (default 0.5)")
    p.add_argument("--estimator", default="none",
                   help="target estimate: none (the paper: delayed position, P = 0), exact "
                   "(oracle), or an installed estimator")
    p.add_argument("--avoid", choices=("on", "off"), default="off",
                   help="collision avoidance against the leader and the cell (default off)")


def config_from_args(args: argparse.Namespace):  # noqa: ANN201
    from stereotrack.sim import SimConfig

    return SimConfig(
        scenario=args.scenario, task=args.task, gain_per_s=args.gain,
        period_s=args.period_ms / 1000.0, delay_s=args.delay_ms / 1000.0,
        noise_m=args.noise_mm / 1000.0, duration_s=args.duration_s, seed=args.seed,
        q0_deg=None if args.q0_deg is None else tuple(args.q0_deg),
        target_m=None if args.target_m is None else tuple(args.target_m),
        estimator=args.estimator, leader_speed_m_s=args.leader_speed,
        avoid=args.avoid == "on",
    )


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
    p.set_defaults(func=run)


def _progress(k: int, total: int) -> None:
    if k:
        print(f"simulate: {100 * k // total}% ({k} of {total} cycles)", file=sys.stderr)


def run(args: argparse.Namespace) -> int:
    from stereotrack.sim import simulate, summarize

    config = config_from_args(args)
    if args.out is not None:
        output_dir(args.out, "--out")
    cycles = (config.duration_s or 0.0) / config.period_s
    result = simulate(config, progress=_progress if cycles >= PROGRESS_FROM_CYCLES else None)
    summary = summarize(result)
    if args.out is not None:
        write_outputs(result, summary, args.out)
    if args.record is not None:
        record_simulation(args, result, summary)
    if args.json:
        print(json.dumps(summary.to_dict()))
    else:
        for key, value in summary.to_dict().items():
            print(f"{key:28s} {value if not isinstance(value, float) else f'{value:.6g}'}")
    if args.view:
        _view(result, args)
    return 0


def _view(result, args: argparse.Namespace) -> None:  # noqa: ANN001
    from stereotrack.sim import paper_cell
    from stereotrack.sim.scenarios import scenario_defaults
    from stereotrack.view import serve_run

    base = scenario_defaults(result.config.scenario).leader_base_m
    cell = paper_cell() if base is None else paper_cell(leader_base_m=base)
    serve_run(result, cell=cell, port=args.port, open_browser=not args.no_browser,
              max_wall_s=args.view_seconds,
              announce=lambda url: print(f"stereotrack simulate: viewer at {url} (Ctrl-C stops)",
                                         file=sys.stderr, flush=True))


def write_outputs(result, summary, out: Path) -> None:  # noqa: ANN001
    from stereotrack.sim.plots import plot_angle_error, plot_tracking
    from stereotrack.sim.record import write_csv

    out.mkdir(parents=True, exist_ok=True)
    cfg = result.config
    write_csv(result, out / "run.csv")
    (out / "summary.json").write_text(json.dumps(summary.to_dict(), indent=2) + "\n")
    plot_angle_error([result], [cfg.task], out / "angle_error.png",
                     title=f"{cfg.scenario}: angle error")
    if cfg.scenario == "tracking":
        plot_tracking(result, out / "tracking.png", title=f"tracking, task {cfg.task}")
