"""``stereotrack station``: the operator's station of a remote cell (``--connect``: its page in
the browser), or the whole chain on this machine through the link emulator (``--demo``)."""

from __future__ import annotations

import argparse
import math
from pathlib import Path

from stereotrack.json_figures import dumps as json_dumps

__all__ = ["register"]


def register(sub: argparse._SubParsersAction) -> None:
    from stereotrack.cli.arguments import tcp_port

    p = sub.add_parser(
        "station", help="the operator's station of a remote cell (Zenoh), or its demo",
        description="The operator's station over Zenoh (docs/remote.md). --demo: the simulated "
        "cell and the station on this machine through the link emulator (a UDP relay with "
        "delay, jitter, loss, cut), a scripted operator's motion, then the same motion with no "
        "link; prints the figures (--json: one object); exit status 1 if a dead-man stop went "
        "past its braking bound or no set-point reached the leader.")
    p.add_argument("cell", nargs="?", type=Path, default=None, metavar="CELL",
                   help="the cell file (default: the shipped example, paper_lab.toml)")
    mode = p.add_mutually_exclusive_group(required=True)
    mode.add_argument("--connect", default=None, metavar="ENDPOINT",
                      help="the cell's Zenoh endpoint (stereotrack cell run --remote), e.g. "
                      "quic/10.0.0.5:7447 with --keys: the station's page in the browser "
                      "(camera, the cell in 3D, delay and loss, status; gamepad or keyboard)")
    mode.add_argument("--demo", action="store_true", help="cell and station through the "
                      "link emulator on this machine")
    c = p.add_argument_group("connect")
    c.add_argument("--port", type=tcp_port, default=None, help="the page's port on 127.0.0.1 "
                   "(default: 8090; --demo: any free port, its address printed on stderr)")
    c.add_argument("--no-browser", action="store_true", help="do not open a browser")
    from stereotrack.cli.cell_keys import add_link_arguments

    add_link_arguments(c, demo=True)
    d = p.add_argument_group("demo")
    d.add_argument("--delay-ms", type=float, default=150.0, help="one-way delay (default 150)")
    d.add_argument("--jitter-ms", type=float, default=20.0,
                   help="delay varies uniformly by +- this (default 20)")
    d.add_argument("--loss", type=float, default=0.03, help="share of datagrams lost, each "
                   "way (0..1, default 0.03)")
    d.add_argument("--cut-s", type=float, nargs=2, default=None, metavar=("START", "LENGTH"),
                   help="cut the link from START for LENGTH seconds of the motion")
    d.add_argument("--duration-s", type=float, default=None, metavar="S",
                   help="--demo: the scripted motion's length (default 120); --connect: stop "
                   "after S seconds (default: until SIGINT)")
    d.add_argument("--seed", type=int, default=0, help="the scripted operator's and link's seed")
    d.add_argument("--no-local", action="store_true",
                   help="skip the local run of the same motion")
    d.add_argument("--rate-mbit-s", type=float, default=None, metavar="R",
                   help="the link's bandwidth, each way, Mbit/s (default: unlimited): the "
                   "video, the set-points and the status share it")
    d.add_argument("--video", default=None, metavar="SOURCE",
                   help="live video (H.264 over WebRTC through the link emulator) from SOURCE: "
                   "synthetic (a stamped test pattern), simulated, a device, a GStreamer "
                   "pipeline, module:factory; received at the station, figures in 'video' "
                   "(default: none, the JPEG image)")
    d.add_argument("--video-size", default="640x480", metavar="WxH",
                   help="one eye's size (default 640x480)")
    d.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=_station)


def _station(args: argparse.Namespace) -> int:
    from stereotrack.cell import load_cell_file
    from stereotrack.errors import InvalidInputError
    from stereotrack.remote.demo import DemoOptions, run_demo

    if args.connect is not None:
        return _connect(args)
    if args.duration_s is None:
        args.duration_s = 120.0
    for name in ("delay_ms", "jitter_ms"):
        v = getattr(args, name)
        if not (math.isfinite(v) and 0 <= v <= 10_000):
            raise InvalidInputError(f"--{name.replace('_', '-')}", "0..10000 ms", f"{v}")
    if not (0.0 <= args.loss <= 1.0):
        raise InvalidInputError("--loss", "a share in 0..1", f"{args.loss}")
    if args.keys is not None:
        raise InvalidInputError("--keys", "no keys with --demo (it makes throw-away ones; "
                                "--insecure for none)", str(args.keys))
    rate = args.rate_mbit_s
    if rate is not None and not (math.isfinite(rate) and 0.01 <= rate <= 10_000):
        raise InvalidInputError("--rate-mbit-s", "0.01..10000 Mbit/s", f"{rate}")
    cell = load_cell_file(args.cell)
    report = run_demo(cell, DemoOptions(
        delay_ms=args.delay_ms, jitter_ms=args.jitter_ms, loss=args.loss,
        cut=None if args.cut_s is None else tuple(args.cut_s), duration_s=args.duration_s,
        seed=args.seed, local=not args.no_local, secure=not args.insecure,
        rate_kbit=None if rate is None else rate * 1e3, video=args.video,
        video_size=_size(args.video_size),
        page_port=0 if args.port is None else args.port), on_page=_say_page)
    d = report.to_dict()
    if args.json:
        print(json_dumps(d))
    else:
        print(_text(d))
    ok = d["dead_man"]["all_within_bound"] and d["setpoints"]["applied"] > 0
    return 0 if ok else 1


