"""The target point and the view centre in each eye's picture, for the station page's overlays.

The station has the cell's state (the follower's joints ``q_follower_rad``, the target
``p_target_world_m``) and the camera rig (:class:`~stereotrack.video.rig.CameraRig`: ``eyes``,
each with its intrinsics and its pose in the camera frame). With the follower's camera pose
(x_camera in the world, R_world_camera: e3 the view axis, :mod:`stereotrack.robot`)

    p_camera_m = R_world_camera^T (p_target_world_m - x_camera)
    (u, v)     = eye.project(p_camera_m)        (the eye's pixels, its own T_camera_eye and
                                                 distortion applied by the eye)

and the eye's view centre is its principal point (cx_px, cy_px). Pixels are the eye's full
resolution (``width_px`` x ``height_px``); the page scales them to the picture it shows (a
stream sent smaller after the link's adaptation keeps the same field of view).

Degenerate cases: no target in the state, or a target behind the eye (``project`` gives None),
or a non-finite pixel: ``target_px`` is None (the page draws no mark). A target outside the
picture keeps its pixel (``inside`` False): the page marks it at the picture's edge.
"""

from __future__ import annotations

import math
import threading
from dataclasses import dataclass
from typing import Any

import numpy as np

from stereotrack.errors import InvalidInputError

__all__ = ["EyeOverlay", "TargetOverlay"]


@dataclass(frozen=True)
class EyeOverlay:
    """One eye's marks, in that eye's pixels."""

    width_px: int
    height_px: int
    centre_px: tuple[float, float]
    """(cx, cy): where the eye's view axis meets its picture (the crosshair)."""
    target_px: tuple[float, float] | None
    """(u, v) of the target point; None: no target, or behind the eye."""
    inside: bool
    """The target's pixel is inside the picture."""

    def to_dict(self) -> dict[str, Any]:
        return {"width_px": self.width_px, "height_px": self.height_px,
                "centre_px": list(self.centre_px),
                "target_px": None if self.target_px is None else list(self.target_px),
                "inside": self.inside}


class TargetOverlay:
    """Per-eye overlays from the cell's state (thread-safe: the page's HTTP threads share it).

    Args:
        follower: the follower robot (:meth:`~stereotrack.cell.cell_file.CellFile.
            follower_robot`): its camera pose from the joints.
        rig: the camera rig: ``eyes``, each with ``width_px``, ``height_px``, ``cx_px``,
            ``cy_px`` and ``project(p_camera_m) -> (u, v) | None``.
    """

    def __init__(self, follower: Any, rig: Any) -> None:
        eyes = tuple(getattr(rig, "eyes", ()))
        if not eyes:
            raise InvalidInputError("camera rig", "one eye or two", f"{len(eyes)} eyes")
        self.follower = follower
        self.eyes = eyes
        self._lock = threading.Lock()  # the robot's Pinocchio data is not shared safely

    def overlays(self, q_follower_rad: Any, p_target_world_m: Any | None
                 ) -> tuple[EyeOverlay, ...]:
        """Each eye's overlay at these joints and this target (module docstring)."""
        p_camera_m = None
        if p_target_world_m is not None:
            q = np.asarray(q_follower_rad, dtype=float)
            with self._lock:
                x_camera, R_world_camera = self.follower.camera_pose(q)
            p_camera_m = R_world_camera.T @ (np.asarray(p_target_world_m, dtype=float)
                                             - x_camera)
        return tuple(_eye(eye, p_camera_m) for eye in self.eyes)


def _eye(eye: Any, p_camera_m: np.ndarray | None) -> EyeOverlay:
    w, h = int(eye.width_px), int(eye.height_px)
    target = None if p_camera_m is None else eye.project(p_camera_m)
    if target is not None:
        u, v = float(target[0]), float(target[1])
        target = (round(u, 2), round(v, 2)) if math.isfinite(u) and math.isfinite(v) else None
    inside = target is not None and -0.5 <= target[0] < w - 0.5 and -0.5 <= target[1] < h - 0.5
    return EyeOverlay(w, h, (float(eye.cx_px), float(eye.cy_px)), target, inside)
