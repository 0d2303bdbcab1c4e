"""Running a frame source in real time into the viewer.

A source (:class:`~stereotrack.view.LiveRun` or :class:`~stereotrack.view.ReplayRun`) has a
``period_s``, ``step() -> ViewFrame``, ``finished`` and ``reset()``. The session calls
``step()`` once per period of wall time (divided by ``realtime_factor``), on a drift-free
schedule: the k-th step is due at start + k T / factor. When the machine falls behind by more
than ``MAX_LAG_S`` the schedule restarts from now (the run slows down instead of racing to
catch up) and ``late_restarts`` counts it. The page's Pause and Restart buttons act here.
"""

from __future__ import annotations

import logging
import math
import threading
import time
from typing import Protocol

from stereotrack.errors import InvalidInputError
from stereotrack.view.frame import ViewFrame
from stereotrack.view.recording import CameraRecorder
from stereotrack.view.viewer import CellViewer

__all__ = ["MAX_LAG_S", "FrameSource", "SessionStats", "ViewerSession"]

log = logging.getLogger(__name__)

MAX_LAG_S = 0.25


class FrameSource(Protocol):
    period_s: float

    @property
    def finished(self) -> bool: ...

    def step(self) -> ViewFrame: ...

    def reset(self) -> None: ...


class SessionStats:
    """Counters of a session (read them while it runs or after)."""

    def __init__(self) -> None:
        self.steps = 0
        self.runs_started = 1
        self.late_restarts = 0
        self.wall_time_s = 0.0


class ViewerSession:
    """Feeds a viewer from a source in real time (see module docstring).

    Args:
        viewer: the page.
        source: the frames.
        realtime_factor: run time per wall time (2 plays twice as fast).
        loop: start the source over when it finishes (else :meth:`run` returns).
        recorder: optional; records the camera image of the frames it finds due.
    """

    def __init__(self, viewer: CellViewer, source: FrameSource, *, realtime_factor: float = 1.0,
                 loop: bool = True, recorder: CameraRecorder | None = None) -> None:
        if not (realtime_factor > 0 and realtime_factor < 1e3):
            raise InvalidInputError("realtime_factor", "a factor in (0, 1000)",
                                    f"{realtime_factor}")
        self.viewer = viewer
        self.source = source
        self.realtime_factor = float(realtime_factor)
        self.loop = loop
        self.recorder = recorder
        self.stats = SessionStats()

    def _restart(self) -> None:
        self.source.reset()
        self.viewer.reset_history()
        self.stats.runs_started += 1

    def run(self, stop: threading.Event | None = None, max_wall_s: float | None = None) -> None:
        """Step until the source finishes (without loop), ``stop`` is set, or max_wall_s."""
        if max_wall_s is not None and not (math.isfinite(max_wall_s) and max_wall_s > 0):
            raise InvalidInputError("max_wall_s", "a finite time > 0 s (or none)",
                                    f"{max_wall_s}")
        stop = stop or threading.Event()
        started = time.perf_counter()
        dt = self.source.period_s / self.realtime_factor
        due = started
        recording_done = False
        while not stop.is_set():
            now = time.perf_counter()
            if max_wall_s is not None and now - started >= max_wall_s:
                break
            if self.viewer.take_restart():
                self._restart()
                due = now
            if self.viewer.paused:
                stop.wait(0.05)
                due = time.perf_counter()
                continue
            if self.source.finished:
                if self.recorder is not None:
                    recording_done = True
                if not self.loop:
                    break
                self._restart()
            frame = self.source.step()
            self.stats.steps += 1
            self.viewer.push(frame, now)
            if self.recorder is not None and not recording_done and self.recorder.due(frame.t_s):
                self.recorder.add(frame.t_s, self.viewer.render_image(frame))
            due += dt
            lag = time.perf_counter() - due
            if lag > MAX_LAG_S:
                self.stats.late_restarts += 1
                log.debug("behind the real-time schedule by %.3f s: restarting it", lag)
                due = time.perf_counter()
            elif lag < 0:
                stop.wait(-lag)
        self.stats.wall_time_s = time.perf_counter() - started
        if self.recorder is not None:
            self.recorder.close()
