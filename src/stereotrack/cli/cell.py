"""``stereotrack cell``: the real cell from its cell file: ``robot-files`` (the files for the
robots' controllers), ``check`` (the commissioning dry run against emulated controllers),
``run`` (both robots, the operator driving the leader), ``keys`` (the remote link's)."""

from __future__ import annotations

import argparse
import sys
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from stereotrack.cli.realtime_arguments import add_realtime_arguments, realtime_settings
from stereotrack.cli.record_option import (
    add_record_argument,
    cell_text,
    per_run_recording,
    recording,
)
from stereotrack.cli.ros2_option import add_ros2_arguments, check_ros2_arguments, ros2_bridge
from stereotrack.json_figures import dumps as json_dumps

__all__ = ["register"]


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("cell", help="the real cell from its cell file: controller files, "
                       "dry run, run",
                       description="Work from the cell file (stereotrack.cell.cell_file): one "
                       "TOML file for both robots, the camera, the target and the operator.")
    cell = p.add_subparsers(dest="cell_command", metavar="SUBCOMMAND", required=True)
    r = cell.add_parser(
        "robot-files", help="write what goes onto each robot's controller",
        description="Write, for the follower and the leader, the files for the robot's "
        "controller, from the cell file: the KRL program (.src, .dat), the RSI context of the "
        "robot's rsi_version (KR C4: .rsix for RSI 4.x / 5.x; .rsi, .rsi.diagram and .rsi.xml "
        "for RSI 3.x) and the ethernet XML, with the addresses, "
        "port, SENTYPE, correction element, HOLDON, correction window, monitor and Timeout of "
        "the cell file; and DIR/README.md: where each file goes, for which RSI version, what "
        "to check on the controller. Lists the files written, one per line.")
    r.add_argument("cell", nargs="?", type=Path, default=None, metavar="CELL",
                   help="the cell file (default: the shipped example, paper_lab.toml)")
    r.add_argument("--out", type=Path, required=True, metavar="DIR",
                   help="write into DIR (created if needed): DIR/README.md, DIR/follower/, "
                   "DIR/leader/")
    r.add_argument("--check", action="store_true",
                   help="then lint what was written (KRL blocks and declarations, the files "
                   "referenced) and read it back against the cell file; exit status 1 on a "
                   "problem")
    r.set_defaults(func=_robot_files)
    _register_check(cell)
    _register_run(cell)
    from stereotrack.cli.cell_keys import register_keys

    register_keys(cell)
    from stereotrack.cli.cell_calibrate import register_calibrate

    register_calibrate(cell)


def _register_check(cell: argparse._SubParsersAction) -> None:
    c = cell.add_parser(
        "check", help="the commissioning dry run: the cell file against emulated controllers",
        description="Generate the controller files, lint them and read them back against the "
        "cell file, then run the cell against two emulated controllers (KR C4 or KR C2, as the "
        "file says) set up from those files, with a scripted operator driving the leader up to "
        "the file's max speed and cutting its input (the dead-man), once per target estimate "
        "(commanded-motion feedforward, measured-only Kalman, P = 0) on the same motion. Prints "
        "a verdict table; exit status 1 unless every check passes.")
    c.add_argument("cell", nargs="?", type=Path, default=None, metavar="CELL",
                   help="the cell file (default: the shipped example, paper_lab.toml)")
    c.add_argument("--duration-s", type=float, default=60.0, metavar="S",
                   help="each run's length (default 60)")
    c.add_argument("--controller", choices=("krc4", "krc2"), default=None,
                   help="both robots as this controller kind (default: the file's)")
    c.add_argument("--in-process", action="store_true",
                   help="on simulated time in one process (no sockets, no clocks)")
    c.add_argument("--out", type=Path, default=None, metavar="DIR",
                   help="keep the generated controller files in DIR (default: a temporary "
                   "folder)")
    c.add_argument("--seed", type=int, default=0, help="the scripted operator's seed")
    _target_option(c, "one run with the emulated camera: the marker rendered from the robots' "
                   "measured joints and measured in a process of its own (default: leader, "
                   "its three estimates)")
    c.add_argument("--json", action="store_true", help="print one JSON object instead")
    add_realtime_arguments(c, who="the server and both emulated controllers (over loopback)")
    _view_options(c)
    add_record_argument(c)  # one file per run: PATH-commanded.mcap, PATH-kalman.mcap, ...
    c.set_defaults(func=_check)


