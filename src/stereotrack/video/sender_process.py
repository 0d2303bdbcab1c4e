"""The video sender in a process of its own: the camera, the encoder and WebRTC off the cell's
control process (its GIL, its CPU share: the RSI loop's reply latency must not suffer from
the video), behind the same interface as :class:`~stereotrack.video.rtc_sender.VideoSender`
(``start``, ``close``, ``answer`` -> a future, ``presented``, ``request_key_frame``,
``figures``).

    cell process: VideoSenderProcess --socket pair--> child: open_source(spec) -> VideoSender

The child is a new interpreter (``subprocess``, not ``multiprocessing``: the cell may itself
be a daemonic worker, which may have no children of its own); the spec and the cell file go
to it pickled, as the first message on the socket pair.

Recording (:meth:`VideoSenderProcess.record_into`, once the recorder's writer runs): the child
opens a :class:`~stereotrack.recording.video_recording.VideoRecording` of every frame
(:mod:`stereotrack.video.recorded_video`: the encoding stays in the child) and sends its
packets up the socket pair; the cell process forwards them to the writer's video pipe. Close
this process before the recorder (its last packet, ``end``, goes before ``closed``).

The child runs at the spec's ``nice`` (default ``VIDEO_NICE``, 5; never higher in priority
than its parent): the control loop and the link come before the picture when the CPU is
short; with the server pinned to a CPU (``spec.server_cpu``, ``--cpu N``) the child and the
processes it starts run on the other CPUs.

``open_source(joints=...)``: both robots' joints ``(q_follower_rad, q_leader_rad)`` (the
simulated camera draws from them) are read in the cell process at the source's rate and sent
to the child; before the first, the cell file's start positions. The child ends when the
pipe closes (its parent gone) or on :meth:`close`; its figures come every 0.5 s.
"""

from __future__ import annotations

import concurrent.futures
import contextlib
import itertools
import logging
import os
import socket
import subprocess
import sys
import threading
import time
from multiprocessing.connection import Connection
from typing import Any

__all__ = ["VIDEO_NICE", "VideoSenderProcess"]

log = logging.getLogger(__name__)

VIDEO_NICE = 5


def child_main(fd: int) -> None:
    """The child's entry (``python -c``): its end of the socket pair is ``fd``."""
    conn = Connection(fd)
    spec, cell, with_joints = conn.recv()
    nice = getattr(spec, "nice", VIDEO_NICE)
    with contextlib.suppress(OSError, AttributeError):  # before any thread: all inherit it
        os.setpriority(os.PRIO_PROCESS, 0, max(nice, os.getpriority(os.PRIO_PROCESS, 0)))
    from stereotrack.rsi.timing.realtime import keep_off_cpu

    keep_off_cpu(getattr(spec, "server_cpu", None), "video")
    _child(conn, spec, cell, with_joints)


