"""The recorder's writer: ring rows in, MCAP messages out (in a process of its own).

:func:`~stereotrack.recording.writer_process.writer_main` runs it in the recorder's process
(started by :class:`~stereotrack.recording.recorder.Recorder`; under ``SCHED_IDLE`` and off the
server's CPU: :mod:`stereotrack.recording.writer_placement`): every ``poll_s`` it drains each
robot's ring and the log ring, turns each row into its messages
(:mod:`stereotrack.recording.cycle_record`), adds the link transforms of both robots at
``tf_rate_hz`` and the follower camera's picture at ``image_rate_hz`` (computed here, from the
recorded joints, never in the loop), a ``/recorder/status`` message each second of run time
with the rows each ring dropped, the camera's video (:mod:`stereotrack.recording.video_writer`),
and hands the finished chunks to the OS. It ends on "stop" from the recorder, or when the
recorder's process is gone (its pipe closes): either way it drains what is left and finishes
the file. Into one file or a folder of pieces, and on a full disk it stops recording and goes
on draining the rings (:mod:`stereotrack.recording.recording_sink`); after each flush it sets
each ring's ``stored`` count (its rows in the file's complete chunks:
:attr:`~stereotrack.recording.ring.SharedRing.stored`). :class:`RecordingWriter` is the same
without a process or rings (the simulator's recordings: rows handed over directly).
"""

from __future__ import annotations

import base64
import logging
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np

from stereotrack.errors import InvalidInputError
from stereotrack.recording.cycle_record import CycleLayout
from stereotrack.recording.mcap_sink import DEFAULT_CHUNK_BYTES
from stereotrack.recording.recording_sink import RecordingSink
from stereotrack.recording.ring import RingSpec, SharedRing
from stereotrack.recording.schemas import cycle_topic, rsi_topic
from stereotrack.recording.taps import decode_log_row
from stereotrack.recording.transforms import LinkTransforms, time_fields
from stereotrack.recording.video_writer import VideoWriter

__all__ = ["RecorderOptions", "RecordingWriter", "StreamSpec", "WriterReport",
           "catch_up_rows"]

log = logging.getLogger(__name__)

IMAGE_TOPIC = "/follower/camera/image"
_LOG_LEVELS = ((logging.CRITICAL, 5), (logging.ERROR, 4), (logging.WARNING, 3),
               (logging.INFO, 2), (logging.DEBUG, 1))


@dataclass(frozen=True)
class RecorderOptions:
    """How a run is recorded (rates in Hz of run time; 0: off)."""

    tf_rate_hz: float = 50.0
    """Link transforms of both robots."""
    image_rate_hz: float = 0.0
    """The follower camera's picture (rendered on the CPU by the writer: costly)."""
    image_size_px: tuple[int, int] = (320, 240)
    capacity: int = 1 << 16
    """Rows per ring (a 4 ms cycle: 262 s of buffer)."""
    poll_s: float = 0.05
    chunk_bytes: int = DEFAULT_CHUNK_BYTES
    late_reply_s: float = 0.002
    """A reply latency above this is marked late (the server's own threshold)."""
    nice: int = 10
    """The writer process's scheduling niceness (the loop keeps the CPU first)."""
    idle: bool = True
    """Run the writer under SCHED_IDLE (Linux; :mod:`stereotrack.recording.writer_placement`)."""
    server_cpu: int | None = None
    """The CPU the server is pinned to: the writer runs on the others (None: not pinned)."""
    catch_up_rows: int = 500
    """A ring this many rows behind (2 s of a 4 ms cycle; at most half the ring): the writer
    leaves SCHED_IDLE until it has caught up (:mod:`stereotrack.recording.writer_placement`),
    so that a recording lags its run by a few seconds at most, even on a busy machine."""
    alternate_cycles: int = 0
    """Record only every other block of this many follower cycles (0: every cycle; a
    benchmark's setting: :mod:`stereotrack.recording.alternation`)."""
    split_s: float = 0.0
    """A folder of pieces: a new piece after this much run time (0: no limit)."""
    split_mb: float = 0.0
    """A folder of pieces: a new piece once the file reaches this many MB (1e6 bytes; 0: no
    limit)."""

    def __post_init__(self) -> None:
        for name in ("tf_rate_hz", "image_rate_hz"):
            v = getattr(self, name)
            if not (math.isfinite(v) and 0.0 <= v <= 1000.0):
                raise InvalidInputError(name, "a rate in [0, 1000] Hz (0: off)", f"{v}")
        if not (isinstance(self.capacity, int) and self.capacity >= 16):
            raise InvalidInputError("capacity", "an integer >= 16 rows", repr(self.capacity))
        if not (math.isfinite(self.poll_s) and 0.001 <= self.poll_s <= 5.0):
            raise InvalidInputError("poll_s", "a time in [0.001, 5] s", f"{self.poll_s}")
        n = self.catch_up_rows
        if isinstance(n, bool) or not isinstance(n, int) or n < 1:
            raise InvalidInputError("catch_up_rows", "a whole number of rows >= 1", repr(n))
        for name, flag in (("split_s", "--record-split-s"), ("split_mb", "--record-split-mb")):
            v = getattr(self, name)
            if isinstance(v, bool) or not (isinstance(v, int | float) and math.isfinite(v)
                                           and v >= 0):
                raise InvalidInputError(flag, "a number >= 0 (0: no limit)", repr(v))
        n = self.alternate_cycles
        if isinstance(n, bool) or not isinstance(n, int) or n < 0:
            raise InvalidInputError("--record-alternate", "a whole number of cycles >= 0 "
                                    "(0: record every cycle)", repr(n))