def _register_run(cell: argparse._SubParsersAction) -> None:
    r = cell.add_parser(
        "run", help="both robots, the operator driving the leader",
        description="Serve both robots of the cell file over RSI (each on its server_ip:port, "
        "accepting only its robot_ip), the follower keeping its camera on the leader's target "
        "point with the commanded-motion feedforward, the leader driven by the operator "
        "through the dead-man: a gamepad or the keyboard on this machine, or the station "
        "(--remote). A scripted leader is refused (it would move with nobody at its controls) "
        "but with --scripted-leader-no-operator (emulated robots). Stops on SIGINT/SIGTERM "
        "(braking both to rest) or after --duration-s.")
    r.add_argument("cell", nargs="?", type=Path, default=None, metavar="CELL",
                   help="the cell file (default: the shipped example, paper_lab.toml)")
    r.add_argument("--input", choices=("gamepad", "keyboard", "scripted"), default=None,
                   help="the operator input (default: the file's); scripted only with "
                   "--scripted-leader-no-operator")
    r.add_argument("--scripted-leader-no-operator", action="store_true",
                   help="take the scripted input: the leader moves by itself, with no operator "
                   "and no enabling button (emulated robots, e.g. with --local)")
    r.add_argument("--duration-s", type=float, default=None, metavar="S",
                   help="stop after S seconds (default: until SIGINT/SIGTERM)")
    r.add_argument("--local", action="store_true",
                   help="accept datagrams from any sender (emulated robots on this machine)")
    r.add_argument("--stats-json", type=Path, default=None, metavar="PATH",
                   help="write both robots' statistics as JSON")
    r.add_argument("--remote", default=None, metavar="ENDPOINT",
                   help="the operator at a remote station (stereotrack station --connect): "
                   "listen on this Zenoh endpoint, e.g. quic/0.0.0.0:7447 (with --keys; "
                   "udp/... with --insecure; extra 'remote'; docs/remote.md)")
    _target_option(r, "the camera of --camera SOURCE; without it the emulated camera (it "
                   "renders the marker from the measured joints), for emulated robots only "
                   "(--local, or --remote --simulated): on real robots refused", ros2=True)
    add_ros2_arguments(r, target=False)
    r.add_argument("--camera", default=None, metavar="SOURCE",
                   help="with --target vision|fused: the follower's camera, any source --video "
                   "takes (a device, DEVICE,DEVICE, a video file, gst:PIPELINE, MODULE:FACTORY) "
                   "at the cell file's camera size; its frames placed at the follower's "
                   "measured pose at their capture and measured in a thread of their own")
    r.add_argument("--simulated", action="store_true",
                   help="the simulated cell (emulated robots in this process): with --remote, "
                   "driven from the station; with --ros2 alone, the leader on the scripted "
                   "motion, the cell on ROS 2")
    r.add_argument("--video", default=None, metavar="SOURCE",
                   help="with --remote: the live video to the station (H.264 over WebRTC, "
                   "signalling over the link) from SOURCE: simulated, synthetic, a device, a "
                   "GStreamer pipeline, module:factory (extra 'video'; docs/remote.md)")
    add_realtime_arguments(r, who="the server")
    from stereotrack.cli.cell_keys import add_link_arguments

    add_link_arguments(r)
    _view_options(r)
    add_record_argument(r)
    r.set_defaults(func=_run)


def _target_option(p: argparse.ArgumentParser, vision: str, *, ros2: bool = False) -> None:
    p.add_argument("--target", choices=("leader", "vision", "fused", *(("ros2",) if ros2 else ())),
                   default="leader",
                   help="where the follower's target comes from: leader (the leader's measured "
                   "joints and commanded motion), vision (the leader's marker measured in the "
                   "follower's stereo camera), fused (both in one filter)"
                   + (", ros2 (a geometry_msgs/PointStamped on /stereotrack/target_in in world "
                      "or a robot's base_link; needs --ros2; no sample for the target "
                      "watchdog's 0.1 s: the follower holds)" if ros2 else "")
                   + "; vision and fused: " + vision)