def _child(conn: Any, spec: Any, cell: Any, with_joints: bool) -> None:
    from stereotrack.video.video_spec import open_in_process

    logging.basicConfig(level=logging.WARNING, format="%(levelname)s video %(name)s: %(message)s")
    lock = threading.Lock()
    latest: dict[str, Any] = {"q": None}

    def send(msg: tuple) -> None:
        with lock:
            conn.send(msg)

    if with_joints and cell is not None:
        import numpy as np

        latest["q"] = (np.radians(cell.follower.start_deg), np.radians(cell.leader.start_deg))
    try:
        sender = open_in_process(spec, cell, (lambda: latest["q"]) if with_joints else None)
    except Exception as exc:  # noqa: BLE001 (said to the parent, which raises it)
        send(("failed", f"{type(exc).__name__}: {exc}"))
        return
    sender.start()
    send(("started", None))
    t_fig = 0.0

    def figures() -> dict[str, Any]:
        rec = sender.recording
        return {**sender.figures_full(), "recording": _stats(rec)}

    try:
        while True:
            if time.perf_counter() - t_fig > 0.5:
                send(("figures", figures()))
                t_fig = time.perf_counter()
            if not conn.poll(0.1):
                continue
            msg = conn.recv()
            if msg[0] == "close":
                break
            if msg[0] == "joints":
                import numpy as np

                latest["q"] = tuple(np.asarray(q, dtype=float) for q in msg[1])
            elif msg[0] == "key":
                sender.request_key_frame()
            elif msg[0] == "record" and sender.recording is None:
                from stereotrack.video.recorded_video import open_recording

                sender.recording = open_recording(sender.source, cell,
                                                  lambda m: send(("rec", m)))
            elif msg[0] == "presented":
                sender.presented(msg[1], msg[2])
            elif msg[0] == "answer":
                req = msg[1]
                fut = sender.answer(*msg[2:])
                fut.add_done_callback(lambda f, r=req: send(
                    ("answer", r, None, f.result()) if f.exception() is None
                    else ("answer", r, f"{type(f.exception()).__name__}: {f.exception()}",
                          None)))
    except (EOFError, OSError):
        pass
    finally:
        sender.close()
        rec, sender.recording = sender.recording, None
        try:
            if rec is not None:
                rec.close()  # its last packets and "end", before "closed"
            send(("figures", {**sender.figures_full(),
                              "recording": _stats(rec)}))
            send(("closed", None))
        except (OSError, ValueError):
            pass


def _stats(recording: Any) -> dict[str, Any] | None:
    """The video recording's figures (JSON-able), None: not recording."""
    import dataclasses

    return None if recording is None else dataclasses.asdict(recording.stats)


