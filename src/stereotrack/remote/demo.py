"""``stereotrack station --demo``: the simulated cell and the station on this machine, through
the link emulator, on a scripted operator's motion; and the same motion with no link between.

    station (this process) --udp--> link emulator (threads here) --udp--> simulated cell
                                                                          (a process of its own)

The station sends the scripted set-points (:class:`~stereotrack.cell.operator_input.
ScriptedOperator` from the leader's start, the cell file's max speed) for ``duration_s`` from
when the link is up (both sides and the link emulator favoured on the CPU: nice -10, their
loops SCHED_FIFO, where permitted: they stand for two dedicated machines); the impairments'
windows (``cut``, ``freeze``, ``loss_windows``) count from then. Then the cell stops (while
set-points still come: the end is no dead-man stop) and reports. Figures (:class:`DemoReport`),
with both sides' clocks read on this machine:

* ``command_latency_ms``: a set-point's send time to the leader's first answer carrying it
  (the station's clock offset, when a test sets one, taken out);
* ``image_fps``, ``image_age_ms``: frames received per second at the station over the motion,
  and receive time - capture time;
* ``dead_man``: every stop against its braking bound (:mod:`stereotrack.remote.stop_figures`);
* ``pointing_error_deg`` and ``local_pointing_error_deg``: the follower's error (max, RMS after
  the first second) over the link and on the same motion driven locally (simulated time);
* ``dropped_messages``: by kind, the cell's (set-points) and the station's (status, state,
  image) together, and each side's.

With ``page_port``, the station's page (:mod:`stereotrack.remote.page`) is served for the run:
the operator sees the view (the script drives).

Security on (``secure``, the default): a throw-away CA, the cell's and one station's
certificates in a temporary directory (removed at the end), the link QUIC with mutual TLS and
the access control of :mod:`stereotrack.remote.link_security`; off (``--insecure``): plain UDP.
"""

from __future__ import annotations

import logging
import math
import multiprocessing as mp
import os
import queue
import socket
import sys
import tempfile
import threading
import time
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from stereotrack.errors import InvalidInputError, StereotrackError
from stereotrack.remote.codec import DROP_KINDS
from stereotrack.remote.relay import LinkEmulator, LinkSettings
from stereotrack.stopping import end_worker, note_outcome, on_stop, raise_if_stopped, start_worker

__all__ = ["DemoOptions", "DemoReport", "run_demo"]

log = logging.getLogger(__name__)

_LINK_UP_TIMEOUT_S = 60.0
DEMO_NICE = -10
"""The demo's threads (both sides, the link emulator) run at this nice value where permitted."""
CELL_RT_PRIORITY = 20
"""The simulated cell's control loop, the station's sending thread and the link emulator's
threads run SCHED_FIFO at this where permitted (a shared machine would otherwise keep them off
the CPU for a good part of a second at times)."""


@dataclass(frozen=True)
class DemoOptions:
    delay_ms: float = 150.0
    jitter_ms: float = 20.0
    loss: float = 0.03
    cut: tuple[float, float] | None = None
    duration_s: float = 120.0
    seed: int = 0
    freeze: tuple[float, float] | None = None
    loss_windows: tuple[tuple[float, float, float], ...] = ()
    duplicate: float = 0.0
    rate_kbit: float | None = None
    station_clock_offset_s: float = 0.0
    image: bool = True
    local: bool = True
    """Also run the same motion with no link (the local figures)."""
    bad_messages: int = 0
    """A test's: this many malformed and as many foreign set-points sent as the motion starts."""
    secure: bool = True
    """Mutual TLS and access control on the link (module docstring); False: plain UDP."""
    reliable_stream: bool = False
    """A measurement's, with ``secure``: Zenoh's reliable QUIC stream (``?rel=1``, lost packets
    retransmitted, in order) instead of its unreliable QUIC datagrams."""
    video: str | None = None
    """The live video's source (``--video``; None: the JPEG image): its media through the
    link emulator too, received at the station (:mod:`stereotrack.remote.demo_video`)."""
    video_size: tuple[int, int] = (640, 480)
    """One eye's size (``--video-size``)."""
    page_port: int | None = None
    """Serve the station's page on 127.0.0.1 at this port for the run (0: any free port; the
    URL with its token goes to ``run_demo``'s ``on_page``); None: no page."""

    def __post_init__(self) -> None:
        if not (math.isfinite(self.duration_s) and 2.0 <= self.duration_s <= 3600.0):
            raise InvalidInputError("--duration-s", "2..3600 s", f"{self.duration_s}")
        for name, w in (("--cut-s", self.cut), ("freeze", self.freeze)):
            if w is not None and not (w[0] >= 0 and w[1] > 0 and w[0] + w[1] <= self.duration_s):
                raise InvalidInputError(name, "START >= 0, LENGTH > 0, inside the run", f"{w}")

    def link(self) -> LinkSettings:
        return LinkSettings(
            delay_s=self.delay_ms / 1e3, jitter_s=self.jitter_ms / 1e3, loss=self.loss,
            cuts=() if self.cut is None else (tuple(self.cut),),
            freezes=() if self.freeze is None else (tuple(self.freeze),),
            loss_windows=self.loss_windows, duplicate=self.duplicate, rate_kbit=self.rate_kbit,
            seed=self.seed)


