"""``stereotrack rsi``: drive KUKA robots over RSI (serve), emulate one (emulate), run a whole
cell on loopback (demo) and its 60 s timing benchmark (bench); the field matrix (matrix) is
:mod:`stereotrack.cli.rsi_matrix`."""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
from contextlib import contextmanager
from pathlib import Path

from stereotrack.cli.arguments import tcp_port
from stereotrack.cli.realtime_arguments import add_realtime_arguments, realtime_settings
from stereotrack.cli.record_option import add_alternate_argument, add_record_argument, recording
from stereotrack.cli.ros2_option import add_ros2_arguments, check_ros2_arguments, ros2_bridge
from stereotrack.cli.rsi_matrix import register_matrix

__all__ = ["register"]

_MODES = ("absolute", "relative")


def _host_port(name: str):  # noqa: ANN202 - argparse type factory
    def parse(text: str) -> tuple[str, int]:
        from stereotrack.errors import InvalidInputError
        from stereotrack.rsi.protocol.udp import parse_host_port

        try:
            return parse_host_port(text, name)
        except InvalidInputError as exc:
            raise argparse.ArgumentTypeError(str(exc)) from None

    return parse


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("rsi", help="KUKA RSI: serve a robot, emulate one, demo, benchmark",
                       description="Drive KUKA robots over RSI (Robot Sensor Interface).")
    rsi = p.add_subparsers(dest="rsi_command", metavar="SUBCOMMAND", required=True)
    _register_serve(rsi)
    _register_emulate(rsi)
    _register_demo(rsi)
    _register_bench(rsi)
    register_matrix(rsi)


def _register_serve(rsi: argparse._SubParsersAction) -> None:
    s = rsi.add_parser(
        "serve", help="the real-time external-PC server for one follower robot",
        description="Answer the follower robot's RSI datagrams with pointing corrections. "
        "Exactly one target source: --target-m, --leader-listen or --target-udp.")
    s.add_argument("--listen", type=_host_port("--listen"), default=None, metavar="HOST:PORT",
                   help="address to bind (default: the ethernet config's IP_NUMBER:PORT, else "
                   "127.0.0.1:49152)")
    s.add_argument("--robot-address", default=None, metavar="HOST",
                   help="accept datagrams only from this host (default: the first sender)")
    s.add_argument("--sentype", default=None, help="Sen Type (default: the ethernet config's "
                   "SENTYPE, else ImFree)")
    s.add_argument("--mode", choices=_MODES, default="absolute",
                   help="RSI_ON mode: absolute (AK total, HOLDON=1) or relative (increments, "
                   "HOLDON=0)")
    s.add_argument("--period-ms", type=float, default=4.0,
                   help="RSI cycle: 4 (KR C4) or 12 (KR C2, #IPO)")
    s.add_argument("--robot", default="kr16_2", help="follower robot name or URDF")
    s.add_argument("--task", default="stereographic", help="task parametrization")
    target = s.add_mutually_exclusive_group(required=True)
    target.add_argument("--target-m", type=float, nargs=3, metavar=("X", "Y", "Z"),
                        help="static target in the follower's base frame [m]")
    target.add_argument("--leader-listen", type=_host_port("--leader-listen"),
                        metavar="HOST:PORT", help="follow the leader robot's RSI stream here")
    target.add_argument("--target-udp", type=_host_port("--target-udp"), metavar="HOST:PORT",
                        help="timed target positions over UDP ('T X Y Z [VX VY VZ]')")
    s.add_argument("--duration-s", type=float, default=None, metavar="S",
                   help="stop cleanly after S seconds (default: until SIGINT/SIGTERM)")
    s.add_argument("--ethernet-config", type=Path, default=None, metavar="PATH",
                   help="the robot's RSI ethernet XML (SENTYPE, correction tag, HOLDON, Stop)")
    s.add_argument("--stats-json", type=Path, default=None, metavar="PATH",
                   help="write the timing statistics as JSON")
    s.add_argument("--stop-element", action="store_true",
                   help="without --ethernet-config: the context has a Stop element (as KUKA's "
                   "ROS 2 driver's does), sent as 1 after braking on SIGINT/SIGTERM")
    s.add_argument("--gain-per-s", type=float, default=2.0, help="task gain Kp [1/s]")
    s.add_argument("--speed-fraction", type=float, default=0.5,
                   help="application speed limit as a fraction of the robot's (default 0.5)")
    s.add_argument("--accel-per-s", type=float, default=5.0,
                   help="acceleration bound as a multiple of the speed limit per second")
    s.add_argument("--joint-margin-deg", type=float, default=2.0,
                   help="stay this far inside the joint range")
    s.add_argument("--correction-window-deg", type=float, default=90.0,
                   help="the robot's AXISCORR half-width (ROS context: 90)")
    s.add_argument("--apply-decimals", type=int, default=2, metavar="N",
                   help="the coarsest rounding the robot may apply to the correction (default "
                   "2, seen on some controllers): #RELATIVE increments are multiples of it")
    s.add_argument("--stale-after-s", type=float, default=0.1,
                   help="hold still when the target data is older than this")
    s.add_argument("--leader-base-xyz-m", type=float, nargs=3, default=(0.0, 0.0, 0.0),
                   metavar=("X", "Y", "Z"), help="leader base in the follower's base frame")
    s.add_argument("--leader-base-rpy-deg", type=float, nargs=3, default=(0.0, 0.0, 0.0),
                   metavar=("R", "P", "Y"), help="leader base orientation (roll pitch yaw)")
    s.add_argument("--leader-point-m", type=float, nargs=3, default=(0.0, 0.0, 0.0),
                   metavar=("X", "Y", "Z"), help="target point in the leader's tool0 frame")
    s.add_argument("--leader-robot", default="kr16_2", help="leader robot name or URDF")
    s.add_argument("--leader-estimate", choices=("kalman", "none"), default="kalman",
                   help="the leader's velocity for the feedforward: a Kalman estimate from its "
                   "measured positions (default) or none (P = 0)")
    s.add_argument("--leader-address", default=None, metavar="HOST",
                   help="accept leader datagrams only from this host")
    s.add_argument("--leader-ethernet-config", type=Path, default=None, metavar="PATH",
                   help="the leader's RSI ethernet XML (default: the follower's context)")
    add_realtime_arguments(s, who="the server")
    add_record_argument(s)
    add_ros2_arguments(s, target=False)
    s.set_defaults(func=_serve)


