"""The follower camera's pinhole model: field of view, resolution, projection.

Frames. The robot's camera frame has axes e1, e2, e3 (columns of ``R_world_camera``), e3 the
view axis (:mod:`stereotrack.robot`). The image sensor may be mounted rolled about e3 by
``roll_deg``; its axes are

    i_x = cos(r) e1 + sin(r) e2,   i_y = -sin(r) e1 + cos(r) e2,   i_z = e3,

i_x pointing right in the image and i_y down (so i_x x i_y = e3). Roll does not change where the
camera looks, only how the picture is turned; the default -90 degrees makes the KR 16-2's tool0
image upright with the wrist at zero (e1 points down there, e2 left).

Projection of a world point p (pixel units, pixel (row i, column j) centred at u = j, v = i):

    [X, Y, Z] = R_world_image^T (p - x_camera),   u = f X / Z + c_u,   v = f Y / Z + c_v,
    f = (W / 2) / tan(fov / 2),   c_u = (W - 1) / 2,   c_v = (H - 1) / 2

with ``fov`` the horizontal field of view and square pixels. A point on the view axis
projects to the image centre (c_u, c_v). Points with Z <= 0 (behind the camera) have no
projection: ``project`` returns NaN for them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from stereotrack.errors import InvalidInputError

__all__ = ["PinholeCamera"]


@dataclass(frozen=True)
class PinholeCamera:
    width_px: int = 640
    height_px: int = 480
    fov_deg: float = 60.0
    """Horizontal field of view."""
    roll_deg: float = -90.0
    """The sensor's rotation about the view axis (see module docstring)."""
    near_m: float = 0.05
    """Nothing nearer than this is drawn."""

    def __post_init__(self) -> None:
        for name in ("width_px", "height_px"):
            v = getattr(self, name)
            if not (isinstance(v, int | np.integer) and 8 <= v <= 8192):
                raise InvalidInputError(name, "an integer in [8, 8192]", f"{v!r}")
        if not (math.isfinite(self.fov_deg) and 1.0 <= self.fov_deg <= 170.0):
            raise InvalidInputError("fov_deg", "a field of view in [1, 170] degrees",
                                    f"{self.fov_deg}")
        if not math.isfinite(self.roll_deg):
            raise InvalidInputError("roll_deg", "a finite angle", f"{self.roll_deg}")
        if not (math.isfinite(self.near_m) and self.near_m > 0):
            raise InvalidInputError("near_m", "a distance > 0", f"{self.near_m}")

    @property
    def focal_px(self) -> float:
        return 0.5 * self.width_px / math.tan(math.radians(self.fov_deg) / 2)

    @property
    def centre_px(self) -> tuple[float, float]:
        """(c_u, c_v): where the view axis meets the image."""
        return 0.5 * (self.width_px - 1), 0.5 * (self.height_px - 1)

    @property
    def vertical_fov_deg(self) -> float:
        return math.degrees(2 * math.atan(0.5 * self.height_px / self.focal_px))

    @property
    def aspect(self) -> float:
        return self.width_px / self.height_px

    def R_camera_image(self) -> np.ndarray:
        """The sensor axes i_x, i_y, i_z in camera coordinates (columns)."""
        r = math.radians(self.roll_deg)
        c, s = math.cos(r), math.sin(r)
        return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])

    def R_world_image(self, R_world_camera: np.ndarray) -> np.ndarray:
        return np.asarray(R_world_camera, dtype=float) @ self.R_camera_image()

    def to_image_frame(self, R_world_camera: np.ndarray, x_world_m: np.ndarray,
                       p_world_m: np.ndarray) -> np.ndarray:
        """[X, Y, Z] of points (..., 3) in the sensor frame."""
        R = self.R_world_image(R_world_camera)
        return (np.asarray(p_world_m, dtype=float) - np.asarray(x_world_m, dtype=float)) @ R

    def project(self, R_world_camera: np.ndarray, x_world_m: np.ndarray,
                p_world_m: np.ndarray) -> np.ndarray:
        """Pixel coordinates (..., 2) = (u, v) of world points (NaN behind the camera)."""
        P = self.to_image_frame(R_world_camera, x_world_m, p_world_m)
        Z = P[..., 2]
        with np.errstate(divide="ignore", invalid="ignore"):
            safe = np.where(Z > 0, Z, np.nan)
            f = self.focal_px
            cu, cv = self.centre_px
            return np.stack([f * P[..., 0] / safe + cu, f * P[..., 1] / safe + cv], axis=-1)
