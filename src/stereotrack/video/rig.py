"""The follower's camera rig: one eye (mono) or two (a stereo pair), each OpenCV's pinhole model
with distortion, placed in the camera frame the controller points.

Frames. The rig's frame is the robot's camera frame (:mod:`stereotrack.robot`,
``[follower.camera]`` of the cell file): axes e1, e2, e3, e3 the line of sight (the view axis
the controller points at the target), origin the rig's centre. Each eye's frame is its
OpenCV optical frame: x to the right of the image, y down, z = e3 forward, turned about e3 by
the sensor's ``roll_deg`` (``[follower.camera.intrinsics]``, as :mod:`stereotrack.view.pinhole`
and :meth:`stereotrack.calibration.marker.CameraIntrinsics.T_camera_optical` have it):

    i_x = cos(r) e1 + sin(r) e2,   i_y = -sin(r) e1 + cos(r) e2,   i_z = e3.

The stereo baseline b lies along image x: the left eye's centre at -b/2 i_x, the right one's at
+b/2 i_x, view axes parallel (a rectified pair), so the rig's frame is midway between the eyes
and the controller points the pair's centre line. A mono rig has its one eye at the origin.
``T_camera_eye`` is the eye's pose in the rig frame (``T_world_eye = T_world_camera
T_camera_eye``).

Projection of a point p in the rig frame into one eye (OpenCV's model, pixel centres at
integers):

    [X, Y, Z] = T_camera_eye^-1 p,   x = X / Z,  y = Y / Z,  r^2 = x^2 + y^2,
    x' = x (1 + k1 r^2 + k2 r^4 + k3 r^6) + 2 p1 x y + p2 (r^2 + 2 x^2),
    y' = y (1 + k1 r^2 + k2 r^4 + k3 r^6) + p1 (r^2 + 2 y^2) + 2 p2 x y,
    u = fx x' + cx,   v = fy y' + cy.

Z <= 0 (at or behind the eye's centre): no projection, ``project`` returns None. Without
distortion and with equal focal lengths, a point at depth Z has the disparity u_left - u_right
= fx b / Z; a point on the view axis projects to the principal point of a mono rig.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from stereotrack.errors import InvalidInputError

__all__ = ["CameraRig", "EyeModel"]


def _R_camera_eye(roll_deg: float) -> np.ndarray:
    r = math.radians(roll_deg)
    c, s = math.cos(r), math.sin(r)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


@dataclass(frozen=True, eq=False)
class EyeModel:
    """One eye: OpenCV's pinhole model and its pose in the rig frame (module docstring)."""

    width_px: int
    height_px: int
    fx_px: float
    fy_px: float
    cx_px: float
    cy_px: float
    distortion: tuple[float, ...]
    """k1 k2 p1 p2 k3."""
    T_camera_eye: np.ndarray = field(repr=False)
    """4 x 4 pose of the eye's optical frame in the camera (rig) frame (read-only)."""

    def __post_init__(self) -> None:
        for name in ("width_px", "height_px"):
            v = getattr(self, name)
            if not (isinstance(v, int | np.integer) and 8 <= v <= 8192):
                raise InvalidInputError(f"eye {name}", "an integer in [8, 8192]", f"{v!r}")
        for name in ("fx_px", "fy_px"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                raise InvalidInputError(f"eye {name}", "a focal length > 0 px", f"{v}")
        d = tuple(float(k) for k in self.distortion)
        if len(d) != 5 or not all(math.isfinite(v) for v in (*d, self.cx_px, self.cy_px)):
            raise InvalidInputError("eye", "finite cx, cy and 5 distortion coefficients",
                                    f"{(self.cx_px, self.cy_px, *d)}")
        T = np.array(self.T_camera_eye, dtype=float)
        if T.shape != (4, 4) or not np.all(np.isfinite(T)) or not np.allclose(
                T[:3, :3] @ T[:3, :3].T, np.eye(3), atol=1e-9) or not np.allclose(
                T[3], (0, 0, 0, 1)):
            raise InvalidInputError("T_camera_eye", "a 4 x 4 rigid transform",
                                    f"{np.array2string(T, precision=3)}")
        T.setflags(write=False)
        object.__setattr__(self, "distortion", d)
        object.__setattr__(self, "T_camera_eye", T)

    @classmethod
    def from_intrinsics(cls, intrinsics: Any, offset_x_m: float = 0.0) -> EyeModel:
        """An eye of the cell file's intrinsics (:class:`~stereotrack.calibration.marker.
        CameraIntrinsics`), its centre ``offset_x_m`` along image x from the rig's."""
        R = _R_camera_eye(intrinsics.roll_deg)
        T = np.eye(4)
        T[:3, :3] = R
        T[:3, 3] = offset_x_m * R[:, 0]
        return cls(int(intrinsics.width_px), int(intrinsics.height_px), float(intrinsics.fx_px),
                   float(intrinsics.fy_px), float(intrinsics.cx_px), float(intrinsics.cy_px),
                   tuple(intrinsics.distortion), T)

    @property
    def size_px(self) -> tuple[int, int]:
        return self.width_px, self.height_px

    @property
    def roll_deg(self) -> float:
        """The sensor's turn about the view axis (from ``T_camera_eye``)."""
        return math.degrees(math.atan2(self.T_camera_eye[1, 0], self.T_camera_eye[0, 0]))

    @property
    def offset_x_m(self) -> float:
        """The eye's centre along image x from the rig's (-b/2 left, +b/2 right, 0 mono)."""
        return float(self.T_camera_eye[:3, 3] @ self.T_camera_eye[:3, 0])

    def scaled(self, size_px: tuple[int, int]) -> EyeModel:
        """The same eye delivering ``size_px`` (w, h): focal lengths and principal point scaled
        (pixel centres at integers: c' = (c + 0.5) s - 0.5), distortion unchanged."""
        w, h = (int(v) for v in size_px)
        sx, sy = w / self.width_px, h / self.height_px
        return replace(self, width_px=w, height_px=h, fx_px=self.fx_px * sx,
                       fy_px=self.fy_px * sy, cx_px=(self.cx_px + 0.5) * sx - 0.5,
                       cy_px=(self.cy_px + 0.5) * sy - 0.5)

    def project(self, p_camera_m: np.ndarray) -> tuple[float, float] | None:
        """The pixel (u, v) of a point in the rig frame; None at or behind the eye's centre."""
        p = np.asarray(p_camera_m, dtype=float).reshape(3)
        T = self.T_camera_eye
        X, Y, Z = T[:3, :3].T @ (p - T[:3, 3])
        if not Z > 0.0:
            return None
        x, y = X / Z, Y / Z
        k1, k2, p1, p2, k3 = self.distortion
        r2 = x * x + y * y
        radial = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3))
        xd = x * radial + 2.0 * p1 * x * y + p2 * (r2 + 2.0 * x * x)
        yd = y * radial + p1 * (r2 + 2.0 * y * y) + 2.0 * p2 * x * y
        return float(self.fx_px * xd + self.cx_px), float(self.fy_px * yd + self.cy_px)