def _register_emulate(rsi: argparse._SubParsersAction) -> None:
    e = rsi.add_parser("emulate", help="an emulated KR C4 / KR C2 robot running RSI",
                       description="Send RSI datagrams to a server on a fixed clock and apply "
                       "its corrections like a KUKA controller (see stereotrack.rsi."
                       "emulated_robot).")
    e.add_argument("--target", type=_host_port("--target"), required=True, metavar="HOST:PORT",
                   help="the server's address")
    e.add_argument("--cycle-ms", type=int, choices=(4, 12), default=4,
                   help="4 (KR C4) or 12 (KR C2)")
    e.add_argument("--mode", choices=_MODES, default="absolute")
    e.add_argument("--q0-deg", type=float, nargs=6, default=None, metavar="A",
                   help="start position A1..A6 [deg] (default: 0 -90 90 0 90 0)")
    e.add_argument("--duration-s", type=float, default=None, metavar="S",
                   help="stop after S seconds (default: until RSI stops)")
    e.add_argument("--sentype", default="ImFree")
    e.add_argument("--robot", default="kr16_2")
    e.add_argument("--path", choices=("still", "sweep", "move"), default="still",
                   help="programmed motion: still, a scripted sweep (a leader), or one move to "
                   "rest")
    e.add_argument("--servo-lag-ms", type=float, default=20.0,
                   help="first-order servo lag [ms] (0..200)")
    e.add_argument("--aspos", choices=("static", "setpoint"), default="static",
                   help="ASPos is the programmed position (static) or the current setpoint, "
                   "advancing with the correction (setpoint); real controllers differ")
    e.add_argument("--precision", type=int, default=4, metavar="N",
                   help="decimals of every value sent (the context's Precision; KUKA's "
                   "default 1 sends AIPos in steps of 0.1 deg)")
    e.add_argument("--apply-decimals", type=int, default=None, metavar="N",
                   help="apply the correction rounded to N decimals (default: as received)")
    e.add_argument("--timeout-packets", type=int, default=100,
                   help="RSI stops after this many late answers")
    e.add_argument("--kr-c2-first-packet", action="store_true",
                   help="send KR C2's first <IPOC/>-only datagram")
    e.add_argument("--report-json", type=Path, default=None, metavar="PATH")
    e.add_argument("--rt-priority", type=int, default=None, metavar="N",
                   help="run with SCHED_FIFO real-time priority N")
    e.set_defaults(func=_emulate)


