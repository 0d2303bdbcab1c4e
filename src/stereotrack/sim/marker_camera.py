"""The simulator's follower camera looking at the leader's marker: each capture rendered in
both eyes (:class:`~stereotrack.vision.MarkerPairRenderer`), measured
(:class:`~stereotrack.vision.MarkerMeasurer`) and turned into the world, with the instant its
result reaches the estimator.

Frames: world (the follower's base), the follower's camera (rig) frame T_world_camera at the
capture, the leader's tool0 T_world_tool0 at the capture, the marker on it at T_tool0_marker
(the cell file's ``[leader.marker]``). The marker's pose in the rig frame is

    T_camera_marker = T_world_camera^-1 T_world_tool0 T_tool0_marker;

the measurement is turned into the world, and the picture's angle error taken, by
:func:`stereotrack.vision.world_measurement.in_world`.

Timing: the image is processed at its capture on simulated time (the follower's loop never
waits for it, as a real cell runs it in its own thread or process); its result arrives
``latency_s`` later, drawn uniformly from the given range per frame (seeded), so a slow frame
can arrive after the next one. A covered marker (``covered``) is not drawn: the frame is
refused as ``not_found``.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from stereotrack.calibration.marker import MarkerSpec
from stereotrack.errors import InvalidInputError
from stereotrack.video.frame import VideoFrame
from stereotrack.video.rig import CameraRig
from stereotrack.vision import MarkerMeasurer, MarkerPairRenderer
from stereotrack.vision.world_measurement import WorldMarkerMeasurement, in_world

__all__ = ["MarkerCamera", "MarkerCapture"]


class MarkerCapture(NamedTuple):
    t_arrival_s: float
    """When the result reaches the estimator."""
    world: WorldMarkerMeasurement


def _pose(x: np.ndarray, R: np.ndarray) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = R, x
    return T


class MarkerCamera:
    """Captures of one rig looking at one marker (module docstring).

    Args:
        rig: the follower's camera.
        marker: the marker on the leader's tool0.
        p_marker_point_m: the tracked point in the marker frame.
        latency_s: (shortest, longest) capture-to-result time.
        corner_noise_px, intensity_noise: the renderer's defects.
        sigma_px: the measurer's corner noise (its covariance's scale).
        seed: the renderer's and the latency's generator.
    """

    def __init__(self, rig: CameraRig, marker: MarkerSpec, p_marker_point_m: np.ndarray,
                 latency_s: tuple[float, float] = (0.04, 0.08), corner_noise_px: float = 0.3,
                 intensity_noise: float = 2.0, sigma_px: float = 0.5, seed: int = 0) -> None:
        lo, hi = (float(v) for v in latency_s)
        if not (math.isfinite(lo) and math.isfinite(hi) and 0.0 <= lo <= hi):
            raise InvalidInputError("latency_s", "0 <= shortest <= longest, finite",
                                    f"{latency_s}")
        self.rig, self.marker, self.latency_s = rig, marker, (lo, hi)
        self._renderer = MarkerPairRenderer(rig, marker, seed=seed)
        self._measurer = MarkerMeasurer(rig, marker, p_marker_point_m, sigma_px=sigma_px)
        self._rng = np.random.default_rng(seed + 1)
        self._T_tool0_marker = marker.T_tool0_marker()
        self._noise = (corner_noise_px, intensity_noise)
        self._seq = 0

    def capture(self, t_s: float, camera_pose_world: tuple[np.ndarray, np.ndarray],
                tool0_pose_world: tuple[np.ndarray, np.ndarray], covered: bool = False,
                decoys_world: tuple[np.ndarray, ...] = ()) -> MarkerCapture:
        """The frame captured at t_s with the follower's camera and the leader's tool0 at
        these poses ((x, R) in the world each); ``decoys_world``: more markers of the id in
        the scene (4 x 4 world poses: a second tool marked alike)."""
        x_c, R_c = camera_pose_world
        T_camera_world = np.linalg.inv(_pose(x_c, R_c))
        T_camera_marker = T_camera_world @ _pose(*tool0_pose_world) @ self._T_tool0_marker
        poses = [T_camera_world @ np.asarray(T, dtype=float) for T in decoys_world]
        if not covered:
            poses.append(T_camera_marker)
        pair = self._renderer.render(poses,
                                     corner_noise_px=self._noise[0],
                                     intensity_noise=self._noise[1])
        self._seq += 1
        m = self._measurer.measure(VideoFrame(self._seq, t_s, pair.eyes))
        return MarkerCapture(t_s + self._rng.uniform(*self.latency_s),
                             in_world(m, camera_pose_world))