def _view_options(p: argparse.ArgumentParser) -> None:
    from stereotrack.cli.arguments import tcp_port

    p.add_argument("--view", action="store_true",
                   help="show the cell in the browser viewer (extra 'view')")
    p.add_argument("--port", type=tcp_port, default=8080, help="viewer port on 127.0.0.1")
    p.add_argument("--no-browser", action="store_true", help="do not open a browser (--view)")


@contextmanager
def _viewer(args: argparse.Namespace, cell, label: str):  # noqa: ANN001, ANN202
    """The cell file's robots in the viewer when ``--view``; yields the live callback or None."""
    if not args.view:
        yield None
        return
    from stereotrack.cli.live_view import live_viewer
    from stereotrack.sim import Cell

    with live_viewer(Cell(cell.follower_robot(), cell.leader_robot()), args.port,
                     not args.no_browser, label) as put:
        yield put


def _check(args: argparse.Namespace) -> int:
    import math

    from stereotrack.cell import load_cell_file
    from stereotrack.cell.check import TARGET_RUNS, check_cell
    from stereotrack.cli.arguments import output_dir
    from stereotrack.cli.log_lines import flush_repeated_warnings
    from stereotrack.errors import InvalidInputError

    if not (math.isfinite(args.duration_s) and 5.0 <= args.duration_s <= 3600.0):
        raise InvalidInputError("--duration-s", "5..3600 s (the dead-man cut needs a few "
                                "seconds)", f"{args.duration_s}")
    cell = load_cell_file(args.cell)
    if args.out is not None:
        output_dir(args.out, "--out")
    if args.view and args.in_process:
        raise InvalidInputError("--view", "a run over loopback (without --in-process)",
                                "--in-process")
    realtime = realtime_settings(args)
    with _viewer(args, cell, "stereotrack cell check") as put:
        report = check_cell(cell, args.duration_s, controller=args.controller,
                            in_process=args.in_process, files_dir=args.out, seed=args.seed,
                            on_live=put, record=per_run_recording(args, "cell check", args.cell,
                                                          TARGET_RUNS[args.target]),
                            realtime=realtime, target=args.target)
    flush_repeated_warnings()
    if args.json:
        print(json_dumps(report.to_dict()))
    else:
        print(report.format_text())
    return 0 if report.passed else 1


def _run(args: argparse.Namespace) -> int:
    from stereotrack.cell import load_cell_file
    from stereotrack.cli.arguments import output_file

    if args.stats_json is not None:
        output_file(args.stats_json, "--stats-json")
    realtime = realtime_settings(args)
    _check_run_target(args)
    cell = load_cell_file(args.cell)
    _check_run_input(args, cell)
    check_ros2_arguments(args)
    camera = None if args.camera is None else _camera_feed(args.camera, cell)
    with ros2_bridge(args) as bridge:
        source = bridge.target_source() if args.target == "ros2" else None
        return _run_with(args, cell, realtime, bridge, source, camera)


