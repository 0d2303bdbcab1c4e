"""Each robot's links as standard frame transforms (``foxglove.FrameTransforms``).

    T_world_link(q) = T_world_base . T_base_link(q)      (Pinocchio forward kinematics)

for every BODY frame of the robot's model, as the transform from ``world`` to
``<role>/<link>`` (``follower/link_3``): one tree for the cell, in which Foxglove's 3D panel
places both robots' URDFs with the frame prefix ``<role>/``. The rotation is the unit
quaternion (x, y, z, w) of R_world_link. The recorder computes them in its own process from the
recorded measured joints, at a lower rate than the cycle.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pinocchio as pin

__all__ = ["LinkTransforms", "time_fields"]


def time_fields(t_ns: int) -> dict[str, int]:
    """A Foxglove ``time`` (sec, nsec) from nanoseconds."""
    return {"sec": int(t_ns // 1_000_000_000), "nsec": int(t_ns % 1_000_000_000)}


class LinkTransforms:
    """Args: role: the frame prefix; model: the robot's Pinocchio model; T_world_base: its base
    pose in the cell (4x4)."""

    def __init__(self, role: str, model: pin.Model, T_world_base: np.ndarray) -> None:
        self.role = role
        self.model = model
        self._data = model.createData()
        self._frames = [(i, str(f.name)) for i, f in enumerate(model.frames)
                        if f.type == pin.FrameType.BODY]
        self._T_wb = pin.SE3(np.asarray(T_world_base, dtype=float))

    @property
    def links(self) -> tuple[str, ...]:
        return tuple(name for _, name in self._frames)

    def poses(self, q_rad: np.ndarray) -> dict[str, pin.SE3]:
        """Each link's world pose at q."""
        pin.framesForwardKinematics(self.model, self._data, np.asarray(q_rad, dtype=float))
        return {name: self._T_wb * self._data.oMf[i] for i, name in self._frames}

    def messages(self, q_rad: np.ndarray, t_ns: int) -> list[dict[str, Any]]:
        """The ``foxglove.FrameTransform`` of every link at q."""
        stamp = time_fields(t_ns)
        out = []
        for name, T in self.poses(q_rad).items():
            quat = pin.Quaternion(T.rotation)
            p = T.translation
            out.append({"timestamp": stamp, "parent_frame_id": "world",
                        "child_frame_id": f"{self.role}/{name}",
                        "translation": {"x": float(p[0]), "y": float(p[1]), "z": float(p[2])},
                        "rotation": {"x": float(quat.x), "y": float(quat.y),
                                     "z": float(quat.z), "w": float(quat.w)}})
        return out