@dataclass(frozen=True)
class DemoReport:
    options: DemoOptions
    command_latency_ms: dict[str, float]
    image_fps: float
    image_age_ms: dict[str, float]
    dead_man: dict[str, Any]
    pointing_error_deg: dict[str, float]
    local_pointing_error_deg: dict[str, float]
    dropped_messages: dict[str, Any]
    extra: dict[str, Any] = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        o = self.options
        return {
            "link": {"delay_ms": o.delay_ms, "jitter_ms": o.jitter_ms, "loss": o.loss,
                     "cut_s": None if o.cut is None else list(o.cut),
                     "rate_mbit_s": None if o.rate_kbit is None else o.rate_kbit / 1e3,
                     "duration_s": o.duration_s},
            "command_latency_ms": self.command_latency_ms,
            "image_fps": self.image_fps,
            "image_age_ms": self.image_age_ms,
            "dead_man": self.dead_man,
            "pointing_error_deg": self.pointing_error_deg,
            "local_pointing_error_deg": self.local_pointing_error_deg,
            "dropped_messages": self.dropped_messages,
            "secure": o.secure,
            **self.extra,
        }


def _free_udp_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def _favour(nice: int = DEMO_NICE) -> None:
    """This thread, and the threads it starts from now on (Zenoh's among them), at a higher
    share of the CPU (Linux: the nice value is per thread and inherited; root only, else a
    line in the log): the two sides stand for two dedicated machines, not for two of many jobs
    on a shared one."""
    try:
        os.setpriority(os.PRIO_PROCESS, 0, nice)
    except (OSError, AttributeError) as exc:
        log.info("demo: ordinary CPU share (%s)", exc)


def _cell_main(cell: Any, endpoint: str, ready: Any, stop: Any, out: Any, image: bool,
               brake: Any, security: Any = None, video: Any = None) -> None:
    """The simulated cell's process."""
    from stereotrack.remote.cell_side import serve_simulated_cell

    _favour()
    logging.basicConfig(level=logging.WARNING, format="%(levelname)s cell %(name)s: %(message)s")
    # the loop's own stalls under load (its figures say how many): not worth a line each
    logging.getLogger("stereotrack.rsi.pc.link_monitor").setLevel(logging.ERROR)
    sys.setswitchinterval(0.001)  # the control loop waits less for the GIL
    try:
        rec = serve_simulated_cell(cell, endpoint, stop=stop, ready=ready.set, image=image,
                                   rt_priority=CELL_RT_PRIORITY, brake=brake, security=security,
                                   video=video)
        out.put(("ok", rec))
    except Exception as exc:  # noqa: BLE001 (reported to the parent, which raises)
        out.put(("error", f"{type(exc).__name__}: {exc}"))


def _percentiles(x: list[float]) -> dict[str, float]:
    if not x:
        return {"p50": math.nan, "p99": math.nan}
    a = np.asarray(x, dtype=float)
    return {"p50": float(np.percentile(a, 50)), "p99": float(np.percentile(a, 99))}


def scripted_command(cell: Any, duration_s: float, seed: int) -> Any:
    """The demo operator: ``(v, enabled)`` at station time t since the motion's start."""
    from stereotrack.cell.operator_input import ScriptedOperator

    r0 = cell.leader_robot().camera_pose(np.radians(cell.leader.start_deg))[0]
    script = ScriptedOperator(r0, duration_s, cell.leader.period_s, seed=seed,
                              max_speed_m_s=cell.operator.max_speed_m_s)
    return script, lambda t: (script.velocity_at(t), True)


def local_run(cell: Any, duration_s: float, seed: int) -> dict[str, float]:
    """The same motion with no link: the script drives the simulated cell directly."""
    from stereotrack.cell.dry_run import figures
    from stereotrack.remote.sim_cell import SimulatedCell

    script, _ = scripted_command(cell, duration_s, seed)
    sim = SimulatedCell(cell, script)
    sim.run_simulated(duration_s)
    fig = figures(cell, sim.sessions, sim.estimate, cell.follower.controller,
                  sim.follower.report(), sim.leader.report(), None, duration_s,
                  faults=sim.faults())
    return {"max": fig.pointing_max_deg, "rms": fig.pointing_rms_deg}


