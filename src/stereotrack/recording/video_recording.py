"""The camera's frames into the recording: each eye H.264-encoded at a recording quality, off the
control loop (:class:`VideoRecording`, made by
:meth:`stereotrack.recording.recorder.Recorder.add_video`).

The cell's video pipeline calls :meth:`VideoRecording.add` with each
:class:`~stereotrack.video.frame.VideoFrame` and :meth:`VideoRecording.add_presented` with each
frame the operator's page reports presented (the glass-to-glass latency). ``add`` only puts the
frame into a bounded queue (``queue_frames``, default 8: a quarter of a second at 30 fps): one
thread of its own takes it from there, encodes each eye with an
:class:`~stereotrack.video.encoder.H264Encoder` of its own and sends the packets to the writer
(:mod:`stereotrack.recording.video_writer`), which writes the messages. A full queue drops the
frame and counts it (:attr:`VideoStats.dropped`), so a slow machine loses frames of the
recording, never time of the loop. A frame that does not fit the calibration (another size,
another number of eyes), a capture time that is not finite or not after the last one, a report
that is not finite: not recorded, counted in :attr:`VideoStats.rejected` and said once in the
log (these methods never raise: they run inside the video loop).

Recording quality: an average ``bits_per_pixel`` of 0.15 (x264 ultrafast at CRF 18 on
camera-like pictures spends 0.152 bit per pixel: 45 dB luma PSNR,
``../shared/reference/video.md``), so 1.4 Mbit/s per 640x480 eye at 30 fps; a VBV buffer of 1 s
(not the link's 0.1 s: a file takes a key frame's burst) and a key frame every second (Foxglove
seeks to the key frame before; a piece of a split recording is decodable from its first key
frame). The link's encoder adapts to the link; this one does not.
"""

from __future__ import annotations

import logging
import math
import queue
import threading
import time
from collections import Counter, deque
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from stereotrack.errors import InvalidInputError
from stereotrack.recording.video_calibration import EyeCalibration

__all__ = ["VideoRecording", "VideoStats"]

log = logging.getLogger(__name__)

_STOP = object()


@dataclass(frozen=True)
class VideoStats:
    """What the video recording did so far."""

    frames: int
    """Frames encoded and sent to the writer."""
    key_frames: int
    dropped: int
    """Frames dropped: the queue full (the encoder behind), or the writer gone."""
    rejected: dict[str, int]
    """Frames and reports refused, by reason (bad input)."""
    presented: int
    """Presented-frame reports sent."""
    encode_cpu_s: float
    """The encoding thread's CPU time (both eyes' conversion and x264)."""
    bytes: int

    @property
    def encode_ms_per_frame(self) -> float | None:
        return 1e3 * self.encode_cpu_s / self.frames if self.frames else None


