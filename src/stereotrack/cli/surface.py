"""``stereotrack surface run``: a tool kept normal to a part's surface along raster passes.

The part is a mesh (``--mesh``, STL/OBJ/PLY, in metres or ``--mesh-units mm``), a shipped
sample (``--sample``), or else the cell file's ``[part]`` (:mod:`stereotrack.cell.part_spec`;
without one ``--sample panel``), placed in the cell by ``--pose X Y Z R P Y`` (metres, degrees,
R = Rz(Y) Ry(P) Rx(R); default the ``[part]``'s pose, or the sample's). The passes are laid
over ``--patch-mm`` in the chart (the sample's, or for a mesh of one's own the plane through
``--chart-centre-mm`` in the part frame seen along the part's -z, passes along its x), or read
from ``--path-csv``. Modes:

* ``--simulate``: the KR 16-2 (or any serial arm's URDF, ``--robot``, its "camera" frame the
  tool's, ``--q0-deg`` where it approaches from) simulated at the RSI cycle, every command
  through the safety layer (:mod:`stereotrack.sim.surface_path_run`);
* ``CELL --emulated`` (the dry run): the cell file's follower over RSI against its emulated
  controller, from its start position, the part placed in the cell's world frame
  (:mod:`stereotrack.cell.surface_run`); ``--in-process`` on simulated time;
* ``CELL`` (no ``--emulated``), the real follower (:mod:`stereotrack.cell.surface_robot`): the
  robot moves only while a person holds the enabling input (``--input gamepad|keyboard``,
  default the cell file's ``[operator] input``); a scripted input is refused, as ``cell run``
  refuses a scripted leader: a script moves emulated robots only. ``--local``: accept any sender
  (an emulated robot on this machine).

``--png PATH``: the paint's thickness over the patch as a colour map (:mod:`stereotrack.
paint_map`); ``--record PATH.mcap``: the finished run, cycle by cycle, with its figures and the
paint (:mod:`stereotrack.recording.surface_recording`; Foxglove, ``stereotrack inspect``);
``--view``: the finished run played back in the browser, the part and its paint in the scene
(:mod:`stereotrack.view.part_scene`).
Prints the figures of :meth:`~stereotrack.sim.surface_path_run.SurfacePathRun.summary`
(``--json``: one object; over RSI also :meth:`~stereotrack.cell.surface_run.SurfaceCellRun.
summary`'s). Exit status 1 when a run over RSI failed, the robot faulted or a command went
beyond a limit; 2 on bad input.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

from stereotrack.cli.realtime_arguments import add_realtime_arguments, realtime_settings
from stereotrack.cli.record_option import add_record_argument
from stereotrack.cli.robot_arguments import add_robot_arguments

__all__ = ["register"]


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("surface", help="keep a tool normal to a part's surface (spray painting)",
                       description="Spray painting and polishing on a part from a mesh "
                       "(paper, eq 25).")
    ssub = p.add_subparsers(dest="surface_command", metavar="SUBCOMMAND", required=True)
    r = ssub.add_parser("run", help="raster passes over a patch of the part: simulated, or "
                        "over RSI against the cell's emulated follower",
                        description="Follow raster passes (or a CSV path) over a part, the "
                        "tool normal to it at the stand-off; print the normal, stand-off and "
                        "speed errors, the paint's uniformity and the cycle time. --simulate: "
                        "the KR 16-2 simulated; CELL --emulated: the cell file's follower over "
                        "RSI against its emulated controller (the dry run: its safety layer, "
                        "the commands beyond a limit, the mesh query against the RSI cycle). "
                        "CELL alone: the real follower, moving only while you hold the "
                        "enabling input (--input gamepad|keyboard); never by a script.")
    r.add_argument("cell", nargs="?", type=Path, default=None, metavar="CELL",
                   help="the cell file whose follower holds the tool (with --emulated "
                   "default the shipped example, paper_lab.toml; without it: the real robot)")
    part = r.add_mutually_exclusive_group()
    part.add_argument("--mesh", type=Path, default=None, metavar="PART",
                      help="the part's mesh (STL, OBJ, PLY; default: the cell file's [part], else "
                      "--sample panel)")
    part.add_argument("--sample", choices=("panel", "elbow"), default=None,
                      help="a shipped part (default: the cell file's [part], else panel)")
    r.add_argument("--mesh-units", choices=("m", "mm"), default="m",
                   help="the mesh file's length unit (default m)")
    r.add_argument("--pose", type=float, nargs=6, default=None,
                   metavar=("X", "Y", "Z", "R", "P", "Yaw"),
                   help="the part in the cell: metres and degrees (default: the cell file's "
                   "[part], else the sample's)")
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
    r.add_argument("--tool-length-mm", type=float, default=0.0,
                   help="from the tool frame to the tool's tip along its axis: the stand-off "
                   "must be longer (default 0: the frame at the tip)")
    r.add_argument("--q0-deg", type=float, nargs="+", default=None,
                   help="joints to approach from (--simulate; the KR 16-2's default: above the "
                   "part; another --robot's: required)")
    mode = r.add_mutually_exclusive_group()
    mode.add_argument("--simulate", action="store_true", help="simulate the KR 16-2")
    mode.add_argument("--emulated", action="store_true",
                      help="over RSI against the cell file's follower, emulated (the dry run)")
    r.add_argument("--in-process", action="store_true",
                   help="with --emulated: on simulated time in one process (no sockets)")
    r.add_argument("--input", choices=("gamepad", "keyboard"), default=None,
                   help="the robot moves only while you hold the enabling input (the "
                   "gamepad's dead-man button, the keyboard); default: the real follower the "
                   "cell file's [operator] input, the emulated one the path by itself")
    r.add_argument("--local", action="store_true",
                   help="the real follower's run: accept datagrams from any sender (an "
                   "emulated robot on this machine)")
    r.add_argument("--png", type=Path, default=None, metavar="PATH.png",
                   help="write the paint's thickness over the patch as a colour map, the tool's "
                   "path over it")
    r.add_argument("--json", action="store_true", help="print one JSON object")
    r.add_argument("--view", action="store_true",
                   help="play the finished run back in the browser viewer, the part and its "
                   "paint in the scene (extra 'view'; Ctrl-C stops)")
    r.add_argument("--port", type=int, default=8080, help="viewer port on 127.0.0.1 (--view)")
    r.add_argument("--no-browser", action="store_true", help="do not open a browser (--view)")
    r.add_argument("--view-seconds", type=float, default=None, help=argparse.SUPPRESS)
    add_record_argument(r)
    add_robot_arguments(r, role="tool-holding (--simulate; its camera frame is the tool's)")
    add_realtime_arguments(r, who="the server and the emulated follower (--emulated)")
    r.set_defaults(func=run)


def _positive(name: str, value: float) -> float:
    from stereotrack.errors import InvalidInputError

    if not (math.isfinite(value) and value > 0):
        raise InvalidInputError(name, "a finite value > 0", f"{value}")
    return value


def _check_mode(args: argparse.Namespace) -> None:
    """The mode, refused before any file is read (module docstring)."""
    from stereotrack.errors import InvalidInputError

    if args.simulate:
        if args.cell is not None or args.in_process or args.input is not None:
            raise InvalidInputError("--simulate", "no CELL and no --in-process (the simulated "
                                    "KR 16-2; a cell's follower: CELL --emulated)",
                                    f"{args.cell or args.input or '--in-process'}")
        return
    own_robot = [o for o, v in (("--robot", args.robot != "kr16_2"),
                                ("--camera-frame", args.camera_frame is not None),
                                ("--camera-link", args.camera_link is not None),
                                ("--lock-joints", bool(args.lock_joints))) if v]
    if own_robot:
        raise InvalidInputError(own_robot[0], "with --simulate (over RSI the cell file's "
                                "follower holds the tool)", own_robot[0])
    if not args.emulated and args.cell is None:
        raise InvalidInputError(
            "mode", "--simulate, CELL --emulated (the dry run against the cell's emulated "
            "follower), or CELL (the real follower, held by a person's enabling input)",
            "neither")
    if args.q0_deg is not None:
        raise InvalidInputError("--q0-deg", "none over RSI (the robot starts at the cell "
                                "file's follower start_deg)", f"{args.q0_deg}")
    if args.local and args.emulated:
        raise InvalidInputError("--local", "the real follower's run (the emulated one is on "
                                "loopback anyway)", "--local --emulated")
    if not args.emulated and args.in_process:
        raise InvalidInputError("--in-process", "with --emulated (the real follower runs on "
                                "its own clock)", "--in-process")
    if args.input is not None and args.in_process:
        raise InvalidInputError("--input", "a run over loopback (a person's input runs on the "
                                "wall clock), without --in-process", f"--input {args.input}")


def run(args: argparse.Namespace) -> int:
    from stereotrack.cli.robot_arguments import joints_deg_to_rad, robot_from_args
    from stereotrack.deposition import SprayCone
    from stereotrack.errors import InvalidInputError
    from stereotrack.mesh_samples import SAMPLES, load_sample, sample_path
    from stereotrack.mesh_surface import load_mesh
    from stereotrack.rsi.pc.factory import T_from_xyz_rpy
    from stereotrack.sim.surface_path_run import SurfacePathSettings, run_surface_path
    from stereotrack.tool_path import Chart, patch_vertices, path_from_csv, raster_path

    _check_mode(args)
    if args.png is not None and args.png.suffix.lower() != ".png":
        raise InvalidInputError("--png", "a file name ending in .png", str(args.png))
    if args.view:  # before the run, as --record's file
        from stereotrack.view.extras import require

        require("viser", "view", "the viewer (--view)")
    if args.record is not None:  # before the run: a recording it would lose is refused
        from stereotrack.cli.record_option import check_extra, check_target, recorder_options

        check_extra()
        check_target(args)
        recorder_options(args)
    realtime = realtime_settings(args)
    standoff = _positive("--standoff-mm", args.standoff_mm) / 1e3
    spacing = _positive("--spacing-mm", args.spacing_mm) / 1e3
    speed = _positive("--speed-mm-s", args.speed_mm_s) / 1e3
    tool = args.tool_length_mm
    if not (math.isfinite(tool) and tool >= 0):
        raise InvalidInputError("--tool-length-mm", "a finite length >= 0", f"{tool}")
    if standoff * 1e3 <= tool:
        raise InvalidInputError("--standoff-mm", f"longer than the tool (--tool-length-mm "
                                f"{tool:g}): the tool would be driven into the part",
                                f"{args.standoff_mm:g}")
    part = _cell_part(args)
    mesh_file, units = (args.mesh, args.mesh_units) if args.mesh is not None else (
        (part.path, part.units) if part is not None and part.sample is None else (None, "m"))
    sample = None if mesh_file is not None else SAMPLES[
        args.sample or (part.sample if part is not None else None) or "panel"]
    pose = args.pose if args.pose is not None else part.pose if part is not None else (
        (*sample.pose_xyz_m, *sample.pose_rpy_deg) if sample else (1.05, 0, 0.65, 0, 0, 0))
    if not all(math.isfinite(v) for v in pose):
        raise InvalidInputError("--pose", "six finite numbers", f"{list(pose)}")
    T = T_from_xyz_rpy(tuple(pose[:3]), tuple(pose[3:]))
    if sample is None:
        surface = load_mesh(mesh_file, T, 1e-3 if units == "mm" else 1.0)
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
    settings = SurfacePathSettings(
        standoff_m=standoff, speed_m_s=speed, period_s=_positive("--period-ms",
                                                                 args.period_ms) / 1e3,
        cone=SprayCone(args.spray_half_angle_deg, args.spray_beta), tool_length_m=tool / 1e3)
    patch = patch_vertices(surface, chart, L, W)
    head = {"mesh": str(mesh_file.name), "pose": list(pose)}

    def after_run(run, robot, summary, cell=None) -> None:  # noqa: ANN001 - a SurfacePathRun
        """``--record``, ``--png`` and ``--view`` of the finished run (``cell``: the viewer's
        sim Cell, None: the robot in the paper's)."""
        if args.record is not None:
            _record(args, run, robot, surface, summary)
        _png(run)
        if args.view:
            _view(args, run, robot, surface, patch, path, cell)

    def _png(run) -> None:  # noqa: ANN001
        if args.png is None:
            return
        from stereotrack.paint_map import save_paint_map

        try:
            written = save_paint_map(args.png, chart, surface, patch, run.thickness, path,
                                     title=head["mesh"])
        except InvalidInputError as exc:
            print(f"stereotrack surface run: no paint map: {exc}", file=sys.stderr)
            return
        print(f"stereotrack surface run: the paint map: {written}", file=sys.stderr)

    if args.emulated or args.cell is not None:
        return _over_rsi(args, surface, path, patch, settings, head, realtime, after_run)
    robot = robot_from_args(args)
    if args.q0_deg is None and args.robot != "kr16_2":
        raise InvalidInputError("--q0-deg", f"the {robot.n_joints} joints (deg) to approach "
                                f"the part from, for a robot other than the KR 16-2", "none")
    q0 = args.q0_deg if args.q0_deg is not None else (
        sample.q0_deg if sample else SAMPLES["panel"].q0_deg)
    result = run_surface_path(robot, surface, path, patch,
                              joints_deg_to_rad(robot, list(q0), "--q0-deg"), settings)
    summary = {**head, **result.summary()}
    _print(summary, args.json)
    after_run(result, robot, summary)
    for kind, cycles in result.clamped_cycles.items():
        print(f"stereotrack surface run: the safety layer clipped {kind} in {cycles} cycles",
              file=sys.stderr)
    return 0


def _view(args: argparse.Namespace, run, robot, surface, patch, path, cell) -> None:  # noqa: ANN001
    """``--view``: the run played back, the part, its paint and the path in the scene
    (:mod:`stereotrack.view.part_scene`)."""
    from stereotrack.sim.cell import Cell, paper_cell
    from stereotrack.view import serve_run
    from stereotrack.view.part_scene import add_part, surface_replay

    cell = cell or Cell(robot, paper_cell().leader)
    serve_run(surface_replay(run, robot), cell=cell, port=args.port,
              open_browser=not args.no_browser, max_wall_s=args.view_seconds,
              announce=lambda url: print(f"stereotrack surface run: viewer at {url} (Ctrl-C "
                                         "stops)", file=sys.stderr, flush=True),
              on_open=lambda viewer: add_part(viewer, surface, patch, run.thickness, path))


def _record(args: argparse.Namespace, run, robot, surface, summary: dict) -> None:  # noqa: ANN001
    """``--record``: the finished run into the file (:mod:`stereotrack.recording.
    surface_recording`), one line on stderr."""
    from stereotrack.cli.record_option import recorder_options, report_line
    from stereotrack.recording.surface_recording import write_surface_run

    config = {k: (str(v) if isinstance(v, Path) else v) for k, v in vars(args).items()
              if k != "func"}
    report = write_surface_run(args.record, run, robot, surface, summary, config,
                               options=recorder_options(args))
    print(f"stereotrack surface run: {report_line(report, args.record)}", file=sys.stderr)


def _cell_part(args: argparse.Namespace):  # noqa: ANN202 - PartSpec | None
    """The cell file's ``[part]`` (:mod:`stereotrack.cell.part_spec`), unless ``--mesh`` or
    ``--sample`` names the part (None: neither a cell nor its part)."""
    if args.mesh is not None or args.sample is not None or args.cell is None:
        return None
    from stereotrack.cell import load_cell_file

    return load_cell_file(args.cell).part


def _print(summary: dict, as_json: bool) -> None:
    from stereotrack.json_figures import dumps

    if as_json:
        print(dumps(summary, indent=None))
    else:
        for key, value in summary.items():
            print(f"{key:26s} {json.dumps(value)}")


def _over_rsi(args: argparse.Namespace, surface, path, patch, settings, head: dict,  # noqa: ANN001
              realtime, after_run) -> int:  # noqa: ANN001
    """The dry run against the cell's emulated follower, or the real follower held by a
    person's input; exit status 1 on a failure, a fault or a command beyond a limit."""
    from stereotrack.cell import load_cell_file
    from stereotrack.cell.operator_input import require_human_input
    from stereotrack.cell.run import operator_input
    from stereotrack.cell.surface_robot import run_surface_robot
    from stereotrack.cell.surface_run import run_surface_cell
    from stereotrack.cli.log_lines import flush_repeated_warnings
    from stereotrack.sim.cell import Cell

    cell = load_cell_file(args.cell)
    kind = args.input or (None if args.emulated else cell.operator.input)
    if not args.emulated:  # before any device or socket is opened
        require_human_input(kind, "--input" if args.input else f"{cell.source}: [operator] "
                            "input", "a script moves the emulated follower only: --emulated")
    operator = None if kind is None else operator_input(cell, kind)
    try:
        if args.emulated:
            result = run_surface_cell(cell, surface, path, patch, settings,
                                      in_process=args.in_process, realtime=realtime,
                                      operator=operator)
        else:
            result = run_surface_robot(cell, surface, path, patch, settings, operator,
                                       input_kind=kind, local=args.local, realtime=realtime)
    finally:
        if operator is not None:
            operator.close()
    flush_repeated_warnings()
    summary = {**head, "cell": cell.source, **result.summary()}
    _print(summary, args.json)
    robot = cell.follower_robot()
    after_run(result.run, robot, summary, Cell(robot, cell.leader_robot()))
    problems = [p for p in (result.failure,) if p]
    if result.run.commands_beyond_limits:
        problems.append(f"{result.run.commands_beyond_limits} commands beyond the safety "
                        "layer's limits")
    for p in problems:
        print(f"stereotrack surface run: {p}", file=sys.stderr)
    return 1 if problems else 0