def _inject(station: Any, n: int) -> None:
    """n malformed (not JSON) and n foreign (another cell's) set-points on the cell's key, a
    pair every 50 ms (a burst in one datagram is lost or reordered as one)."""
    from stereotrack.remote.codec import SetPoint, encode

    for k in range(max(0, n)):
        station.put_raw(b"\x00 not a set-point")
        station.put_raw(encode(SetPoint("another-cell", 10**6 + k, station.now(),
                                        (0.5, 0.0, 0.0), True)))
        time.sleep(0.05)


def run_demo(cell: Any, options: DemoOptions, on_page: Any = None) -> DemoReport:
    """Module docstring; ``on_page(url)`` once the page is served (``options.page_port``)."""
    if not options.secure:
        return _run_demo(cell, options, None, None, on_page)
    from stereotrack.remote.link_security import cell_security, station_security
    from stereotrack.remote.pki import make_cell_keys, make_station_keys

    with tempfile.TemporaryDirectory(prefix="stereotrack-demo-keys-") as d:
        make_cell_keys(cell.name, d)
        make_station_keys(cell.name, d, "demo")
        return _run_demo(cell, options, cell_security(cell.name, d),
                         station_security(cell.name, f"{d}/stations/demo"), on_page)


@contextmanager
def _page(station: Any, cell: Any, options: DemoOptions, on_page: Any) -> Iterator[Any]:
    """The station's page for the run (none without ``page_port``): the operator watches,
    the script drives (the page's input goes nowhere)."""
    if options.page_port is None:
        yield None
        return
    from stereotrack.remote.page import StationPage, rig_of
    from stereotrack.remote.page_input import PageInput

    with StationPage(station, PageInput(cell.operator.max_speed_m_s), cell, options.page_port,
                     rig=rig_of(cell)) as page:
        log.info("demo: the station's page at %s", page.url)
        if on_page is not None:
            on_page(page.url)
        yield page