def _run_with(args: argparse.Namespace, cell, realtime, bridge, source,  # noqa: ANN001
              camera) -> int:  # noqa: ANN001
    """``cell run`` once its checks passed: on the remote link, the simulated cell on ROS 2, or
    both robots over RSI (``bridge``: the ROS 2 bridge or None; ``source``: the follower's
    target source instead of the leader's point, or None: ``--target ros2``; ``camera``: the
    feed of ``--camera``, or None)."""
    from stereotrack.cell.run import run_cell
    from stereotrack.cli.log_lines import flush_repeated_warnings

    image = args.target if args.target in ("vision", "fused") else "leader"
    if args.remote is not None:
        from stereotrack.cli.cell_keys import cell_link_security
        from stereotrack.remote.cell_side import run_remote_cell
        from stereotrack.remote.session import parse_endpoint

        endpoint = parse_endpoint(args.remote, "--remote")
        video = None
        if args.video is not None:
            from stereotrack.video.video_spec import VideoSpec

            # the cell file's camera (size, eyes, rate); on one machine, loopback candidates
            video = VideoSpec(args.video, None, loopback=any(
                h in endpoint for h in ("127.0.0.1", "localhost", "[::1]")),
                server_cpu=realtime.cpu)
        security = cell_link_security(args, cell)
        if args.simulated:  # refused in _check_run_input when recording
            out = run_remote_cell(cell, endpoint, simulated=True, duration_s=args.duration_s,
                                  local=args.local, realtime=realtime, security=security,
                                  video=video, ros2=bridge, target=image,
                                  target_source=source)
        else:
            with recording(args, "cell run", cell_file=cell_text(args.cell)) as rec:
                out = run_remote_cell(cell, endpoint, simulated=False,
                                      duration_s=args.duration_s, local=args.local,
                                      realtime=realtime, security=security, video=video,
                                      recorder=rec, ros2=bridge, target_source=source)
        print(json_dumps(out))
        if out.get("failure"):
            print(f"stereotrack cell run: {out['failure']}", file=sys.stderr)
            return 1
        return 0
    if args.simulated:  # with --ros2 alone (_check_run_input)
        from stereotrack.cli.cell_simulated import run_simulated_cell

        out = run_simulated_cell(
            cell, duration_s=args.duration_s, ros2=bridge, target=source,
            rt_priority=realtime.rt_priority, ready=lambda: print(
                "stereotrack cell run: the simulated cell on ROS 2, domain "
                f"{bridge.options.domain_id}", flush=True))
        print(json_dumps(out))
        return 1 if out["faults"] else 0
    with _viewer(args, cell, "stereotrack cell run") as put, recording(
            args, "cell run", cell_file=cell_text(args.cell)) as rec:
        summary = run_cell(cell, input_kind=args.input, duration_s=args.duration_s,
                           local=args.local, on_live=put, recorder=rec, realtime=realtime,
                           scripted_leader_no_operator=args.scripted_leader_no_operator,
                           ros2=bridge, target=image, camera=camera, target_source=source)
    flush_repeated_warnings()
    print(summary.format_text())
    if args.stats_json is not None:
        args.stats_json.write_text(json_dumps(summary.to_dict()))
    failure = summary.failure()
    if failure is not None:
        print(f"stereotrack cell run: {failure}", file=sys.stderr)
        return 1
    return 0


def _check_run_target(args: argparse.Namespace) -> None:
    """``--target vision|fused`` needs the follower's camera: the emulated one renders only for
    emulated robots (``--local``, or the simulated cell: ``--remote --simulated``); real
    robots would need a real camera source, and none is configured (refused before any
    socket, process or file is opened, rather than pretending with pictures of robots that
    are not there)."""
    from stereotrack.errors import InvalidInputError

    if args.camera is not None:
        if args.target not in ("vision", "fused"):
            raise InvalidInputError("--camera", f"with --target vision or fused (the "
                                    f"{args.target} target takes no camera)",
                                    f"--camera {args.camera}")
        if args.remote is not None:
            raise InvalidInputError("--camera", "without --remote (the remote cell's target "
                                    "camera is not wired yet)", f"--camera {args.camera}")
        return
    if args.target in ("leader", "ros2") or (args.remote is not None and args.simulated):
        return
    if args.remote is not None or not args.local:
        raise InvalidInputError("--target", "a camera source for the follower's images "
                                "(--camera SOURCE): none is configured (the emulated camera "
                                "renders only for emulated robots: --local, or --remote "
                                "--simulated)", f"--target {args.target} on the real cell")