@dataclass(frozen=True, eq=False)
class CameraRig:
    """The camera: ``eyes`` (left, right) or one, all of one size (module docstring)."""

    eyes: tuple[EyeModel, ...]
    """1 (mono) or 2 (left, right)."""
    fps: float
    baseline_m: float
    """The eyes' distance along image x; 0.0 for mono."""

    def __post_init__(self) -> None:
        if not 1 <= len(self.eyes) <= 2:
            raise InvalidInputError("eyes", "one eye (mono) or two (left, right)",
                                    f"{len(self.eyes)}")
        if any(e.size_px != self.eyes[0].size_px for e in self.eyes):
            raise InvalidInputError("eyes", "both eyes of one size",
                                    f"{[e.size_px for e in self.eyes]}")
        if not (math.isfinite(self.fps) and 0 < self.fps <= 240):
            raise InvalidInputError("fps", "a frame rate in (0, 240]", f"{self.fps}")
        b = self.baseline_m
        if not (math.isfinite(b) and (b == 0.0 if len(self.eyes) == 1 else b > 0.0)):
            raise InvalidInputError("baseline_m", "0 for one eye, > 0 m for two", f"{b}")

    @classmethod
    def from_cell(cls, cell: Any) -> CameraRig:
        """The cell file's camera (:class:`~stereotrack.cell.cell_file.CellFile`): its
        intrinsics the left (or only) eye, ``stereo`` the baseline and the right eye."""
        fps = float(cell.camera.fps)
        if cell.stereo is None:
            return cls((EyeModel.from_intrinsics(cell.intrinsics),), fps, 0.0)
        b = float(cell.stereo.baseline_m)
        return cls((EyeModel.from_intrinsics(cell.intrinsics, -0.5 * b),
                    EyeModel.from_intrinsics(cell.stereo.right, 0.5 * b)), fps, b)

    @property
    def size_px(self) -> tuple[int, int]:
        """One eye's (width, height)."""
        return self.eyes[0].size_px

    def scaled(self, size_px: tuple[int, int]) -> CameraRig:
        """The rig delivering ``size_px`` per eye (:meth:`EyeModel.scaled`)."""
        return replace(self, eyes=tuple(e.scaled(size_px) for e in self.eyes))