def _register_demo(rsi: argparse._SubParsersAction) -> None:
    d = rsi.add_parser("demo", help="leader and follower emulated on loopback, live figures",
                       description="Two emulated robots on loopback: a leader on a scripted "
                       "path and a follower keeping its camera on the leader's tool.")
    _cell_options(d, duration=20.0)
    d.add_argument("--view", action="store_true",
                   help="show the cell in the browser viewer (extra 'view')")
    d.add_argument("--port", type=tcp_port, default=8080,
                   help="viewer port on 127.0.0.1 (--view)")
    d.add_argument("--no-browser", action="store_true", help="do not open a browser (--view)")
    d.set_defaults(func=_demo)


def _register_bench(rsi: argparse._SubParsersAction) -> None:
    b = rsi.add_parser("bench", help="the 60 s timing benchmark on loopback",
                       description="Run the demo cell and check: reply latency p99 < 0.5 ms, "
                       "no late packet, no command beyond the speed limits; and the round trip "
                       "the follower robot measures, server against a bare echo: the "
                       "difference p50 <= 0.1 ms and p99 <= 0.3 ms.")
    _cell_options(b, duration=60.0)
    b.add_argument("--busy-cores", type=int, default=0, metavar="N",
                   help="keep N CPUs busy with ordinary spinning processes during the run")
    b.add_argument("--echo-block-s", type=_echo_block, default=5.0, metavar="S",
                   help="the follower robot alternates, every S seconds (server first and "
                   "last, each block a new RSI session at rest), between the server and a bare "
                   "echo answerer (its own process: receive, copy IPOC, send a fixed zero "
                   "answer); prints the round trip the robot measures for both and their "
                   "difference at p50, p99 and p99.9. Needs --duration-s >= 3 S; 0: off, the "
                   "server only (default: 5)")
    b.set_defaults(func=_bench)


def _echo_block(text: str) -> float | None:
    """--echo-block-s: seconds >= MIN_ECHO_BLOCK_S, or 0 for no echo comparison."""
    import math

    from stereotrack.rsi.cell import MIN_ECHO_BLOCK_S

    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if value == 0:
        return None
    if not (math.isfinite(value) and value >= MIN_ECHO_BLOCK_S):
        raise argparse.ArgumentTypeError(f"expected seconds >= {MIN_ECHO_BLOCK_S:g}, or 0 for "
                                         f"no echo comparison, got {text!r}")
    return value


def _cell_options(p: argparse.ArgumentParser, duration: float) -> None:
    p.add_argument("--duration-s", type=float, default=duration, metavar="S")
    p.add_argument("--cycle-ms", type=int, choices=(4, 12), default=4)
    p.add_argument("--mode", choices=_MODES, default="absolute")
    p.add_argument("--speed-fraction", type=float, default=0.5)
    p.add_argument("--stats-json", type=Path, default=None, metavar="PATH",
                   help="write every figure as JSON")
    p.add_argument("--reply-samples", type=Path, default=None, metavar="PATH.npy",
                   help="write the server's reply latency of every answer to the follower "
                   "[us] as a NumPy array (percentiles pooled over runs)")
    add_realtime_arguments(p, who="the server and both emulated robots")
    add_record_argument(p)
    add_alternate_argument(p)
    add_ros2_arguments(p)