def catch_up_rows(options: RecorderOptions, capacity: int) -> int:
    """The rows behind at which a ring of ``capacity`` takes the writer out of SCHED_IDLE:
    ``options.catch_up_rows``, at most half the ring."""
    return max(1, min(options.catch_up_rows, capacity // 2))


class StreamSpec(NamedTuple):
    """One robot's stream (picklable, for the writer process)."""

    role: str
    n_joints: int
    ring: RingSpec | None
    model: Any = None
    """The robot's Pinocchio model (link transforms, camera image); None: none."""
    T_world_base: Any = None
    target: bool = False
    """Its rows carry the follower's target (``/target``)."""
    rsi: bool = True
    """Its rows carry RSI timing (``/R/rsi``)."""
    camera_frame: str | None = None
    """The camera's frame in ``model`` (the follower's: the video's transforms)."""


class WriterReport(NamedTuple):
    path: str
    counts: dict[str, int]
    dropped: dict[str, int]
    closed: bool
    cpu_s: float = 0.0
    """CPU time the writer used (its process; 0 in the recorder's own process)."""
    placement: str = ""
    """Where the writer ran (``"SCHED_IDLE, CPUs 1"``; empty in the recorder's own process)."""
    pieces: int = 1
    """Files written (a folder of pieces; 1: one file)."""
    ended_early: str | None = None
    """Why the recording stopped before the run's end (its disk full); None: it did not."""
    ended_after_s: float | None = None
    """When it stopped: the run time from the first recorded cycle."""


class RecordingWriter:
    """Rows to messages (module docstring). Args: path: the MCAP file; streams: the robots;
    options; clock_offset_ns: wall clock minus run clock (a message's log time is
    ``clock_offset_ns + t_s * 1e9``)."""

    def __init__(self, path: str | Path, streams: tuple[StreamSpec, ...],
                 options: RecorderOptions, clock_offset_ns: int,
                 log_ring: RingSpec | None = None) -> None:
        self.sink = RecordingSink(path, options.chunk_bytes, options.split_s,
                                  int(round(options.split_mb * 1e6)))
        self.options = options
        self.streams = {s.role: s for s in streams}
        self.layouts = {s.role: CycleLayout(s.n_joints) for s in streams}
        self.rings = {s.role: SharedRing(spec=s.ring) for s in streams if s.ring is not None}
        self.log_ring = None if log_ring is None else SharedRing(spec=log_ring)
        self.offset_ns = int(clock_offset_ns)
        self.late_ns = options.late_reply_s * 1e9
        self._links = {s.role: LinkTransforms(s.role, s.model, s.T_world_base)
                       for s in streams if s.model is not None}
        self._latest: dict[str, np.ndarray] = {}
        self._next_tf = -math.inf
        self._next_image = -math.inf
        self._next_status = -math.inf
        self._t_latest = -math.inf
        self._renderer: Any = None
        self._image_failed = False
        self.video = VideoWriter(self)
        """The camera's video (:mod:`stereotrack.recording.video_writer`)."""

    def t_ns(self, t_s: float) -> int:
        return self.offset_ns + int(round(t_s * 1e9))

    # -- rows -------------------------------------------------------------------------------
    def drain(self) -> None:
        """Everything the rings hold now (in the order of run time over all robots, so that
        a piece of a split recording holds one span of time), then the periodic messages."""
        batches = [(role, rows) for role, ring in self.rings.items()
                   if (rows := ring.drain()).shape[0]]
        if len(batches) == 1:
            self.take(*batches[0])
        elif batches:
            # each robot's run time, made non-decreasing: its rows keep their own order
            t = np.concatenate([np.maximum.accumulate(rows[:, 0]) for _, rows in batches])
            who = np.concatenate([np.full(rows.shape[0], k) for k, (_, rows) in
                                  enumerate(batches)])
            idx = np.concatenate([np.arange(rows.shape[0]) for _, rows in batches])
            order = np.argsort(t, kind="stable")
            who, idx = who[order], idx[order]
            cuts = np.flatnonzero(np.diff(who)) + 1  # runs of one robot's rows, in its order
            for a, b in zip(np.r_[0, cuts].tolist(), np.r_[cuts, who.size].tolist(),
                            strict=True):
                role, rows = batches[who[a]]
                first = int(idx[a])
                self.take(role, rows[first:first + b - a])
        if self.log_ring is not None:
            for row in self.log_ring.drain():
                self._log_message(row)
        self.video.drain()
        self.periodic()
        self.sink.flush()
        stored = self.sink.stored
        for role, ring in self.rings.items():
            ring.set_stored(stored[cycle_topic(role)])

    def take(self, role: str, rows: np.ndarray, extra: list[dict[str, Any]] | None = None
             ) -> None:
        """One robot's rows (``extra``: fields to add to each row's cycle message)."""
        L = self.layouts[role]
        spec = self.streams[role]
        sink = self.sink
        topic, timing = cycle_topic(role), rsi_topic(role)
        if role == "follower":
            self.video.rows(rows)
        for k, row in enumerate(rows.tolist()):  # Python floats: messages built faster
            if sink.ended_early is not None:  # disk full: the rows are drained, not recorded
                return
            sink.row(row[L.T_S])
            t_ns = self.t_ns(row[L.T_S])
            msg = L.cycle_message(row)
            if extra is not None:
                msg.update({key: v for key, v in extra[k].items() if key != "p_true_world_m"})
            sink.write(topic, t_ns, msg)
            if spec.rsi:
                sink.write(timing, t_ns, L.rsi_message(row, self.late_ns))
            if spec.target:
                target = L.target_message(row)
                p_true = None if extra is None else extra[k].get("p_true_world_m")
                if p_true is not None:
                    target = target or {"t_s": msg["t_s"]}
                    target["p_true_world_m"] = p_true
                if target is not None:
                    sink.write("/target", t_ns, target)
            self._latest[role] = rows[k]
            self._t_latest = max(self._t_latest, row[L.T_S])
            self.periodic()

    def periodic(self) -> None:
        """Transforms, image and status when their time has come (run time)."""
        t = self._t_latest
        if not math.isfinite(t) or self.sink.ended_early is not None:
            return
        o = self.options
        if o.tf_rate_hz > 0 and self._links and t >= self._next_tf:
            self._next_tf = t + 1.0 / o.tf_rate_hz
            self._transforms(t)
        if o.image_rate_hz > 0 and t >= self._next_image and self._image(t):
            self._next_image = t + 1.0 / o.image_rate_hz
        if t >= self._next_status:
            self._next_status = t + 1.0
            self.status(t)

    def status(self, t_s: float) -> None:
        dropped = self.dropped()
        self.sink.write("/recorder/status", self.t_ns(t_s), {
            "t_s": t_s, "dropped": dropped, "dropped_total": sum(dropped.values())})

    def behind(self) -> float:
        """How far the writer is behind now: the largest of each ring's undrained rows over
        its catch-up threshold (:func:`catch_up_rows`; 1: at the threshold)."""
        rings = [*self.rings.values(), *(() if self.log_ring is None else (self.log_ring,))]
        return max((r.fill / catch_up_rows(self.options, r.capacity) for r in rings),
                   default=0.0)

    def dropped(self) -> dict[str, int]:
        out = {role: ring.dropped for role, ring in self.rings.items()}
        if self.log_ring is not None:
            out["log"] = self.log_ring.dropped
        return out

    def _transforms(self, t_s: float) -> None:
        t_ns = self.t_ns(t_s)
        transforms = []
        for role, links in self._links.items():
            row = self._latest.get(role)
            if row is None:
                continue
            q = row[self.layouts[role].Q_MEASURED]
            if np.all(np.isfinite(q)):
                transforms += links.messages(q, t_ns)
        if transforms:
            self.sink.write("/tf", t_ns, {"transforms": transforms})

    def _image(self, t_s: float) -> bool:
        """The camera's picture now; False: no follower cycle yet (try again)."""
        if self._image_failed or "follower" not in self._links:
            return True
        row_f = self._latest.get("follower")
        if row_f is None:
            return False
        try:
            png = self._render(row_f)
        except Exception as exc:  # noqa: BLE001 - a picture is not worth the recording
            log.warning("no camera image in the recording: %s", exc)
            self._image_failed = True
            return True
        self.sink.write(IMAGE_TOPIC, self.t_ns(t_s), {
            "timestamp": time_fields(self.t_ns(t_s)), "frame_id": "follower/camera",
            "data": base64.b64encode(png).decode(), "format": "png"})
        return True

    def _render(self, row_f: np.ndarray) -> bytes:
        from stereotrack.robot import Robot
        from stereotrack.sim.cell import Cell
        from stereotrack.view.camera_image import CameraImageRenderer
        from stereotrack.view.pinhole import PinholeCamera
        from stereotrack.view.recording import png_bytes

        f, lead = self.streams["follower"], self.streams.get("leader")
        if self._renderer is None:
            follower = Robot(f.model, T_world_base=np.asarray(f.T_world_base))
            leader = (Robot(lead.model, T_world_base=np.asarray(lead.T_world_base))
                      if lead is not None and lead.model is not None else follower)
            w, h = self.options.image_size_px
            self._renderer = CameraImageRenderer(Cell(follower, leader),
                                                 PinholeCamera(width_px=w, height_px=h), None)
        L = self.layouts["follower"]
        row_l = self._latest.get("leader")
        q_l = None if row_l is None else row_l[self.layouts["leader"].Q_MEASURED]
        p = row_f[L.P_MEASURED]
        if not np.all(np.isfinite(p)):
            p = row_f[L.P_ESTIMATED]
        return png_bytes(self._renderer.render(
            row_f[L.Q_MEASURED], q_l if q_l is not None and np.all(np.isfinite(q_l)) else None,
            p if np.all(np.isfinite(p)) else None))

    def _log_message(self, row: np.ndarray) -> None:
        rec = decode_log_row(row)
        if rec is None:
            return
        t = rec.get("t")
        t_ns = int(t * 1e9) if isinstance(t, int | float) else self.t_ns(max(self._t_latest, 0))
        levelno = int(rec.get("level") or 0)
        level = next((code for lv, code in _LOG_LEVELS if levelno >= lv), 0)
        self.sink.write("/log", t_ns, {
            "timestamp": time_fields(t_ns), "level": level, "message": str(rec.get("message")),
            "name": str(rec.get("name")), "file": str(rec.get("file")),
            "line": max(0, int(rec.get("line") or 0))})

    def close(self) -> WriterReport:
        self.video.drain(final=True)
        if math.isfinite(self._t_latest):
            self.status(self._t_latest)
        dropped = self.dropped()
        self.sink.close()
        for ring in self.rings.values():
            ring.close()
        if self.log_ring is not None:
            self.log_ring.close()
        sink = self.sink
        return WriterReport(str(sink.path), dict(sink.counts), dropped, True, pieces=sink.pieces,
                            ended_early=sink.ended_early, ended_after_s=sink.ended_after_s)
