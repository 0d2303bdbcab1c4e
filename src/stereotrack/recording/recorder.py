"""Recording a run: the rings, the taps on the loops and the writer process
(``--record PATH.mcap``).

    with Recorder("run.mcap", metadata={...}) as rec:
        rec.attach_server(server)         # taps on every session, rings, the writer started
        summary = server.run()
        rec.set_summary(summary.to_dict())

:meth:`Recorder.attach_server` puts a :class:`~stereotrack.recording.taps.SessionTap` on the
follower's session (with its target) and on every further driven robot's (a cell's leader), and
a :class:`~stereotrack.recording.taps.LeaderTap` on a monitored leader (the follower's target
source, or the source an estimate wraps); each gets a ring of its own (one producer each: the
main loop, a session thread, the target thread). The log records of the ``stereotrack`` logger
go into a log ring. The writer (:func:`~stereotrack.recording.writer_process.writer_main`) runs in a
process of its own, so that encoding and compressing never take the interpreter's lock from the
loop, under SCHED_IDLE and, when the server is pinned to a CPU (its ``options.cpu``), on the
other CPUs (:mod:`stereotrack.recording.writer_placement`). On exit the taps come off, the
run's summary goes into the file as metadata (``run_summary``), the writer drains and
finishes the file; :attr:`Recorder.report` says how
many messages each topic got, how many rows each ring dropped, and whether the recording ended
early (its disk full: :mod:`stereotrack.recording.recording_sink`). :meth:`Recorder.stored_rows`
counts each robot's cycles in the file's complete chunks, as the writer reports them: what a
test waits on.

The camera's video: :meth:`Recorder.add_video` (after :meth:`Recorder.start` or
:meth:`Recorder.attach_server`) gives the :class:`~stereotrack.recording.video_recording.
VideoRecording` the video pipeline hands each frame and each presented-frame report to; its
packets go to the writer on a pipe of their own; it is closed first, on :meth:`Recorder.close`.
"""

from __future__ import annotations

import dataclasses
import json
import logging
import multiprocessing as mp
import platform
import sys
import time
from pathlib import Path
from typing import Any

from stereotrack.errors import InvalidInputError, StereotrackError
from stereotrack.recording.alternation import AlternatingGate
from stereotrack.recording.cycle_record import CycleLayout
from stereotrack.recording.pieces import check_target, is_folder
from stereotrack.recording.ring import SharedRing
from stereotrack.recording.taps import LOG_ROW_BYTES, LeaderTap, RingLogHandler, SessionTap
from stereotrack.recording.writer import RecorderOptions, StreamSpec, WriterReport, catch_up_rows
from stereotrack.recording.writer_placement import raise_writer
from stereotrack.recording.writer_process import writer_main
from stereotrack.stopping import end_worker, start_worker

__all__ = ["Recorder", "robots_metadata", "run_metadata"]

log = logging.getLogger(__name__)

_START_TIMEOUT_S = 60.0
_STOP_TIMEOUT_S = 60.0
_FINISH_TIMEOUT_S = 600.0
"""After a first minute, how long more a writer still draining its rings is waited for."""