def _serve(args: argparse.Namespace) -> int:
    from stereotrack.cli.arguments import output_file
    from stereotrack.rsi.pc.factory import ServeSettings, open_server
    from stereotrack.rsi.protocol.codec import Mode

    if args.stats_json is not None:
        output_file(args.stats_json, "--stats-json")

    settings = ServeSettings(
        listen=args.listen, robot_address=args.robot_address, sentype=args.sentype,
        mode=Mode(args.mode), period_s=args.period_ms / 1e3, robot=args.robot, task=args.task,
        target_m=None if args.target_m is None else tuple(args.target_m),
        leader_listen=args.leader_listen, target_udp=args.target_udp,
        ethernet_config=args.ethernet_config, stop_element=args.stop_element,
        duration_s=args.duration_s,
        gain_per_s=args.gain_per_s, speed_fraction=args.speed_fraction,
        accel_per_s=args.accel_per_s, joint_margin_deg=args.joint_margin_deg,
        window_deg=args.correction_window_deg, stale_after_s=args.stale_after_s,
        leader_robot=args.leader_robot, leader_base_xyz_m=tuple(args.leader_base_xyz_m),
        leader_base_rpy_deg=tuple(args.leader_base_rpy_deg),
        leader_point_m=tuple(args.leader_point_m), leader_address=args.leader_address,
        leader_estimate=args.leader_estimate,
        leader_ethernet_config=args.leader_ethernet_config,
        **dataclasses.asdict(realtime_settings(args)), apply_decimals=args.apply_decimals)
    check_ros2_arguments(args)
    with open_server(settings) as server, recording(args, "rsi serve", settings) as rec, \
            ros2_bridge(args) as bridge:
        host, port = server.endpoint.address
        if rec is not None:
            rec.attach_server(server)
        if bridge is not None:
            bridge.attach_server(server)
        summary = server.run(on_start=lambda: print(  # once it runs (Ctrl-C brakes from here)
            f"stereotrack rsi serve: listening on {host}:{port}", file=sys.stderr, flush=True))
        if rec is not None:
            rec.finish_server(server, summary)
    print(summary.format_text())
    if args.stats_json is not None:
        args.stats_json.write_text(summary.to_json())
    return 0


def _emulate(args: argparse.Namespace) -> int:
    import threading
    from dataclasses import asdict

    from stereotrack.cli.arguments import output_file
    from stereotrack.rsi.emulation.emulated_robot import EmulatorConfig
    from stereotrack.rsi.emulation.emulator import build_emulated_robot, run_emulator
    from stereotrack.rsi.protocol.codec import Mode
    from stereotrack.stopping import on_stop

    if args.report_json is not None:
        output_file(args.report_json, "--report-json")
    kwargs = {} if args.q0_deg is None else {"q0_deg": tuple(args.q0_deg)}
    config = EmulatorConfig(cycle_ms=args.cycle_ms, mode=Mode(args.mode), sentype=args.sentype,
                            servo_lag_s=args.servo_lag_ms / 1e3,
                            timeout_packets=args.timeout_packets,
                            first_ipoc_only=args.kr_c2_first_packet, path=args.path,
                            aspos=args.aspos, precision=args.precision,
                            apply_decimals=args.apply_decimals, **kwargs)
    emulated = build_emulated_robot(config, args.robot)
    stop = threading.Event()
    with on_stop(stop.set):  # Ctrl-C: the robot stops sending, as RSI_OFF, and reports
        report = run_emulator(emulated, args.target, duration_s=args.duration_s,
                              rt_priority=args.rt_priority, should_stop=stop.is_set)
    d = asdict(report)
    d["rtt"] = None if report.rtt is None else {  # no sample: null, not NaN (invalid JSON)
        k: (None if isinstance(v, float) and v != v else v)
        for k, v in report.rtt._asdict().items()}
    print(json.dumps(d, indent=2))
    if args.report_json is not None:
        args.report_json.write_text(json.dumps(d, indent=2))
    if report.valid_answers == 0:
        print(f"stereotrack rsi emulate: no valid answer from {args.target[0]}:{args.target[1]} "
              f"in {report.cycles} cycles ({report.stop_reason}): is the server running?",
              file=sys.stderr)
        return 1
    return 1 if report.fault else 0