def _run_demo(cell: Any, options: DemoOptions, cell_keys: Any, station_keys: Any,
              on_page: Any = None) -> DemoReport:
    from stereotrack.remote.session import open_session
    from stereotrack.remote.station import Station
    from stereotrack.remote.stop_figures import worst

    ctx = mp.get_context("spawn")
    ready, stop, brake, out = ctx.Event(), ctx.Event(), ctx.Event(), ctx.Queue()
    previous_nice = os.getpriority(os.PRIO_PROCESS, 0) if hasattr(os, "getpriority") else None
    _favour()
    port = _free_udp_port()
    proto = "udp" if cell_keys is None else "quic"
    rel = "?rel=1" if cell_keys is not None and options.reliable_stream else ""
    endpoint = f"{proto}/127.0.0.1:{port}{rel}"
    video = None
    if options.video is not None:
        from stereotrack.video.video_spec import VideoSpec

        video = VideoSpec(options.video, tuple(options.video_size), loopback=True)
    proc = ctx.Process(target=_cell_main, args=(cell, endpoint, ready, stop, out, options.image,
                                                brake, cell_keys, video),
                       name="stereotrack-simulated-cell", daemon=True)
    start_worker(proc)  # Ctrl-C reaches the demo only, which stops the cell (stereotrack.stopping)
    try:
        t_wait = time.perf_counter()
        while not ready.wait(0.2):
            if not proc.is_alive() or time.perf_counter() - t_wait > _LINK_UP_TIMEOUT_S:
                try:
                    why = out.get(timeout=1.0)[1]
                except queue.Empty:
                    why = f"exit code {proc.exitcode}"
                raise StereotrackError(f"the simulated cell did not start: {why}")
        log.info("demo: the simulated cell is up after %.1f s", time.perf_counter() - t_wait)
        script, command = scripted_command(cell, options.duration_s, options.seed)
        with LinkEmulator(("127.0.0.1", port), options.link(), armed=False,
                          rt_priority=CELL_RT_PRIORITY) as relay:
            session = open_session(connect=(f"{proto}/127.0.0.1:{relay.address[1]}{rel}",),
                                   security=station_keys)
            media = viewer = None
            if video is not None:
                from stereotrack.remote.media_relay import MediaRelay

                media = MediaRelay(options.link(), share=relay, rt_priority=CELL_RT_PRIORITY)
            try:
                station = Station(session, cell.name, lambda t: ((0.0, 0.0, 0.0), False),
                                  clock_offset_s=options.station_clock_offset_s,
                                  rt_priority=CELL_RT_PRIORITY, sdp_filter=media)
                interrupted = threading.Event()
                # Ctrl-C from here on (the link's set-up included): the cell brakes, no figures
                with station, _page(station, cell, options, on_page), on_stop(interrupted.set):
                    t_wait = time.perf_counter()
                    # up both ways: the cell's status here, and the cell has had a set-point of
                    # ours (its subscriber's declaration reached this side: before that, Zenoh
                    # sends the station's set-points nowhere)
                    while ((station.status is None
                            or station.status.link.setpoint_age_ms is None)
                           and not interrupted.is_set()):
                        if time.perf_counter() - t_wait > _LINK_UP_TIMEOUT_S:
                            raise StereotrackError(
                                "no status from the cell through the link" if station.status
                                is None else "the cell has no set-point from the station")
                        time.sleep(0.05)
                    if not interrupted.is_set():
                        log.info("demo: the link is up after %.1f s",
                                 time.perf_counter() - t_wait)
                    if video is not None and not interrupted.is_set():
                        from stereotrack.remote.demo_video import start_viewer

                        viewer = start_viewer(station)
                    relay.arm()
                    if media is not None:
                        media.arm(relay.t0_s)
                    t_motion = time.perf_counter()
                    station.t_start_s = station.now()
                    station.command = command
                    seq0 = station._seq
                    if not interrupted.is_set():
                        _inject(station, options.bad_messages)
                    reported: list[Any] = []
                    while (not interrupted.wait(0.5)
                           and time.perf_counter() - t_motion < options.duration_s):
                        st = station.status
                        if st is not None and st.video is not None:
                            reported.append(st.video.latency_ms)
                    t_end = station.now()
                    t_motion_end = time.perf_counter()
                    if interrupted.is_set():
                        brake.set()
                    stop.set()
                    status, rec = out.get(timeout=120.0)
                    if status != "ok":
                        raise StereotrackError(f"the simulated cell failed: {rec}")
                    if interrupted.is_set():
                        note_outcome(rec.extra["stop_outcome"] or "the simulated cell stopped")
                        raise_if_stopped()
                sent = {k: v for k, v in station.sent.items() if k > seq0}
                images = [a for a in station.images
                          if station.t_start_s <= a.t_receive_s <= t_end]
                station_dropped = dict(station.dropped)
                station_latency = list(station.latencies_ms)
            finally:
                if viewer is not None:
                    viewer.close()
                media_counters = None
                if media is not None:
                    media_counters = media.counters()
                    media.close()
                session.close()
            counters = relay.counters
    finally:
        stop.set()
        end_worker(proc, 30.0)
        if previous_nice is not None:
            _favour(previous_nice)
    off = options.station_clock_offset_s
    latency = [1e3 * (t_app - (sent[seq] - off)) for seq, t_app in rec.applied if seq in sent]
    ages = [1e3 * (a.t_receive_s - off - a.t_capture_s) for a in images]
    local = (local_run(cell, options.duration_s, options.seed) if options.local
             else {"max": math.nan, "rms": math.nan})
    dm = worst(rec.stops)
    dropped = {k: rec.dropped[k] + station_dropped[k] for k in DROP_KINDS}
    cell_video = rec.extra.get("video")
    video_block = {}
    if viewer is not None:
        from stereotrack.remote.demo_video import video_figures

        cut_return = None
        if options.cut is not None:  # the emulator's clock (monotonic) onto perf_counter
            cut_return = (relay.t0_s + sum(options.cut) + time.perf_counter()
                          - time.monotonic())
        video_block = {"video": {**video_figures(viewer, t_motion, t_motion_end, cell_video,
                                                 cut_return, reported),
                                 "media_relay": media_counters}}
    return DemoReport(
        options, _percentiles(latency), len(images) / options.duration_s, _percentiles(ages),
        {**dm, "each": [s.to_dict() for s in rec.stops]},
        {"max": rec.pointing_max_deg, "rms": rec.pointing_rms_deg}, local,
        {**dropped, "cell": rec.dropped, "station": station_dropped},
        {"setpoints": {"sent": len(sent), "received": rec.received, "accepted": rec.accepted,
                       "applied": len(rec.applied)},
         "station_estimates": {"command_latency_ms": _percentiles(station_latency)},
         "cell": {"cycles": rec.cycles, "late_cycles": rec.late_cycles,
                  "images_sent": rec.images_sent, "faults": list(rec.faults),
                  **{k: v for k, v in rec.extra.items()
                     if k not in ("transitions", "stop_outcome", "video")}},
         "relay": {"received": counters.received, "delivered": counters.delivered,
                   "lost": counters.lost, "cut": counters.cut, "held": counters.held,
                   "duplicated": counters.duplicated},
         **video_block})