def _size(text: str) -> tuple[int, int]:
    import re

    from stereotrack.errors import InvalidInputError

    m = re.fullmatch(r"(\d{2,5})x(\d{2,5})", text.strip())
    if m is None or int(m.group(1)) % 2 or int(m.group(2)) % 2 or int(m.group(1)) < 128:
        raise InvalidInputError("--video-size", "WxH, even, W >= 128, e.g. 1280x720",
                                repr(text))
    return int(m.group(1)), int(m.group(2))


def _connect(args: argparse.Namespace) -> int:
    from stereotrack.cell import load_cell_file
    from stereotrack.cli.cell_keys import station_link_security
    from stereotrack.errors import InvalidInputError
    from stereotrack.remote.session import parse_endpoint
    from stereotrack.remote.station_run import serve_station

    endpoint = parse_endpoint(args.connect, "--connect")
    if args.duration_s is not None and not (math.isfinite(args.duration_s)
                                            and args.duration_s > 0):
        raise InvalidInputError("--duration-s", "a duration > 0 s", f"{args.duration_s}")
    cell = load_cell_file(args.cell)
    port = 8090 if args.port is None else args.port
    figures = serve_station(cell, endpoint, port=port, open_browser=not args.no_browser,
                            duration_s=args.duration_s,
                            security=station_link_security(args, cell))
    if args.json:
        print(json_dumps(figures))
    return 0


def _say_page(url: str) -> None:
    """The demo's page address, on stderr (stdout stays the figures, --json clean)."""
    import sys

    print(f"stereotrack station --demo: the station's page at {url} (until the run ends)",
          file=sys.stderr, flush=True)


def _text(d: dict) -> str:
    lat, age, dm = d["command_latency_ms"], d["image_age_ms"], d["dead_man"]
    pe, lo = d["pointing_error_deg"], d["local_pointing_error_deg"]
    dr = d["dropped_messages"]
    link = d["link"]
    return "\n".join([
        f"link: {'mutual TLS (QUIC)' if d['secure'] else 'insecure (plain UDP)'}, "
        f"{link['delay_ms']:.0f} ms one way, +-{link['jitter_ms']:.0f} ms, loss "
        f"{link['loss']:.1%}, cut {link['cut_s']}, {link['duration_s']:.0f} s",
        "command latency: " + _p50_p99(lat, 1, "no set-point applied"),
        _video_line(d) if "video" in d else
        f"image: {d['image_fps']:.1f} fps, age " + _p50_p99(age, 0, "no image received"),
        f"dead-man: {dm['stops']} stops" + ("" if not dm["stops"] else
        f", worst {dm['worst_distance_m'] * 1e3:.1f} mm against "
        f"{dm['braking_bound_m'] * 1e3:.1f} mm, all within bound: {dm['all_within_bound']}"),
        f"pointing error: max {pe['max']:.4f} deg, RMS {pe['rms']:.4f} deg "
        f"(local: max {lo['max']:.4f} deg, RMS {lo['rms']:.4f} deg)",
        "dropped: " + ", ".join(f"{k} {dr[k]}" for k in ("malformed", "foreign", "stale",
                                                         "out_of_sequence")),
    ])


def _video_line(d: dict) -> str:
    v = d["video"]
    rec = "" if v["recovery_s"] is None else f", recovery after the cut {v['recovery_s']:.2f} s"
    size = "no frame" if v["size_px"] is None else f"{v['size_px'][0]}x{v['size_px'][1]}"
    rate = "?" if v["bitrate_mbit_s"] is None else f"{v['bitrate_mbit_s']:.2f}"
    return (f"video: {v['fps']:.1f} fps, {size} x {v['eyes']} eyes, {rate} Mbit/s, latency "
            + _p50_p99(v["latency_ms"] or {}, 0, "none measured")
            + ("" if v["lost_frames"] is None else
               f", {v['lost_frames']} of {v['frames'] + v['lost_frames']} frames lost") + rec)


def _p50_p99(p: dict, decimals: int, none: str) -> str:
    """'p50 X ms, p99 Y ms', or ``none`` where there was no sample (NaN)."""
    import math

    if not all(isinstance(p.get(k), float) and math.isfinite(p[k]) for k in ("p50", "p99")):
        return none
    return f"p50 {p['p50']:.{decimals}f} ms, p99 {p['p99']:.{decimals}f} ms"
