"""The fiducial marker on the leader's tool and the follower camera's intrinsics (the cell
file's ``[leader.marker]`` and ``[follower.camera.intrinsics]``).

Marker frame (OpenCV's ArUco convention): origin at the marker's centre, x to the right of the
printed marker, y up, z out of its printed face. The corners, in the order the detector gives
them (top-left, top-right, bottom-right, bottom-left), are

    c_marker = (-s/2, s/2, 0), (s/2, s/2, 0), (s/2, -s/2, 0), (-s/2, -s/2, 0),

s = ``size_m`` the side of the black square (its outer border). The marker's pose in the
leader's tool0 frame is ``T_tool0_marker`` (xyz_m, rpy_deg as in the cell file).

Camera (OpenCV's model): the optical frame has x right in the image, y down, z the view axis;
a point [X, Y, Z] projects to x = X / Z, y = Y / Z, then, with r^2 = x^2 + y^2,

    x' = x (1 + k1 r^2 + k2 r^4 + k3 r^6) + 2 p1 x y + p2 (r^2 + 2 x^2)
    y' = y (1 + k1 r^2 + k2 r^4 + k3 r^6) + p1 (r^2 + 2 y^2) + 2 p2 x y
    u = fx x' + cx,   v = fy y' + cy

(pixel (row i, column j) centred at u = j, v = i). The optical frame is the robot's camera
frame (e3 the view axis, :mod:`stereotrack.robot`) turned by ``roll_deg`` about e3, as in the
viewer's pinhole (:mod:`stereotrack.view.pinhole`): R_camera_optical = Rz(roll).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from stereotrack.calibration.transforms import T_from_xyz_rpy
from stereotrack.errors import InvalidInputError

__all__ = ["ARUCO_DICTIONARIES", "CameraIntrinsics", "MarkerSpec"]

ARUCO_DICTIONARIES = ("DICT_4X4_50", "DICT_4X4_100", "DICT_5X5_50", "DICT_5X5_100",
                      "DICT_6X6_50", "DICT_6X6_250", "DICT_APRILTAG_36h11")
"""The dictionaries a cell file may name (OpenCV's predefined ones)."""


@dataclass(frozen=True)
class MarkerSpec:
    dictionary: str = "DICT_4X4_50"
    id: int = 7
    size_m: float = 0.2
    xyz_m: tuple[float, float, float] = (-0.05, 0.0, 0.05)
    """The marker's centre in the leader's tool0 frame (default: on a bracket beside the
    flange)."""
    rpy_deg: tuple[float, float, float] = (0.0, -90.0, 0.0)
    """Its orientation in tool0 (default: its face along tool0's -x, toward the follower at the
    paper lab's start poses)."""

    def __post_init__(self) -> None:
        if self.dictionary not in ARUCO_DICTIONARIES:
            raise InvalidInputError("marker dictionary", f"one of {', '.join(ARUCO_DICTIONARIES)}",
                                    repr(self.dictionary))
        if not (math.isfinite(self.size_m) and 0.01 <= self.size_m <= 2.0):
            raise InvalidInputError("marker size_m", "a side in [0.01, 2] m", f"{self.size_m}")
        if not 0 <= self.id < 1000:
            raise InvalidInputError("marker id", "an id 0..999", f"{self.id}")

    def T_tool0_marker(self) -> np.ndarray:
        return T_from_xyz_rpy(self.xyz_m, self.rpy_deg)

    def corners_marker_m(self) -> np.ndarray:
        """(4, 3) corners in the marker frame, in the detector's order (module docstring)."""
        h = 0.5 * self.size_m
        return np.array([[-h, h, 0.0], [h, h, 0.0], [h, -h, 0.0], [-h, -h, 0.0]])


@dataclass(frozen=True)
class CameraIntrinsics:
    width_px: int = 1920
    height_px: int = 1440
    fx_px: float = 2058.7
    fy_px: float = 2058.7
    cx_px: float = 959.5
    cy_px: float = 719.5
    distortion: tuple[float, float, float, float, float] = (0.0, 0.0, 0.0, 0.0, 0.0)
    """k1, k2, p1, p2, k3 (module docstring)."""
    roll_deg: float = -90.0
    """The sensor's turn about the view axis (the viewer's pinhole default)."""

    def __post_init__(self) -> None:
        for name in ("width_px", "height_px"):
            v = getattr(self, name)
            if not (isinstance(v, int | np.integer) and 8 <= v <= 8192):
                raise InvalidInputError(f"intrinsics {name}", "an integer in [8, 8192]", f"{v!r}")
        for name in ("fx_px", "fy_px"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                raise InvalidInputError(f"intrinsics {name}", "a focal length > 0 px", f"{v}")
        values = (self.cx_px, self.cy_px, self.roll_deg, *self.distortion)
        if len(self.distortion) != 5 or not all(math.isfinite(v) for v in values):
            raise InvalidInputError("intrinsics", "finite cx, cy, roll and 5 distortion "
                                    "coefficients", f"{values}")

    @classmethod
    def from_fov(cls, width_px: int, height_px: int, fov_deg: float, roll_deg: float = -90.0
                 ) -> CameraIntrinsics:
        """Square pixels, the centre in the middle, this horizontal field of view."""
        f = 0.5 * width_px / math.tan(math.radians(fov_deg) / 2)
        return cls(width_px, height_px, f, f, 0.5 * (width_px - 1), 0.5 * (height_px - 1),
                   roll_deg=roll_deg)

    def K(self) -> np.ndarray:
        return np.array([[self.fx_px, 0.0, self.cx_px], [0.0, self.fy_px, self.cy_px],
                         [0.0, 0.0, 1.0]])

    def dist(self) -> np.ndarray:
        return np.asarray(self.distortion, dtype=float)

    def T_camera_optical(self) -> np.ndarray:
        """The optical frame in the robot's camera frame: Rz(roll_deg)."""
        r = math.radians(self.roll_deg)
        T = np.eye(4)
        T[:2, :2] = [[math.cos(r), -math.sin(r)], [math.sin(r), math.cos(r)]]
        return T
