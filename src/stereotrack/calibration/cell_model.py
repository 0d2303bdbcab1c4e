"""The calibration's view of a cell file: the unknowns' nominal values and the robots built
from any value of them.

    X = T_fbase_lbase = T_world_fbase^-1 T_world_lbase          (the leader's base)
    Z = T_flange_optical = T_flange_camera T_camera_optical     (the camera on the flange)

"flange" is the link the cell file fixes the camera to (``[follower.camera] link``, or its
``frame``: a camera given as a frame of the model is calibrated as a transform from that frame);
T_camera_optical is the sensor's roll (:class:`~stereotrack.calibration.marker.CameraIntrinsics`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from stereotrack.calibration.transforms import inverse
from stereotrack.robot import Robot, load_robot

__all__ = ["CellModel"]


def _T(robot: Robot, q: np.ndarray) -> np.ndarray:
    x, R = robot.camera_pose(np.asarray(q, dtype=float))
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = R, x
    return T


@dataclass
class CellModel:
    cell: Any
    """The cell file (:class:`stereotrack.cell.cell_file.CellFile`)."""

    def __post_init__(self) -> None:
        c = self.cell
        self.flange = c.camera.link if c.camera.link is not None else c.camera.frame
        self.T_world_fbase = c.follower.T_world_base()
        self.T_camera_optical = c.intrinsics.T_camera_optical()
        T_flange_camera = c.camera.T_link_camera()
        self.X_nominal = inverse(self.T_world_fbase) @ c.leader.T_world_base()
        self.Z_nominal = (np.eye(4) if T_flange_camera is None else T_flange_camera) @ \
            self.T_camera_optical
        model_f = c._model_path(c.follower.model)
        model_l = c._model_path(c.leader.model)
        self._fk_follower = load_robot(model_f, camera_frame=self.flange)
        self._fk_leader = load_robot(model_l, camera_frame="tool0")

    def T_fbase_flange(self, q_follower_rad: np.ndarray) -> np.ndarray:
        return _T(self._fk_follower, q_follower_rad)

    def T_lbase_tool0(self, q_leader_rad: np.ndarray) -> np.ndarray:
        return _T(self._fk_leader, q_leader_rad)

    def T_flange_camera(self, Z: np.ndarray) -> np.ndarray:
        """The robot's camera frame on the flange from the optical frame's Z."""
        return Z @ inverse(self.T_camera_optical)

    def follower(self, Z: np.ndarray) -> Robot:
        """The follower with its camera at Z (its base as in the cell file)."""
        return Robot(
            self._fk_follower.model, None, camera_link=self.flange,
            T_link_camera=self.T_flange_camera(Z), T_world_base=self.T_world_fbase)

    def leader(self, X: np.ndarray) -> Robot:
        """The leader with its base at X (its camera frame tool0, the target's)."""
        return self._fk_leader.placed(self.T_world_fbase @ X)
