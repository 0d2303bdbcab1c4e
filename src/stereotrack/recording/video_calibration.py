"""The recorded eyes' calibration and frames, as Foxglove reads them
(``foxglove.CameraCalibration``, ``foxglove.FrameTransform``).

Frames: ``follower/camera`` is the robot's camera frame (:mod:`stereotrack.robot`: e3 the view
axis, the frame the controller points; a stereo rig's frame); each eye has an optical frame
``follower/camera/<eye>`` (x right in the picture, y down, z the view axis: OpenCV's and
Foxglove's), placed on the camera by ``T_camera_eye`` (p_camera = T_camera_eye p_eye, 4x4).
:func:`eyes_from_intrinsics` builds a rig from the cell file's ``[follower.camera.intrinsics]``
(:class:`~stereotrack.calibration.marker.CameraIntrinsics`): each eye turned by ``roll_deg``
about e3 (R_camera_eye = Rz(roll)), the camera frame midway between the eyes, the left eye at
-b/2 along its optical x, the right eye at +b/2; the intrinsics scaled to the video's size.

The calibration (ROS's ``CameraInfo`` convention, which Foxglove follows), for an eye of focal
lengths fx, fy and principal point cx, cy (pixels), distortion k1 k2 p1 p2 k3 (``plumb_bob``):

    K = [fx 0 cx; 0 fy cy; 0 0 1],   R = I,   P = [fx 0 cx Tx; 0 fy cy 0; 0 0 1 0]

with Tx = 0 for the left (or only) eye and Tx = -fx b for the right eye, b the baseline (m):
a point [X Y Z] of the left eye's frame projects to u = (fx X + Tx) / Z + cx in the right one.
The eyes are taken as rectified (parallel views, R = I); a rig whose eyes are not parallel
still gets its true pose from ``T_camera_eye`` in the transforms.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from stereotrack.errors import InvalidInputError
from stereotrack.recording.transforms import time_fields

__all__ = ["CAMERA_FRAME", "EyeCalibration", "calibration_message", "eye_frame", "eye_names",
           "eyes_from_intrinsics", "transform_message"]

CAMERA_FRAME = "follower/camera"


def eye_names(eyes: int) -> tuple[str, ...]:
    """``("mono",)`` for one eye, ``("left", "right")`` for two."""
    if eyes not in (1, 2):
        raise InvalidInputError("eyes", "1 (mono) or 2 (stereo)", f"{eyes}")
    return ("mono",) if eyes == 1 else ("left", "right")


def eye_frame(name: str) -> str:
    return f"{CAMERA_FRAME}/{name}"


@dataclass(frozen=True)
class EyeCalibration:
    """One eye (the fields of the rig's ``EyeModel``, so a rig's eyes can be given as they are)."""

    width_px: int
    height_px: int
    fx_px: float
    fy_px: float
    cx_px: float
    cy_px: float
    distortion: tuple[float, ...] = (0.0, 0.0, 0.0, 0.0, 0.0)
    """k1, k2, p1, p2, k3 (OpenCV's order, ``plumb_bob``)."""
    T_camera_eye: np.ndarray = field(default_factory=lambda: np.eye(4))
    """The eye's optical frame in the camera frame (module docstring)."""

    def __post_init__(self) -> None:
        if not (int(self.width_px) == self.width_px >= 16 and int(self.height_px)
                == self.height_px >= 16):
            raise InvalidInputError("eye size", "width and height >= 16 px",
                                    f"{self.width_px}x{self.height_px}")
        values = (self.fx_px, self.fy_px, self.cx_px, self.cy_px, *self.distortion)
        if not (all(math.isfinite(v) for v in values) and self.fx_px > 0 and self.fy_px > 0):
            raise InvalidInputError("eye intrinsics", "focal lengths > 0 and finite values",
                                    f"{values}")
        T = np.asarray(self.T_camera_eye, dtype=float)
        if T.shape != (4, 4) or not np.all(np.isfinite(T)) or not np.allclose(
                T[:3, :3] @ T[:3, :3].T, np.eye(3), atol=1e-6):
            raise InvalidInputError("T_camera_eye", "a finite 4x4 rigid transform", f"{T}")
        object.__setattr__(self, "T_camera_eye", T)

    @property
    def size_px(self) -> tuple[int, int]:
        return int(self.width_px), int(self.height_px)

    @classmethod
    def of(cls, eye: Any) -> EyeCalibration:
        """An eye from any object with these fields (the rig's ``EyeModel``)."""
        if isinstance(eye, EyeCalibration):
            return eye
        return cls(int(eye.width_px), int(eye.height_px), float(eye.fx_px), float(eye.fy_px),
                   float(eye.cx_px), float(eye.cy_px), tuple(float(v) for v in eye.distortion),
                   np.array(eye.T_camera_eye, dtype=float))


def _rz(deg: float) -> np.ndarray:
    c, s = math.cos(math.radians(deg)), math.sin(math.radians(deg))
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def eyes_from_intrinsics(intrinsics: Any, size_px: tuple[int, int], eyes: int = 2,
                         baseline_m: float = 0.065) -> tuple[EyeCalibration, ...]:
    """The eyes of a rig made of ``intrinsics`` (a ``CameraIntrinsics``) scaled to
    ``size_px`` (one eye's width, height), ``baseline_m`` apart (module docstring)."""
    if not (math.isfinite(baseline_m) and 0.0 <= baseline_m <= 2.0):
        raise InvalidInputError("baseline_m", "a baseline in [0, 2] m", f"{baseline_m}")
    w, h = (int(v) for v in size_px)
    sx, sy = w / intrinsics.width_px, h / intrinsics.height_px
    R = _rz(float(getattr(intrinsics, "roll_deg", 0.0)))
    out = []
    for k in range(eyes):
        T = np.eye(4)
        T[:3, :3] = R
        if eyes == 2:
            T[:3, 3] = R @ np.array([(-0.5 if k == 0 else 0.5) * baseline_m, 0.0, 0.0])
        out.append(EyeCalibration(w, h, intrinsics.fx_px * sx, intrinsics.fy_px * sy,
                                  (intrinsics.cx_px + 0.5) * sx - 0.5,
                                  (intrinsics.cy_px + 0.5) * sy - 0.5,
                                  tuple(intrinsics.distortion), T))
    return tuple(out)


def calibration_message(eyes: tuple[EyeCalibration, ...], k: int, t_ns: int) -> dict[str, Any]:
    """Eye ``k``'s ``foxglove.CameraCalibration`` (module docstring: Tx of the right eye)."""
    e = eyes[k]
    tx = 0.0
    if k == 1:
        b = float(np.linalg.norm(eyes[1].T_camera_eye[:3, 3] - eyes[0].T_camera_eye[:3, 3]))
        tx = -e.fx_px * b
    K = [e.fx_px, 0.0, e.cx_px, 0.0, e.fy_px, e.cy_px, 0.0, 0.0, 1.0]
    P = [e.fx_px, 0.0, e.cx_px, tx, 0.0, e.fy_px, e.cy_px, 0.0, 0.0, 0.0, 1.0, 0.0]
    return {"timestamp": time_fields(t_ns), "frame_id": eye_frame(eye_names(len(eyes))[k]),
            "width": e.size_px[0], "height": e.size_px[1], "distortion_model": "plumb_bob",
            "D": [float(v) for v in e.distortion], "K": K,
            "R": [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0], "P": P}


def transform_message(parent: str, child: str, T: np.ndarray, t_ns: int) -> dict[str, Any]:
    """One ``foxglove.FrameTransform``: the child frame's pose ``T`` (4x4) in the parent's."""
    import pinocchio as pin

    q = pin.Quaternion(np.ascontiguousarray(T[:3, :3]))
    p = T[:3, 3]
    return {"timestamp": time_fields(t_ns), "parent_frame_id": parent, "child_frame_id": child,
            "translation": {"x": float(p[0]), "y": float(p[1]), "z": float(p[2])},
            "rotation": {"x": float(q.x), "y": float(q.y), "z": float(q.z), "w": float(q.w)}}