def _run_cell(args: argparse.Namespace, live_every: int, demo: bool = False) -> int:
    """The loopback cell; a demo fails (exit 1) on a safety check only, the bench on any."""
    from contextlib import ExitStack

    from stereotrack.cli.arguments import output_file
    from stereotrack.cli.log_lines import flush_repeated_warnings
    from stereotrack.rsi.cell import CellConfig, run_cell
    from stereotrack.rsi.pc.server import LiveFigures
    from stereotrack.rsi.protocol.codec import Mode

    if args.stats_json is not None:
        output_file(args.stats_json, "--stats-json")
    if args.reply_samples is not None:
        output_file(args.reply_samples, "--reply-samples")
    view = getattr(args, "view", False)
    check_ros2_arguments(args)
    printed = [-1]
    with ExitStack() as stack:
        to_viewer = stack.enter_context(_viewer(args)) if view else None

        def live(f: LiveFigures) -> None:
            if to_viewer is not None:
                to_viewer(f)
            second = int(f.t_s)
            if second == printed[0] or second % live_every:
                return
            printed[0] = second
            _print_live(f)

        config = CellConfig(cycle_ms=args.cycle_ms, duration_s=args.duration_s,
                            mode=Mode(args.mode), speed_fraction=args.speed_fraction,
                            **dataclasses.asdict(realtime_settings(args)),
                            busy_cores=getattr(args, "busy_cores", 0),
                            echo_block_s=getattr(args, "echo_block_s", None))
        rec = stack.enter_context(recording(args, f"rsi {args.rsi_command}", config))
        bridge = stack.enter_context(ros2_bridge(args))
        report = run_cell(config, on_live=live, live_interval_s=0.05 if view else 1.0,
                          recorder=rec, ros2=bridge, ros2_target=args.target == "ros2")
    flush_repeated_warnings()
    print(report.format_text(timing_as_information=demo))
    if args.stats_json is not None:
        args.stats_json.write_text(json.dumps(report.to_dict(), indent=2))
    if args.reply_samples is not None and report.reply_samples_ns is not None:
        import numpy as np

        with args.reply_samples.open("wb") as f:  # the name as given (np.save adds .npy)
            np.save(f, report.reply_samples_ns / 1e3)
    checks = report.safety_checks() if demo else report.checks()
    return 0 if all(checks.values()) else 1


def _print_live(f) -> None:  # noqa: ANN001
    import math

    err = f"{f.angle_error_deg:6.2f}" if math.isfinite(f.angle_error_deg) else "   -  "
    reply = (f"reply p50 {f.reply_p50_us:4.0f} p99 {f.reply_p99_us:4.0f} max "
             f"{f.reply_max_us:5.0f} us" if math.isfinite(f.reply_p50_us) else
             "no follower datagram in the last interval (bench: a bare echo block)")
    print(f"t {f.t_s:5.1f} s  {reply}  Delay {f.robot_delay}  lost {f.lost}  "
          f"clamps {f.clamps}  pointing error {err} deg  target {f.watchdog}", flush=True)


@contextmanager
def _viewer(args: argparse.Namespace):  # noqa: ANN202
    """The demo cell in the browser viewer (cli/live_view.py); yields the live callback."""
    from stereotrack.cli.live_view import live_viewer
    from stereotrack.robot import load_robot
    from stereotrack.rsi.cell import CellConfig
    from stereotrack.rsi.pc.factory import T_from_xyz_rpy
    from stereotrack.sim import Cell

    defaults = CellConfig()
    cell = Cell(load_robot("kr16_2"), load_robot("kr16_2", T_world_base=T_from_xyz_rpy(
        defaults.leader_base_xyz_m, defaults.leader_base_rpy_deg)))
    with live_viewer(cell, args.port, not args.no_browser, "stereotrack rsi demo") as put:
        yield put


def _demo(args: argparse.Namespace) -> int:
    return _run_cell(args, live_every=1, demo=True)


def _bench(args: argparse.Namespace) -> int:
    return _run_cell(args, live_every=5)
