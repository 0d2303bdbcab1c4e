"""A marker measurement turned into the world with the camera's pose at its capture, and the
angle error the picture shows.

Frames: the rig (camera) frame of :mod:`stereotrack.video.rig`, its pose in the world
T_world_camera = (x_c, R_c) at the capture (the follower's kinematics at the joints read then).

    p_world = x_c + R_c p_camera,    C_world = R_c C_camera R_c^T,

    theta_image = atan2(|p_camera x e3|, p_camera . e3)

theta_image is the angle between the view axis e3 and the measured direction of the tracked
point: the pointing error a lab sees in the picture (a calibration error or a bent tool shows
here, not in the kinematics). A refused measurement gives NaN throughout.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from stereotrack.vision.marker_measurement import MarkerMeasurement

__all__ = ["WorldMarkerMeasurement", "in_world"]


class WorldMarkerMeasurement(NamedTuple):
    t_capture_s: float
    measurement: MarkerMeasurement
    p_world_m: np.ndarray
    """(3,), NaN when refused."""
    cov_world_m2: np.ndarray
    """(3, 3), NaN when refused."""
    image_error_rad: float
    """theta_image (NaN when refused)."""


def in_world(m: MarkerMeasurement, camera_pose_world: tuple[np.ndarray, np.ndarray]
             ) -> WorldMarkerMeasurement:
    """The measurement in the world (module docstring); camera_pose_world = (x_c, R_c)."""
    if not m.ok:
        return WorldMarkerMeasurement(m.t_capture_s, m, np.full(3, np.nan),
                                      np.full((3, 3), np.nan), math.nan)
    x_c, R_c = (np.asarray(a, dtype=float) for a in camera_pose_world)
    p = m.p_camera_m
    theta = math.atan2(math.hypot(float(p[0]), float(p[1])), float(p[2]))
    return WorldMarkerMeasurement(m.t_capture_s, m, x_c + R_c @ p, R_c @ m.cov_camera_m2 @ R_c.T,
                                  theta)
