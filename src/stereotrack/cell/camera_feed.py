"""A real camera's frames measured for the follower's target (``cell run --target vision
--camera SOURCE``): the camera captures on its own clock, each frame is stamped at its capture
on the cell PC's clock (:class:`~stereotrack.video.frame.VideoFrame`), placed with the
follower's camera pose at that instant and measured off the RSI answer path.

Frames: world (the follower's base), the follower's camera (rig) frame T_world_camera(t) =
FK_f(q_f(t)) from its measured joints. The follower's session records (t_k, T_world_camera(t_k))
every cycle (:meth:`CameraFeed.record_pose`, from
:class:`~stereotrack.cell.vision_target.VisionTarget`); a frame captured at t_c takes the pose of
the cycle nearest to t_c (at most half a cycle off: 2 ms on a KR C4; a frame more than
``pose_slack_s`` outside the recorded cycles is not measured, counted ``no_pose``).

Threads: a reader takes each frame from the source (``read``, blocking up to
``read_timeout_s``) and hands it, with its pose, to the measurer's own thread
(:class:`~stereotrack.vision.MarkerWorker`: detection, triangulation, fit, into the world; one
frame waits at most, a newer one replaces it, ``dropped`` counts the replaced). The control
cycle only takes the finished measurements (:meth:`results`), never waiting.
"""

from __future__ import annotations

import bisect
import logging
import math
import threading
from collections import deque
from typing import Any

import numpy as np

from stereotrack.vision.emulated_camera_process import CameraResult

__all__ = ["CameraFeed"]

log = logging.getLogger(__name__)

_POSES_KEPT = 1000
"""Cycles of camera poses kept: 4 s of a 4 ms cycle (a frame delivered later is not placed)."""


class CameraFeed:
    """A camera source's frames measured for the follower's target (module docstring).

    Args:
        source: the camera source (``read(timeout_s)``, ``close``).
        rig: its eyes (the cell file's camera: :meth:`~stereotrack.video.rig.CameraRig.
            from_cell`).
        marker: the marker on the leader's tool0.
        p_marker_point_m: the tracked point in the marker frame.
        sigma_px: the measurer's corner noise.
        pose_slack_s: how far outside the recorded cycles a frame may be stamped.
        read_timeout_s: the reader's wait for a frame (a camera that stops is counted).
    """

    records_poses = True
    """:class:`~stereotrack.cell.vision_target.VisionTarget` records the camera's pose each
    cycle instead of asking for captures."""

    def __init__(self, source: Any, rig: Any, marker: Any, p_marker_point_m: np.ndarray, *,
                 sigma_px: float = 0.5, pose_slack_s: float = 0.02,
                 read_timeout_s: float = 0.5) -> None:
        from stereotrack.vision import MarkerMeasurer, MarkerWorker

        self.source = source
        self._worker = MarkerWorker(MarkerMeasurer(rig, marker, p_marker_point_m,
                                                   sigma_px=sigma_px))
        self._poses: deque[tuple[float, tuple[np.ndarray, np.ndarray]]] = deque(
            maxlen=_POSES_KEPT)
        self._lock = threading.Lock()
        self.pose_slack_s = float(pose_slack_s)
        self.read_timeout_s = float(read_timeout_s)
        self.frames = 0
        """Frames read from the source and handed to the measurer."""
        self.no_pose = 0
        self.silences = 0
        """Reads that timed out (the camera delivered nothing for ``read_timeout_s``)."""
        self.failed: str | None = None
        self.in_flight_t_s: float | None = None
        """Never set: the frames are not awaited (real time only)."""
        self._stop = threading.Event()
        self._reader = threading.Thread(target=self._read_loop, name="stereotrack-camera-feed",
                                        daemon=True)
        self._reader.start()

    # -- the follower's side -------------------------------------------------------------------
    def record_pose(self, t_s: float, camera_pose_world: tuple[np.ndarray, np.ndarray]) -> None:
        """The follower's camera pose (x_c, R_c) at cycle time t_s (in time order)."""
        with self._lock:
            self._poses.append((float(t_s), camera_pose_world))

    def pose_at(self, t_s: float) -> tuple[np.ndarray, np.ndarray] | None:
        """The recorded pose nearest to t_s (module docstring); None outside the record."""
        with self._lock:
            poses = list(self._poses)
        if not poses or not (poses[0][0] - self.pose_slack_s <= t_s
                             <= poses[-1][0] + self.pose_slack_s):
            return None
        times = [t for t, _ in poses]
        i = bisect.bisect_left(times, t_s)
        near = min((j for j in (i - 1, i) if 0 <= j < len(poses)),
                   key=lambda j: abs(times[j] - t_s))
        return poses[near][1]

    def submit(self, *args: Any) -> None:
        """Nothing: the camera captures on its own (for the emulated camera's interface)."""
        return None

    def results(self) -> list[CameraResult]:
        """The frames measured since the last call, oldest first, with their measuring time
        (no rendering: NaN); never blocks."""
        return [CameraResult(0, w, math.nan, dt) for w, dt in self._worker.timed_results()]

    def wait(self, timeout_s: float = 30.0) -> None:
        return None

    @property
    def measured(self) -> int:
        return self._worker.measured

    @property
    def dropped(self) -> int:
        return self._worker.dropped

    # -- the reader ----------------------------------------------------------------------------
    def _read_loop(self) -> None:
        while not self._stop.is_set():
            try:
                frame = self.source.read(self.read_timeout_s)
            except Exception as exc:  # noqa: BLE001 - a camera's end: the target goes stale
                self.failed = f"the camera failed: {exc}"
                log.error("%s: no more images", self.failed)
                return
            if frame is None:
                self.silences += 1
                continue
            pose = self.pose_at(frame.t_capture_s)
            if pose is None:
                self.no_pose += 1
                continue
            self._worker.submit(frame, pose)
            self.frames += 1

    def close(self) -> None:
        """Stop reading and measuring, close the source (once; again: nothing)."""
        if self._stop.is_set():
            return
        self._stop.set()
        self._reader.join(self.read_timeout_s + 2.0)
        self._worker.close()
        self.source.close()