class VideoSenderProcess:
    """Module docstring. Args: spec: the :class:`~stereotrack.video.video_spec.VideoSpec`;
    cell: the cell file; joints: ``() -> q`` (None: the source needs none)."""

    def __init__(self, spec: Any, cell: Any = None, joints: Any = None,
                 start_timeout_s: float = 60.0) -> None:
        self.spec = spec
        self.cell = cell
        self.joints = joints
        self.start_timeout_s = float(start_timeout_s)
        self._figures: dict[str, Any] = {}
        self._futures: dict[int, concurrent.futures.Future] = {}
        self._ids = itertools.count(1)
        self._lock = threading.Lock()
        self._started = threading.Event()
        self._failed: str | None = None
        self._stop = threading.Event()
        self._threads: list[threading.Thread] = []
        self._conn: Any = None
        self._proc: Any = None
        self._record: Any = None
        """The writer's video pipe's ``send`` (:meth:`record_into`)."""
        self.recording_forwarded = 0
        self.recording_lost = 0
        """Packets not passed on: the writer's pipe broken."""

    def start(self) -> VideoSenderProcess:
        from stereotrack.errors import StereotrackError

        mine, theirs = socket.socketpair()
        fd = theirs.fileno()
        self._proc = subprocess.Popen(
            [sys.executable, "-c", "import sys; from stereotrack.video.sender_process import "
             f"child_main; child_main({fd})"], pass_fds=(fd,), env={**os.environ},
            stdin=subprocess.DEVNULL)
        theirs.close()
        self._conn = Connection(mine.detach())
        self._send((self.spec, self.cell, self.joints is not None))
        loops = [self._reader] + ([self._joints_loop] if self.joints is not None else [])
        for loop in loops:
            th = threading.Thread(target=loop, name=f"video-{loop.__name__}", daemon=True)
            th.start()
            self._threads.append(th)
        if not self._started.wait(self.start_timeout_s) or self._failed is not None:
            self.close()
            raise StereotrackError(f"the video did not start: {self._failed or 'no answer'}")
        return self

    @property
    def pid(self) -> int | None:
        """The video process's id (None before :meth:`start`)."""
        return None if self._proc is None else self._proc.pid

    def _send(self, msg: tuple) -> None:
        with self._lock:
            self._conn.send(msg)

    def _reader(self) -> None:
        while True:
            try:
                msg = self._conn.recv()
            except (EOFError, OSError):
                break
            kind = msg[0]
            if kind == "rec":
                self._forward(msg[1])
            elif kind == "figures":
                self._figures = msg[1]
            elif kind == "answer":
                fut = self._futures.pop(msg[1], None)
                if fut is not None:
                    if msg[2] is None:
                        fut.set_result(tuple(msg[3]))
                    else:
                        fut.set_exception(ValueError(msg[2]))
            elif kind == "started":
                self._started.set()
            elif kind == "failed":
                self._failed = msg[1]
                self._started.set()
            elif kind == "closed":
                break
        for fut in list(self._futures.values()):
            if not fut.done():
                fut.set_exception(ValueError("the video process ended"))

    def record_into(self, recorder: Any) -> None:
        """Record the video into ``recorder`` (a started
        :class:`~stereotrack.recording.recorder.Recorder`: module docstring)."""
        from stereotrack.errors import StereotrackError

        pipe = recorder.video_pipe
        if pipe is None:
            raise StereotrackError("the recorder's writer is not running: start it first")
        self._record = pipe.send
        self._send(("record",))

    def _forward(self, packet: tuple) -> None:
        send = self._record
        if send is None:
            self.recording_lost += 1
            return
        try:
            send(packet)
            self.recording_forwarded += 1
        except (BrokenPipeError, EOFError, OSError, ValueError) as exc:
            if self.recording_lost == 0:
                log.error("video recording: the recorder's writer is gone (%s)", exc)
            self.recording_lost += 1

    def _joints_loop(self) -> None:
        period = 1.0 / float(getattr(self.spec, "fps", None) or 30.0)
        while not self._stop.wait(period):
            try:
                q = self.joints()
                if q is not None:
                    self._send(("joints", tuple(tuple(float(v) for v in x) for x in q)))
            except (OSError, ValueError) as exc:
                log.debug("video: joints not sent: %s", exc)
                return

    def answer(self, vid: str, sdp: str, sdp_type: str = "offer") -> concurrent.futures.Future:
        fut: concurrent.futures.Future = concurrent.futures.Future()
        req = next(self._ids)
        self._futures[req] = fut
        try:
            self._send(("answer", req, vid, sdp, sdp_type))
        except (OSError, ValueError) as exc:
            self._futures.pop(req, None)
            fut.set_exception(ValueError(f"the video process is gone: {exc}"))
        return fut

    def presented(self, vid: str, frames: list[tuple[int, float]]) -> None:
        try:
            self._send(("presented", vid, list(frames)))
        except (OSError, ValueError) as exc:
            log.debug("video: presented frames not passed on: %s", exc)

    def request_key_frame(self) -> None:
        with contextlib.suppress(OSError, ValueError):
            self._send(("key",))

    def figures(self) -> dict[str, Any]:
        """The child's newest figures (VideoSender.figures, plus its skipped frames)."""
        f = self._figures
        if not f:
            w, h = self.spec.size_px or (0, 0)
            return {"viewers": 0, "fps": 0.0, "bitrate_bps": 0.0, "target_bitrate_bps": 0.0,
                    "size_px": [w, h], "eyes": self.spec.eyes or 2, "latency_ms": None,
                    "camera_age_s": None, "frames_encoded": 0, "key_frames": 0,
                    "encode_cpu_ms": 0.0}
        return f

    def close(self) -> None:
        self._stop.set()
        if self._proc is None:
            return
        with contextlib.suppress(OSError, ValueError):
            self._send(("close",))
        try:
            self._proc.wait(timeout=10.0)
        except subprocess.TimeoutExpired:
            self._proc.terminate()
            self._proc.wait(timeout=5.0)
        for th in self._threads:
            th.join(timeout=3.0)
        self._conn.close()

    def __enter__(self) -> VideoSenderProcess:
        return self.start()

    def __exit__(self, *exc: object) -> None:
        self.close()
