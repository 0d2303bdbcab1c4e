"""``stereotrack surface run``: a tool kept normal to a part's surface along raster passes.

The part is a mesh (``--mesh``, STL/OBJ/PLY, in metres or ``--mesh-units mm``; without it a
shipped sample, ``--sample panel`` by default) placed in the cell by ``--pose X Y Z R P Y``
(metres, degrees, R = Rz(Y) Ry(P) Rx(R)). The passes are laid over ``--patch-mm`` in the chart
(the sample's, or for a mesh of one's own the plane through ``--chart-centre-mm`` in the part
frame seen along the part's -z, passes along its x), or read from ``--path-csv``. Only
``--simulate`` is built: the follower is simulated at the RSI cycle, every command through the
safety layer. Prints the figures of :meth:`~stereotrack.sim.surface_path_run.SurfacePathRun.
summary` (``--json``: one object).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

__all__ = ["register"]


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("surface", help="keep a tool normal to a part's surface (spray painting)",
                       description="Spray painting and polishing on a part from a mesh "
                       "(paper, eq 25).")
    ssub = p.add_subparsers(dest="surface_command", metavar="SUBCOMMAND", required=True)
    r = ssub.add_parser("run", help="raster passes over a patch of the part, simulated",
                        description="Follow raster passes (or a CSV path) over a part, the "
                        "tool normal to it at the stand-off; print the normal, stand-off and "
                        "speed errors, the paint's uniformity and the cycle time.")
    part = r.add_mutually_exclusive_group()
    part.add_argument("--mesh", type=Path, default=None, metavar="PART",
                      help="the part's mesh (STL, OBJ, PLY)")
    part.add_argument("--sample", choices=("panel", "elbow"), default=None,
                      help="a shipped part (default: panel)")
    r.add_argument("--mesh-units", choices=("m", "mm"), default="m",
                   help="the mesh file's length unit (default m)")
    r.add_argument("--pose", type=float, nargs=6, default=None,
                   metavar=("X", "Y", "Z", "R", "P", "Yaw"),
                   help="the part in the cell: metres and degrees (default: the sample's)")
    r.add_argument("--chart-centre-mm", type=float, nargs=3, default=(0.0, 0.0, 0.0),
                   metavar=("X", "Y", "Z"), help="a mesh's patch centre, part frame")
    r.add_argument("--patch-mm", type=float, nargs=2, default=None, metavar=("L", "W"),
                   help="patch length along the passes and width across (default: sample's)")
    r.add_argument("--direction-deg", type=float, default=0.0,
                   help="turn the passes about the view (default 0)")
    r.add_argument("--path-csv", type=Path, default=None,
                   help="a path of rows x_mm,y_mm,z_mm[,spray] (part frame) instead of passes")
    r.add_argument("--standoff-mm", type=float, default=250.0, help="default 250")
    r.add_argument("--spacing-mm", type=float, default=50.0, help="between passes (default 50)")
    r.add_argument("--margin-mm", type=float, default=30.0,
                   help="passes run on beyond the patch (default 30)")
    r.add_argument("--speed-mm-s", type=float, default=200.0, help="along the path (default 200)")
    r.add_argument("--spray-half-angle-deg", type=float, default=20.0, help="default 20")
    r.add_argument("--spray-beta", type=float, default=2.0,
                   help="footprint profile (1 flat, 2 parabolic; default 2)")
    r.add_argument("--period-ms", type=float, default=4.0, help="control period (default 4)")
    r.add_argument("--q0-deg", type=float, nargs="+", default=None,
                   help="joints to approach from (default: above the part)")
    r.add_argument("--simulate", action="store_true", help="simulate (the only mode built)")
    r.add_argument("--json", action="store_true", help="print one JSON object")
    r.set_defaults(func=run)


def _positive(name: str, value: float) -> float:
    from stereotrack.errors import InvalidInputError

    if not (math.isfinite(value) and value > 0):
        raise InvalidInputError(name, "a finite value > 0", f"{value}")
    return value


def run(args: argparse.Namespace) -> int:
    import numpy as np

    from stereotrack.deposition import SprayCone
    from stereotrack.errors import InvalidInputError
    from stereotrack.mesh_samples import SAMPLES, load_sample, sample_path
    from stereotrack.mesh_surface import load_mesh
    from stereotrack.robot import load_robot
    from stereotrack.rsi.pc.factory import T_from_xyz_rpy
    from stereotrack.sim.surface_path_run import SurfacePathSettings, run_surface_path
    from stereotrack.tool_path import Chart, patch_vertices, path_from_csv, raster_path

    if not args.simulate:
        raise InvalidInputError("mode", "--simulate (a cell over RSI is not built yet)",
                                "no --simulate")
    standoff = _positive("--standoff-mm", args.standoff_mm) / 1e3
    spacing = _positive("--spacing-mm", args.spacing_mm) / 1e3
    speed = _positive("--speed-mm-s", args.speed_mm_s) / 1e3
    sample = SAMPLES[args.sample or "panel"] if args.mesh is None else None
    pose = args.pose if args.pose is not None else (
        (*sample.pose_xyz_m, *sample.pose_rpy_deg) if sample else (1.05, 0, 0.65, 0, 0, 0))
    if not all(math.isfinite(v) for v in pose):
        raise InvalidInputError("--pose", "six finite numbers", f"{list(pose)}")
    T = T_from_xyz_rpy(tuple(pose[:3]), tuple(pose[3:]))
    if sample is None:
        mesh_file = args.mesh
        surface = load_mesh(mesh_file, T, 1e-3 if args.mesh_units == "mm" else 1.0)
    else:
        mesh_file = sample_path(sample.name)
        surface = load_sample(sample.name, T)
    if sample is not None:
        chart = Chart.in_part(surface, sample.chart_centre_part_m, sample.chart_view_part,
                              sample.chart_u_part, args.direction_deg)
    else:
        chart = Chart.in_part(surface, tuple(v / 1e3 for v in args.chart_centre_mm),
                              (0.0, 0.0, -1.0), (1.0, 0.0, 0.0), args.direction_deg)
    L_mm, W_mm = args.patch_mm if args.patch_mm is not None else (
        sample.patch_mm if sample else (300.0, 200.0))
    L, W = _positive("--patch-mm L", L_mm) / 1e3, _positive("--patch-mm W", W_mm) / 1e3
    if args.path_csv is not None:
        path = path_from_csv(surface, args.path_csv)
    else:
        path = raster_path(surface, chart, L, W, spacing, args.margin_mm / 1e3)
    robot = load_robot("kr16_2")
    q0 = args.q0_deg if args.q0_deg is not None else (
        sample.q0_deg if sample else SAMPLES["panel"].q0_deg)
    settings = SurfacePathSettings(
        standoff_m=standoff, speed_m_s=speed, period_s=_positive("--period-ms",
                                                                 args.period_ms) / 1e3,
        cone=SprayCone(args.spray_half_angle_deg, args.spray_beta))
    result = run_surface_path(robot, surface, path, patch_vertices(surface, chart, L, W),
                              np.radians(np.asarray(q0, dtype=float)), settings)
    summary = {"mesh": str(mesh_file.name), "pose": list(pose), **result.summary()}
    if args.json:
        print(json.dumps(summary))
    else:
        for key, value in summary.items():
            print(f"{key:22s} {json.dumps(value)}")
    for kind, cycles in result.clamped_cycles.items():
        print(f"stereotrack surface run: the safety layer clipped {kind} in {cycles} cycles",
              file=sys.stderr)
    return 0
