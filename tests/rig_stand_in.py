"""A stand-in for :class:`stereotrack.video.rig.CameraRig` (its contract: ``eyes``, each with
``width_px``, ``height_px``, ``fx_px``, ``fy_px``, ``cx_px``, ``cy_px``, ``distortion``,
``T_camera_eye`` (4x4) and ``project(p_camera_m) -> (u, v) | None``; ``baseline_m``, ``fps``)
for the page's tests until the rig is on main: pinhole eyes without distortion, the sensor
rolled as the cell file's intrinsics say, the eyes ``baseline_m`` apart along the image's x
(the left eye at -baseline/2)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class StandInEye:
    width_px: int
    height_px: int
    fx_px: float
    fy_px: float
    cx_px: float
    cy_px: float
    T_camera_eye: np.ndarray
    distortion: tuple[float, ...] = (0.0,) * 5

    def project(self, p_camera_m):
        R, t = self.T_camera_eye[:3, :3], self.T_camera_eye[:3, 3]
        x, y, z = R.T @ (np.asarray(p_camera_m, dtype=float) - t)
        if z <= 0:
            return None
        return self.fx_px * x / z + self.cx_px, self.fy_px * y / z + self.cy_px


@dataclass(frozen=True)
class StandInRig:
    eyes: tuple[StandInEye, ...]
    baseline_m: float
    fps: float = 30.0


def stand_in_rig(width_px=640, height_px=480, fov_deg=60.0, roll_deg=-90.0, baseline_m=0.12,
                 n_eyes=2):
    f = 0.5 * width_px / math.tan(math.radians(fov_deg) / 2)
    r = math.radians(roll_deg)
    R = np.array([[math.cos(r), -math.sin(r), 0.0], [math.sin(r), math.cos(r), 0.0],
                  [0.0, 0.0, 1.0]])
    offsets = (-0.5 * baseline_m, 0.5 * baseline_m) if n_eyes == 2 else (0.0,)
    eyes = []
    for dx in offsets:
        T = np.eye(4)
        T[:3, :3], T[:3, 3] = R, dx * R[:, 0]
        eyes.append(StandInEye(width_px, height_px, f, f, 0.5 * (width_px - 1),
                               0.5 * (height_px - 1), T))
    return StandInRig(tuple(eyes), baseline_m if n_eyes == 2 else 0.0)