def _camera_feed(spec: str, cell) -> Any:  # noqa: ANN001
    """``--camera SOURCE`` opened at the cell file's camera (refused in one line when it cannot
    be), its frames measured for the target (:class:`~stereotrack.cell.camera_feed.
    CameraFeed`)."""
    from stereotrack.cell.camera_feed import CameraFeed
    from stereotrack.errors import InvalidInputError
    from stereotrack.video.open_source import open_source
    from stereotrack.video.rig import CameraRig
    from stereotrack.video.source_errors import CameraSourceError
    from stereotrack.vision import tracked_point_in_marker_m

    try:
        source = open_source(spec, cell=cell)
    except CameraSourceError as exc:
        raise InvalidInputError("--camera", "a camera (a device, a video file, gst:PIPELINE, "
                                "MODULE:FACTORY) at the cell file's camera size", str(exc)
                                ) from None
    return CameraFeed(source, CameraRig.from_cell(cell), cell.marker,
                      tracked_point_in_marker_m(cell.marker, cell.target_point_m))


def _check_run_input(args: argparse.Namespace, cell) -> None:  # noqa: ANN001
    """Who drives the leader, refused before any socket or file is opened: with ``--remote`` the
    station (no ``--input``); else a person on site, or a script only when named
    (``--scripted-leader-no-operator``; :func:`stereotrack.cell.operator_input.
    require_human_input`)."""
    from stereotrack.cell.operator_input import require_human_input
    from stereotrack.errors import InvalidInputError

    if args.remote is not None:
        if args.simulated and getattr(args, "record", None) is not None:
            raise InvalidInputError("--record", "robots over RSI (the simulated cell is not "
                                    "recorded: `stereotrack simulate --record` records a "
                                    "simulation)", f"--record {args.record} with --simulated")
        given = {"--input": args.input and f"--input {args.input}",
                 "--scripted-leader-no-operator": args.scripted_leader_no_operator
                 and "--scripted-leader-no-operator"}
        for option, got in given.items():
            if got:
                raise InvalidInputError(option, "no on-site input with --remote (the operator "
                                        "is at the station)", got)
        return
    if args.video is not None:
        raise InvalidInputError("--video", "with --remote (the live video goes to the station)",
                                f"--video {args.video} without --remote")
    if args.simulated:
        if not args.ros2:
            raise InvalidInputError("--simulated", "with --remote (the simulated cell driven "
                                    "from a station) or --ros2 (on ROS 2, the leader scripted); "
                                    "emulated robots on this machine with the scripted leader: "
                                    "--local --scripted-leader-no-operator", "neither")
        given = {"--input": args.input not in (None, "scripted") and f"--input {args.input}",
                 "--record": getattr(args, "record", None) is not None and "--record",
                 "--view": args.view and "--view"}
        for option, got in given.items():
            if got:
                raise InvalidInputError(option, "not with --simulated --ros2 (the leader is "
                                        "scripted; the simulated cell is not recorded)", got)
        return
    if args.scripted_leader_no_operator:
        if args.input not in (None, "scripted"):
            raise InvalidInputError("--scripted-leader-no-operator", "no other --input (it "
                                    "drives the leader by a script)", f"--input {args.input}")
        args.input = "scripted"
    else:
        require_human_input(args.input or cell.operator.input,
                            "--input" if args.input else f"{cell.source}: [operator] input",
                            "scripted only with --scripted-leader-no-operator, for emulated "
                            "robots")


def _robot_files(args: argparse.Namespace) -> int:
    from stereotrack.cell import load_cell_file
    from stereotrack.cell.controller_files import check_robot_files, write_robot_files
    from stereotrack.cli.arguments import output_dir

    cell = load_cell_file(args.cell)
    output_dir(args.out, "--out")
    files = write_robot_files(cell, args.out)
    paths = [str(args.out / f.path) for f in files]
    width = max(len(p) for p in paths)
    for path, f in zip(paths, files, strict=True):
        where = "" if f.destination is None else f"  -> {f.destination}"
        print(f"{path:{width}s}  {f.purpose}{where}")
    if not args.check:
        return 0
    problems = check_robot_files(cell, args.out)
    for problem in problems:
        print(f"stereotrack cell robot-files: {problem}", file=sys.stderr)
    print(f"checked {len(files)} files: "
          + ("no problem" if not problems else f"{len(problems)} problems"), file=sys.stderr)
    return 1 if problems else 0