class VideoRecording:
    """Args: send: takes each packet for the writer (a pipe's ``send``; called from the
    encoding thread only); eyes: each eye's calibration (1 or 2; the rig's ``EyeModel`` or
    :class:`EyeCalibration`); fps: the source's rate; bits_per_pixel, keyint_s: the recording
    quality (module docstring); queue_frames: the bounded queue; threaded: False encodes
    inside :meth:`add` (a recording written after the run, no loop to keep)."""

    def __init__(self, send: Callable[[tuple[Any, ...]], None], eyes: tuple[Any, ...],
                 fps: float, *, bits_per_pixel: float = 0.15, keyint_s: float = 1.0,
                 queue_frames: int = 8, threaded: bool = True) -> None:
        from stereotrack.video.encoder import H264Encoder

        self.eyes = tuple(EyeCalibration.of(e) for e in eyes)
        if len(self.eyes) not in (1, 2) or len({e.size_px for e in self.eyes}) != 1:
            raise InvalidInputError("eyes", "one or two eyes of one size",
                                    f"{[e.size_px for e in self.eyes]}")
        if not (math.isfinite(bits_per_pixel) and 0.01 <= bits_per_pixel <= 2.0):
            raise InvalidInputError("bits_per_pixel", "0.01 .. 2", f"{bits_per_pixel}")
        if not (isinstance(queue_frames, int) and queue_frames >= 1):
            raise InvalidInputError("queue_frames", "an integer >= 1", repr(queue_frames))
        self.size_px = self.eyes[0].size_px
        w, h = self.size_px
        self.bitrate_bps = bits_per_pixel * w * h * fps
        """Per eye."""
        self._encoders = [H264Encoder(self.size_px, fps, self.bitrate_bps, keyint_s=keyint_s,
                                      vbv_s=1.0) for _ in self.eyes]
        self._send = send
        self._queue: queue.Queue[Any] = queue.Queue(queue_frames)
        self._reports: deque[tuple[Any, ...]] = deque(maxlen=4096)
        self._rejected: Counter[str] = Counter()
        self._dropped = 0
        self._frames = self._keys = self._presented = self._bytes = 0
        self._cpu_s = 0.0
        self._last_t = -math.inf
        self._broken = False
        self._lock = threading.Lock()
        self._send(("config", self.eyes, float(fps), float(self.bitrate_bps)))
        self._thread: threading.Thread | None = None
        if threaded:
            self._thread = threading.Thread(target=self._run, name="stereotrack-video-recording",
                                            daemon=True)
            self._thread.start()

    # -- the video loop's side (never raises, never waits) ---------------------------------------
    def add(self, frame: Any) -> bool:
        """Record ``frame`` (a VideoFrame): True when queued (module docstring)."""
        t = frame.t_capture_s
        why = None
        if not math.isfinite(t):
            why = "a capture time that is not finite"
        elif t <= self._last_t:
            why = "a capture time not after the last frame's"
        elif len(frame.eyes) != len(self.eyes) or frame.size_px != self.size_px:
            why = (f"{len(frame.eyes)} eye(s) of {frame.size_px[0]}x{frame.size_px[1]} px, not "
                   f"the calibration's {len(self.eyes)} of {self.size_px[0]}x{self.size_px[1]}")
        if why is not None:
            self._reject(why)
            return False
        self._last_t = t
        if self._thread is None:
            self._encode(frame)
            return True
        try:
            self._queue.put_nowait(frame)
        except queue.Full:
            with self._lock:
                self._dropped += 1
            return False
        return True

    def add_presented(self, seq: int, t_capture_s: float, t_presented_s: float,
                      latency_ms: float) -> bool:
        """A frame the operator's page presented: its ``seq``, capture and presentation times
        on the cell's run clock, and its glass-to-glass latency (``/follower/camera/latency``).
        True when taken."""
        values = (t_capture_s, t_presented_s, latency_ms)
        if not (isinstance(seq, int) and seq >= 0 and all(
                isinstance(v, int | float) and math.isfinite(v) for v in values)):
            self._reject("a presented-frame report with a bad value")
            return False
        report = ("presented", seq, float(t_capture_s), float(t_presented_s),
                  float(latency_ms))
        if self._thread is None:
            self._deliver(report)
        else:
            self._reports.append(report)
        return True

    def _reject(self, why: str) -> None:
        with self._lock:
            self._rejected[why] += 1
            first = self._rejected[why] == 1
        if first:
            log.warning("video recording: a frame or report not recorded (%s); further ones "
                        "are counted", why)

    # -- the encoding thread -----------------------------------------------------------------
    def _run(self) -> None:
        while True:
            try:
                item = self._queue.get(timeout=0.05)
            except queue.Empty:
                item = None
            while self._reports:
                self._deliver(self._reports.popleft())
            if item is _STOP:
                return
            if item is not None:
                self._encode(item)

    def _encode(self, frame: Any) -> None:
        t0 = time.thread_time()
        packets = []
        for enc, eye in zip(self._encoders, frame.eyes, strict=True):
            for p in enc.encode(type(frame)(frame.seq, frame.t_capture_s, (eye,))):
                packets.append((p.data, p.key))
        self._cpu_s += time.thread_time() - t0
        if len(packets) != len(self.eyes):  # x264 held a picture back (never with zerolatency)
            with self._lock:
                self._dropped += 1
            return
        with self._lock:
            dropped, rejected = self._dropped, sum(self._rejected.values())
        if self._deliver(("frame", int(frame.seq), float(frame.t_capture_s), tuple(packets),
                          dropped, rejected)):
            self._frames += 1
            self._keys += all(k for _, k in packets)
            self._bytes += sum(len(d) for d, _ in packets)

    def _deliver(self, message: tuple[Any, ...]) -> bool:
        if self._broken:
            self._lose(message)
            return False
        try:
            self._send(message)
        except (BrokenPipeError, EOFError, OSError) as exc:
            self._broken = True
            log.error("video recording: the writer is gone (%s); frames are dropped", exc)
            self._lose(message)
            return False
        self._presented += message[0] == "presented"
        return True

    def _lose(self, message: tuple[Any, ...]) -> None:
        if message[0] == "frame":
            with self._lock:
                self._dropped += 1

    # -- the end -------------------------------------------------------------------------------
    @property
    def stats(self) -> VideoStats:
        with self._lock:
            return VideoStats(self._frames, self._keys, self._dropped, dict(self._rejected),
                              self._presented, self._cpu_s, self._bytes)

    def close(self, timeout_s: float = 30.0) -> VideoStats:
        """Encode what is queued, send the last counts; returns the stats."""
        if self._thread is not None:
            try:
                self._queue.put(_STOP, timeout=timeout_s)
            except queue.Full:
                log.error("video recording: the encoder is stuck")
            self._thread.join(timeout_s)
            if self._thread.is_alive():
                log.error("video recording: the encoder did not finish within %.0f s",
                          timeout_s)
            self._thread = None
        while self._reports:
            self._deliver(self._reports.popleft())
        s = self.stats
        self._deliver(("end", s))
        return s

    def __enter__(self) -> VideoRecording:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
