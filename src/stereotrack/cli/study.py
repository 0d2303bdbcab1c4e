"""``stereotrack study layout``: where to bolt the follower, judged by simulation on Dask.

Candidate placements of the follower's base (seeded samples of a floor region, yaw and
pedestal height, or a grid; the cell file's own placement always among them), each judged on
seeded operator-like paths of the leader over the cell's workspace box with the whole method
as ``simulate`` runs it (:mod:`stereotrack.study`). Writes DIR/placements.parquet,
DIR/runs.parquet, DIR/chunks/, DIR/floor_map.png, DIR/proposed_cell.toml; prints the best
placements and where the cell file's own ranks (``--json``: one object). Progress on stderr.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from stereotrack.cli.arguments import seed

__all__ = ["register"]

PROG = "stereotrack study layout"


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("study", help="studies over many simulations (the cell's layout)",
                       description="Studies that run many simulations on Dask (extra 'study').")
    ssub = p.add_subparsers(dest="study_command", metavar="SUBCOMMAND", required=True)
    r = ssub.add_parser("layout", help="where to bolt the follower: placements ranked",
                        description="Judge candidate follower placements on the leader's "
                        "paths (the pointing law, null-space goals, collision avoidance and "
                        "the estimator, as simulate runs them); rank them, draw the floor map, "
                        "write the best as a cell file.")
    r.add_argument("cell", type=Path, nargs="?", default=None,
                   help="the cell file (default: the shipped paper lab)")
    r.add_argument("--out", type=Path, required=True, metavar="DIR", help="results folder")
    r.add_argument("--placements", type=int, default=200, metavar="N",
                   help="sampled candidates (default 200)")
    r.add_argument("--grid", type=int, nargs=4, default=None, metavar=("NX", "NY", "NYAW", "NH"),
                   help="a grid of candidates instead (counts along x, y, yaw, height)")
    r.add_argument("--region", type=float, nargs=4, default=None,
                   metavar=("XMIN", "XMAX", "YMIN", "YMAX"),
                   help="floor region, m (default: inside the cell's walls)")
    r.add_argument("--yaw-deg", type=float, nargs=2, default=(-180.0, 180.0),
                   metavar=("MIN", "MAX"), help="base yaw range (default -180 180)")
    r.add_argument("--height-m", type=float, nargs=2, default=(0.0, 0.6), metavar=("MIN", "MAX"),
                   help="pedestal height range (default 0 0.6)")
    r.add_argument("--paths", type=int, default=20, metavar="M", help="leader paths (default 20)")
    r.add_argument("--duration-s", type=float, default=5.0, help="per path (default 5)")
    r.add_argument("--seed", type=seed, default=0)
    r.add_argument("--estimator", default="kalman", help="target estimate (default kalman)")
    r.add_argument("--delay-ms", type=float, default=8.0, help="measurement delay (default 8)")
    r.add_argument("--noise-mm", type=float, default=0.5, help="measurement noise (default 0.5)")
    r.add_argument("--workspace-points", type=int, default=32,
                   help="static points of the workspace to point at (default 32)")
    r.add_argument("--chunk-placements", type=int, default=0, metavar="C",
                   help="placements per task (default: from the study's size)")
    r.add_argument("--workers", type=int, default=None, metavar="K",
                   help="local worker processes (default: one per core)")
    r.add_argument("--scheduler", default=None, metavar="ADDRESS",
                   help="a running Dask scheduler instead (tcp://host:8786)")
    r.add_argument("--scheduler-timeout-s", type=float, default=5.0, help=argparse.SUPPRESS)
    r.add_argument("--resume", action="store_true",
                   help="continue the study in DIR: compute only the chunks not written")
    r.add_argument("--json", action="store_true", help="print one JSON object")
    r.set_defaults(func=run)


def settings_from_args(args: argparse.Namespace):  # noqa: ANN201
    from stereotrack.cell.cell_file import load_cell_file
    from stereotrack.study import PlacementRegion, StudySettings
    from stereotrack.study.placements import default_region

    if args.region is not None:
        x0, x1, y0, y1 = args.region
        region = PlacementRegion((x0, x1), (y0, y1), tuple(args.yaw_deg), tuple(args.height_m))
    else:
        cell = load_cell_file(args.cell)
        base = default_region(cell.collision, cell.operator.workspace_min_m,
                              cell.operator.workspace_max_m)
        region = base._replace(yaw_deg=tuple(args.yaw_deg), height_m=tuple(args.height_m))
    return StudySettings(region, placements=args.placements,
                         grid=None if args.grid is None else tuple(args.grid), paths=args.paths,
                         duration_s=args.duration_s, seed=args.seed, estimator=args.estimator,
                         delay_s=args.delay_ms / 1e3, noise_m=args.noise_mm / 1e3,
                         workspace_points=args.workspace_points,
                         chunk_placements=args.chunk_placements)


def run(args: argparse.Namespace) -> int:
    from stereotrack.cli.arguments import output_dir
    from stereotrack.study import run_study

    settings = settings_from_args(args)
    output_dir(args.out, "--out")
    result = run_study(args.cell, settings, args.out, workers=args.workers,
                       scheduler=args.scheduler, resume=args.resume,
                       scheduler_timeout_s=args.scheduler_timeout_s,
                       progress=lambda line: print(f"{PROG}: {line}", file=sys.stderr,
                                                   flush=True))
    s = result.summary
    if args.json:
        print(json.dumps(s))
        return 0
    _print_table(result.placements)
    print(f"the cell file's placement ranks {s['lab_rank']} of {s['placements']}")
    print(f"{s['cycles']:.4g} cycles in {s['wall_s']:.1f} s on {s['workers']} worker(s) "
          f"({s['cycles_per_s']:.4g} cycles/s); results_sha256 {s['results_sha256']}")
    print(f"floor map {s['floor_map']}; proposed cell file {s['proposed_cell']}")
    return 0


def _print_table(table: dict, rows: int = 5) -> None:  # noqa: ANN001
    import numpy as np

    head = (f"{'rank':>4s} {'#':>5s} {'x_m':>7s} {'y_m':>7s} {'yaw':>7s} {'h_m':>5s} "
            f"{'score':>6s} {'view':>5s} {'hid':>5s} {'max°':>6s} {'p95°':>6s} {'clear_m':>7s} "
            f"{'traps':>5s}")
    print(head)
    order = np.argsort(table["rank"])
    lab = int(np.flatnonzero(table["placement"] == 0)[0])
    shown = [int(i) for i in order[:rows]] + ([] if lab in order[:rows] else [lab])
    for i in shown:
        print(f"{table['rank'][i]:4d} {table['placement'][i]:5d} {table['x_m'][i]:7.3f} "
              f"{table['y_m'][i]:7.3f} {table['yaw_deg'][i]:7.1f} {table['height_m'][i]:5.2f} "
              f"{table['score'][i]:6.3f} {table['in_view_share'][i]:5.3f} "
              f"{table['sight_blocked_share'][i]:5.3f} {table['max_deg'][i]:6.3f} "
              f"{table['p95_deg'][i]:6.3f} "
              f"{table['min_clearance_m'][i]:7.3f} {table['trap_paths'][i]:5d}")