def run_metadata(command: str, config: Any = None, **texts: str) -> dict[str, dict[str, str]]:
    """The ``run`` metadata (command line, versions, start time) and the run's configuration
    (``config``: JSON-able) and further texts (a cell file) under ``config``."""
    from importlib.metadata import PackageNotFoundError, version

    def ver(name: str) -> str:
        try:
            return version(name)
        except PackageNotFoundError:
            return "not installed"

    run = {"command": command, "argv": json.dumps(sys.argv), "python": platform.python_version(),
           "platform": platform.platform(), "started_utc": time.strftime(
               "%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
           **{f"version_{p}": ver(p) for p in ("stereotrack", "numpy", "pin", "mcap")}}
    out = {"run": run}
    if dataclasses.is_dataclass(config) and not isinstance(config, type):
        config = dataclasses.asdict(config)
    cfg = {} if config is None else {"json": json.dumps(config, default=str)}
    cfg.update(texts)
    if cfg:
        out["config"] = cfg
    return out


def robots_metadata(robots: dict[str, Any]) -> dict[str, str]:
    """Each robot's name and base pose (``robots`` metadata: the replay's cell)."""
    return {role: json.dumps({"name": r.name, "T_world_base": [
        [float(x) for x in row] for row in r.T_world_base]}) for role, r in robots.items()}


class Recorder:
    """Args: path: the MCAP file (``.mcap``, made or replaced) or a folder of pieces (a name
    without ``.mcap``: :mod:`stereotrack.recording.pieces`; split by ``options.split_s`` and
    ``split_mb``); its parent folder must exist; metadata: name -> values
    (:func:`run_metadata`); options: rates, buffer sizes, pieces."""

    def __init__(self, path: str | Path, *, metadata: dict[str, dict[str, str]] | None = None,
                 options: RecorderOptions | None = None) -> None:
        self.path = Path(path)
        check_target(self.path, overwrite=True)
        self.options = options or RecorderOptions()
        if not is_folder(self.path) and (self.options.split_s or self.options.split_mb):
            raise InvalidInputError("--record", "a folder (PATH without .mcap) to split into "
                                    "pieces", str(path))
        self.metadata = dict(metadata or {})
        self.gate = (AlternatingGate(self.options.alternate_cycles)
                     if self.options.alternate_cycles else None)
        """Every other block of cycles only (:mod:`stereotrack.recording.alternation`)."""
        if self.gate is not None:
            self.metadata["recording"] = {
                "alternate_cycles": str(self.gate.cycles),
                "meaning": "only every other block of this many follower cycles is recorded "
                "(the first block is): a benchmark's recording"}
        self.report: WriterReport | None = None
        self.video_stats: Any = None
        """The video recording's :class:`~stereotrack.recording.video_recording.VideoStats` (after
        :meth:`close`; None: no video)."""
        self.clock_offset_ns = time.time_ns() - time.perf_counter_ns()
        """Wall clock minus the run clock (perf_counter), in the file as metadata."""
        self._rings: dict[str, SharedRing] = {}
        self._streams: list[StreamSpec] = []
        self._hooks: list[tuple[Any, str]] = []
        self._log_ring: SharedRing | None = None
        self._log_handler: RingLogHandler | None = None
        self._proc: Any = None
        self._conn: Any = None
        self._video_conn: Any = None
        self.video: Any = None
        """The :class:`~stereotrack.recording.video_recording.VideoRecording` (None: no video)."""
        self.summary: dict[str, Any] | None = None

    # -- set-up (before the run) -----------------------------------------------------------
    def _stream(self, role: str, robot: Any, *, target: bool, rsi: bool = True) -> SharedRing:
        if role in self._rings:
            raise StereotrackError(f"the recorder already has a {role} stream")
        layout = CycleLayout(robot.n_joints)
        ring = SharedRing(self.options.capacity, layout.width, "f8")
        ring.watch(catch_up_rows(self.options, self.options.capacity), self._raise_writer)
        self._rings[role] = ring
        fid = getattr(robot, "_frame_id", None)
        camera = None if fid is None else str(robot.model.frames[fid].name)
        self._streams.append(StreamSpec(role, robot.n_joints, ring.spec, robot.model,
                                        robot.T_world_base.copy(), target, rsi, camera))
        return ring

    def tap_session(self, role: str, session: Any, *, target: bool) -> None:
        """Record a FollowerSession's cycles as ``role``."""
        ring = self._stream(role, session.robot, target=target)
        session.recorder = SessionTap(ring, CycleLayout(session.robot.n_joints), target=target,
                                      gate=self.gate, drives_gate=role == "follower")
        self._hooks.append((session, "recorder"))

    def tap_leader(self, source: Any) -> None:
        """Record a monitored leader (LeaderRsiTarget) as ``leader``."""
        ring = self._stream("leader", source.robot, target=False)
        source.recorder = LeaderTap(ring, CycleLayout(source.robot.n_joints), self.gate)
        self._hooks.append((source, "recorder"))

    def attach_server(self, server: Any) -> None:
        """Taps on the server's robots (module docstring), then start the writer."""
        from stereotrack.rsi.pc.leader import LeaderRsiTarget

        self.tap_session("follower", server.session, target=True)
        for k, (session, _endpoint) in enumerate(server.others):
            self.tap_session("leader" if k == 0 else f"robot{k + 1}", session, target=False)
        robots = {"follower": server.session.robot}
        if server.others:
            robots["leader"] = server.others[0][0].robot
        source = server.session.source
        inner = getattr(source, "inner", source)
        if isinstance(inner, LeaderRsiTarget) and "leader" not in self._rings:
            self.tap_leader(inner)
            robots["leader"] = inner.robot
        self.metadata["robots"] = robots_metadata(robots)
        server_cpu = getattr(getattr(server, "options", None), "cpu", None)
        if server_cpu is not None:  # the writer keeps off the server's CPU
            self.options = dataclasses.replace(self.options, server_cpu=server_cpu)
        self.start()

    def finish_server(self, server: Any, summary: Any) -> None:
        """The run's summary from the server's (its StatsSummary) and every other robot's."""
        robots: dict[str, Any] = {"follower": summary.to_dict()}
        for k, (session, _endpoint) in enumerate(server.others):
            robots["leader" if k == 0 else f"robot{k + 1}"] = session.stats.summary(
                session.link).to_dict()
        if "leader" not in robots and summary.leader:
            robots["leader"] = {"kind": "monitored leader", **summary.leader}
        self.set_summary({"robots": robots})
        self.run_over()

    def _raise_writer(self) -> None:
        """A ring fell behind (called from the loop's tap: one system call)."""
        if self._proc is not None:
            raise_writer(self._proc.pid)

    def run_over(self) -> None:
        """The real-time part is over: the writer leaves SCHED_IDLE to finish promptly."""
        self._raise_writer()
        if self._conn is not None:
            try:
                self._conn.send(("finishing",))
            except (BrokenPipeError, OSError) as exc:
                log.error("the recorder ended early: %s", exc)

    def start(self) -> None:
        """Start the writer process (waits until the file is open)."""
        if self._proc is not None:
            return
        self._log_ring = SharedRing(1024, LOG_ROW_BYTES, "u1")
        meta = {**self.metadata, "clock": {
            "clock_offset_ns": str(self.clock_offset_ns),
            "meaning": "log time [ns, wall clock] = clock_offset_ns + t_s * 1e9"}}
        ctx = mp.get_context("spawn")
        parent, child = ctx.Pipe()
        video_in, self._video_conn = ctx.Pipe(duplex=False)
        self._proc = ctx.Process(target=writer_main, name="stereotrack-recorder", daemon=True,
                                 args=(str(self.path), tuple(self._streams),
                                       self._log_ring.spec, self.options,
                                       self.clock_offset_ns, meta, child, video_in))
        start_worker(self._proc)  # Ctrl-C reaches the run only (stereotrack.stopping)
        child.close()
        video_in.close()
        self._conn = parent
        if not parent.poll(_START_TIMEOUT_S) or parent.recv() != "ready":
            self._end_process()
            raise StereotrackError(f"the recorder did not start ({self.path})")
        self._log_handler = RingLogHandler(self._log_ring)
        logging.getLogger("stereotrack").addHandler(self._log_handler)
        log.info("recording to %s", self.path)

    def add_video(self, eyes: tuple[Any, ...], fps: float, **options: Any) -> Any:
        """Record the camera's video: ``eyes`` each eye's calibration (the rig's ``EyeModel``
        or :class:`~stereotrack.recording.video_calibration.EyeCalibration`), ``fps`` the
        source's rate, ``options`` the :class:`~stereotrack.recording.video_recording.
        VideoRecording`'s; returns it (its ``add(frame)``, ``add_presented(...)``)."""
        from stereotrack.recording.video_recording import VideoRecording

        if self._video_conn is None:
            raise StereotrackError("the recorder's writer is not running: start it first")
        if self.video is not None:
            raise StereotrackError("the recorder already records a video")
        self.video = VideoRecording(self._video_conn.send, eyes, fps, **options)
        return self.video

    @property
    def video_pipe(self) -> Any:
        """The write end of the writer's video pipe (None: not started), for a
        :class:`~stereotrack.recording.video_recording.VideoRecording` in another process (the
        video pipeline's: ``VideoRecording(pipe.send, eyes, fps)`` there keeps the encoding
        off this process's interpreter lock); give it to one process only, and close
        that recording before :meth:`close`."""
        return self._video_conn

    def stored_rows(self) -> dict[str, int]:
        """Each stream's rows (cycles) in the file's complete chunks, as the writer reports them
        after each flush (every ``poll_s``)."""
        return {role: ring.stored for role, ring in self._rings.items()}

    @property
    def writer_pid(self) -> int | None:
        """The writer process's id (None: not running)."""
        return None if self._proc is None else self._proc.pid

    @property
    def writer_alive(self) -> bool:
        """The writer process runs (False before :meth:`start`, after the end, or when it was
        killed: the run goes on unrecorded, the file readable up to its last chunk)."""
        return self._proc is not None and self._proc.is_alive()

    # -- the end ---------------------------------------------------------------------------
    def set_summary(self, summary: dict[str, Any]) -> None:
        """The run's own summary, written into the file as metadata ``run_summary``."""
        self.summary = summary

    def add_metadata(self, name: str, values: dict[str, str]) -> None:
        if self._conn is not None:
            self._conn.send(("metadata", name, {str(k): str(v) for k, v in values.items()}))

    def close(self, keep_taps: bool = False) -> WriterReport | None:
        """Taps off, summary in, the writer finishes the file (waits for it). ``keep_taps``:
        leave the sessions' taps as they are (another recorder's replaced them)."""
        for obj, attr in self._hooks if not keep_taps else ():
            setattr(obj, attr, None)
        self._hooks.clear()
        if self._log_handler is not None:
            logging.getLogger("stereotrack").removeHandler(self._log_handler)
            self._log_handler = None
        if self.video is not None:
            self.video_stats = self.video.close()
            self.video = None
        self.run_over()
        if self._conn is not None:
            try:
                if self.summary is not None:
                    self._conn.send(("metadata", "run_summary",
                                     {"json": json.dumps(self.summary, default=str)}))
                self._conn.send(("stop",))
                if not self._conn.poll(_STOP_TIMEOUT_S):  # a starved writer, far behind
                    log.warning("the recorder is still writing %s after %.0f s (a busy "
                                "machine): waiting up to %.0f s more", self.path,
                                _STOP_TIMEOUT_S, _FINISH_TIMEOUT_S)
                    self._conn.poll(_FINISH_TIMEOUT_S)
                if self._conn.poll(0):
                    report = self._conn.recv()
                    self.report = report if isinstance(report, WriterReport) else None
            except (EOFError, BrokenPipeError, OSError) as exc:
                log.error("the recorder ended early: %s", exc)
            self._end_process()
        for ring in self._rings.values():
            ring.close()
        self._rings.clear()
        if self._log_ring is not None:
            self._log_ring.close()
            self._log_ring = None
        if self.report is not None and self.report.ended_early:  # the writer said it
            log.info("the recording ended early, %.3f s into the run", self.report.ended_after_s)
        elif self.report is not None:
            log.info("recorded %d messages to %s (%d rows dropped)",
                     sum(self.report.counts.values()), self.path,
                     sum(self.report.dropped.values()))
        return self.report

    def _end_process(self) -> None:
        proc, self._proc = self._proc, None
        if self._video_conn is not None:
            self._video_conn.close()
            self._video_conn = None
        if self._conn is not None:
            self._conn.close()
            self._conn = None
        if proc is not None:
            end_worker(proc, _STOP_TIMEOUT_S)

    def __enter__(self) -> Recorder:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
