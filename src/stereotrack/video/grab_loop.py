"""The thread behind a camera source whose grabbing blocks (an OpenCV device, a plug-in's frame
grabber): it grabs in a loop and hands the frames to :meth:`GrabLoop.read` through a short
queue, so that ``read(timeout_s)`` keeps its timeout whatever the device does.

``grab()`` returns ``(eyes, t_capture_s)`` (the images, RGB, and the capture instant on the
cell's clock), None when no frame came (a device's own timeout: the loop tries again), or
:data:`END` (a video file's end: the loop stops, ``read`` returns None from then on). ``seq``
counts the grabbed frames from 1; with ``drop_old`` (a live camera) a full queue drops its
oldest frame, so a slow reader sees a gap in ``seq``, never a growing delay; without it (a
file read faster than real time) the loop waits for the reader. An exception in ``grab`` or a
frame ``check`` refuses is logged and counted (``stats``), never the end of the loop: a camera
that stops delivering makes ``read`` return None, and frames flow again when it resumes.
``period_s`` paces the grabs (a video file played at its frame rate). ``release`` runs in the
loop's thread when it ends, so a device is never released under a grab in progress.
"""

from __future__ import annotations

import logging
import queue
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from stereotrack.video.frame import VideoFrame

__all__ = ["END", "GrabLoop", "SourceStats"]

log = logging.getLogger(__name__)

END = object()
"""What ``grab`` returns at the end of a stream."""
_RETRY_S = 0.05


@dataclass(frozen=True)
class SourceStats:
    frames: int
    """Frames grabbed (the last ``seq``)."""
    dropped: int
    """Grabbed but dropped unread (a reader slower than the camera)."""
    rejected: int
    """Refused by the frame check (wrong size, eyes, type)."""
    errors: int
    """Exceptions in the grabber."""
    t_last_frame_s: float | None
    """The last good frame's capture time (None: none yet)."""
    ended: bool


class GrabLoop:
    def __init__(self, name: str, grab: Callable[[], object],
                 check: Callable[[VideoFrame], str | None] | None = None, *,
                 drop_old: bool = True, depth: int = 2, period_s: float | None = None,
                 release: Callable[[], None] | None = None,
                 clock: Callable[[], float] = time.perf_counter) -> None:
        self.name = name
        self._grab, self._check, self._release = grab, check, release
        self._drop_old, self._period_s, self._clock = drop_old, period_s, clock
        self._queue: queue.Queue[VideoFrame] = queue.Queue(maxsize=max(1, depth))
        self._stop = threading.Event()
        self._ended = threading.Event()
        self._seq = self._dropped = self._rejected = self._errors = 0
        self._t_last: float | None = None
        self._thread = threading.Thread(target=self._run, name=f"grab {name}", daemon=True)
        self._thread.start()

    @property
    def stats(self) -> SourceStats:
        return SourceStats(self._seq, self._dropped, self._rejected, self._errors, self._t_last,
                           self._ended.is_set())

    def read(self, timeout_s: float) -> VideoFrame | None:
        """The next frame, or None if none came within ``timeout_s`` (or the stream ended)."""
        deadline = time.monotonic() + max(0.0, timeout_s)
        while True:
            try:
                return self._queue.get(timeout=min(0.05, max(0.0, deadline - time.monotonic())))
            except queue.Empty:
                if self._ended.is_set() and self._queue.empty():
                    return None
                if time.monotonic() >= deadline:
                    return None

    def close(self, timeout_s: float = 2.0) -> None:
        self._stop.set()
        if self._thread is not threading.current_thread():
            self._thread.join(timeout_s)
            if self._thread.is_alive():
                log.warning("%s: the grabber did not return within %.1f s; it is released "
                            "when it does", self.name, timeout_s)

    def _run(self) -> None:
        t_next = self._clock()
        try:
            while not self._stop.is_set():
                if self._period_s is not None:
                    self._stop.wait(max(0.0, t_next - self._clock()))
                    t_next = max(t_next + self._period_s, self._clock() - self._period_s)
                    if self._stop.is_set():
                        break
                got = self._grab_once()
                if got is END:
                    break
                if got is not None:
                    self._deliver(got)  # type: ignore[arg-type]
        finally:
            self._ended.set()
            if self._release is not None:
                try:
                    self._release()
                except Exception as exc:  # noqa: BLE001 (releasing must not raise at close)
                    log.warning("%s: release failed: %s", self.name, exc)

    def _grab_once(self) -> object:
        try:
            return self._grab()
        except Exception as exc:  # noqa: BLE001 (a grabber's error is counted, not fatal)
            self._errors += 1
            if self._errors == 1 or self._errors % 100 == 0:
                log.warning("%s: grab failed (%d so far): %s", self.name, self._errors, exc)
            self._stop.wait(_RETRY_S)
            return None

    def _deliver(self, got: tuple[tuple[np.ndarray, ...], float]) -> None:
        eyes, t_capture_s = got
        try:
            frame = VideoFrame(self._seq + 1, float(t_capture_s), tuple(eyes))
            reason = None if self._check is None else self._check(frame)
        except Exception as exc:  # noqa: BLE001 (a malformed frame is refused, not fatal)
            reason = str(exc)
        if reason is not None:
            self._rejected += 1
            if self._rejected == 1 or self._rejected % 100 == 0:
                log.warning("%s: frame refused (%d so far): %s", self.name, self._rejected,
                            reason)
            return
        self._seq += 1
        self._t_last = frame.t_capture_s
        while not self._stop.is_set():
            try:
                self._queue.put_nowait(frame)
                return
            except queue.Full:
                if self._drop_old:
                    try:
                        self._queue.get_nowait()
                        self._dropped += 1
                    except queue.Empty:
                        pass
                else:
                    self._stop.wait(0.01)
