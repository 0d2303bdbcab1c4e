"""World poses of a robot's links, for drawing.

    T_world_link(q) = T_world_base . T_base_link(q)       (Pinocchio forward kinematics)

for every BODY frame of the model (``base_link``, ``link_1`` .. ``link_6``, ``flange``,
``tool0``). A :class:`LinkPoser` has its own Pinocchio data, so drawing never races with a
controller that uses the robot's.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
import pinocchio as pin

from stereotrack.robot import Robot

__all__ = ["LinkPose", "LinkPoser", "wxyz_from_matrix"]


class LinkPose(NamedTuple):
    R_world_link: np.ndarray
    """(3, 3) rotation."""
    p_world_m: np.ndarray
    """(3,) origin."""


def wxyz_from_matrix(R: np.ndarray) -> np.ndarray:
    """Unit quaternion (w, x, y, z) of a rotation matrix (w >= 0)."""
    q = pin.Quaternion(np.ascontiguousarray(R, dtype=float))
    wxyz = np.array([q.w, q.x, q.y, q.z])
    return -wxyz if wxyz[0] < 0 else wxyz


class LinkPoser:
    """Link poses of one robot (its base placement included)."""

    def __init__(self, robot: Robot, links: tuple[str, ...] | None = None) -> None:
        self.robot = robot
        self._data = robot.model.createData()
        frames = [(i, str(f.name)) for i, f in enumerate(robot.model.frames)
                  if f.type == pin.FrameType.BODY]
        if links is not None:
            wanted = set(links)
            frames = [(i, n) for i, n in frames if n in wanted]
        self._frames = tuple(frames)
        self.links = tuple(n for _, n in frames)
        self._R_wb = robot.T_world_base[:3, :3].copy()
        self._t_wb = robot.T_world_base[:3, 3].copy()

    def poses(self, q_rad: np.ndarray) -> dict[str, LinkPose]:
        """Each link's world pose at q (no validation)."""
        pin.framesForwardKinematics(self.robot.model, self._data, q_rad)
        out = {}
        for i, name in self._frames:
            oMf = self._data.oMf[i]
            out[name] = LinkPose(self._R_wb @ oMf.rotation, self._R_wb @ oMf.translation
                                 + self._t_wb)
        return out
