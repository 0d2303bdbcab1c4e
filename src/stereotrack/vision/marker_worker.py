"""The marker measurement in its own thread, off the control cycle: the cycle hands over each
frame with the camera's pose at its capture and takes the finished measurements, never
waiting for either.

    cycle:   worker.submit(frame, T_world_camera)   (returns at once)
             for w in worker.results(): estimator.update_vision(w.t_capture_s, ...)
    thread:  measure (detect, triangulate, fit: 10-40 ms a stereo pair), turn into the world
             (:func:`~stereotrack.vision.world_measurement.in_world`), queue the result

One frame waits at most: a frame submitted while another still waits replaces it (the newest
picture is the useful one; ``dropped`` counts the replaced). Results keep their capture time,
so the estimator places them in the past where they belong
(:class:`~stereotrack.estimation.FusedTargetEstimator`). OpenCV's detector and numpy release
the GIL; for a cell whose control loop shares the core, run the worker in a process instead
(the same two calls over a pipe: :class:`~stereotrack.vision.emulated_camera_process.
EmulatedCameraProcess` does so for the emulated camera, which also draws the pictures there;
this thread is for frames that are already in this process, e.g. a real camera's).

``close`` (or leaving the ``with`` block) stops the thread within ``join_timeout_s``.
"""

from __future__ import annotations

import logging
import threading
from collections import deque

import numpy as np

from stereotrack.errors import InvalidInputError
from stereotrack.video.frame import VideoFrame
from stereotrack.vision.marker_measurement import MarkerMeasurer
from stereotrack.vision.world_measurement import WorldMarkerMeasurement, in_world

__all__ = ["MarkerWorker"]

log = logging.getLogger(__name__)


class MarkerWorker:
    """The measurer's thread (module docstring)."""

    def __init__(self, measurer: MarkerMeasurer, join_timeout_s: float = 2.0) -> None:
        if not join_timeout_s > 0.0:
            raise InvalidInputError("join_timeout_s", "a time > 0 s", f"{join_timeout_s}")
        self._measurer = measurer
        self._join_timeout_s = join_timeout_s
        self._cond = threading.Condition()
        self._waiting: tuple[VideoFrame, tuple[np.ndarray, np.ndarray]] | None = None
        self._done: deque[tuple[WorldMarkerMeasurement, float]] = deque()
        self._stop = False
        self.dropped = 0
        self.measured = 0
        self.busy_s = 0.0
        """Total time spent measuring (the worker's load: busy_s / elapsed)."""
        self._thread = threading.Thread(target=self._loop, name="stereotrack-marker",
                                        daemon=True)
        self._thread.start()

    def submit(self, frame: VideoFrame, camera_pose_world: tuple[np.ndarray, np.ndarray]
               ) -> None:
        """Queue the frame (x_c, R_c its camera pose at capture); never blocks."""
        with self._cond:
            if self._waiting is not None:
                self.dropped += 1
            self._waiting = (frame, camera_pose_world)
            self._cond.notify()

    def results(self) -> list[WorldMarkerMeasurement]:
        """The measurements finished since the last call (refusals included), oldest first."""
        return [w for w, _ in self.timed_results()]

    def timed_results(self) -> list[tuple[WorldMarkerMeasurement, float]]:
        """:meth:`results` with each one's measuring time [s] (wall, in the thread)."""
        with self._cond:
            out = list(self._done)
            self._done.clear()
        return out

    def _loop(self) -> None:
        import time

        while True:
            with self._cond:
                while self._waiting is None and not self._stop:
                    self._cond.wait()
                if self._stop:
                    return
                frame, pose = self._waiting
                self._waiting = None
            t0 = time.perf_counter()
            result = in_world(self._measurer.measure(frame), pose)
            with self._cond:
                dt = time.perf_counter() - t0
                self.busy_s += dt
                self.measured += 1
                self._done.append((result, dt))

    def close(self) -> None:
        with self._cond:
            self._stop = True
            self._cond.notify()
        self._thread.join(self._join_timeout_s)
        if self._thread.is_alive():
            log.warning("the marker worker did not stop within %.1f s", self._join_timeout_s)

    def __enter__(self) -> MarkerWorker:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
