"""The cell's frames as a tf2 tree: which transforms are static, which move, and their values.

Frames: ``world``; each robot's links as ``<role>/<link>`` (``follower/base_link``,
``leader/link_3``: the URDF's link names under the role, as Foxglove's and RViz's robot panels
take them with the frame prefix ``<role>/``); the follower's camera ``follower/camera``; the
target ``stereotrack/target`` (:data:`TARGET_FRAME`, a translation in ``world``).

Each link hangs from its URDF parent link (the nearest BODY frame up the model's chain):

    T_parent_link(q) = oMf[parent](q)^-1 . oMf[link](q)      (Pinocchio forward kinematics)

constant, and so on ``/tf_static``, where the link rides on its parent's joint (a fixed joint:
``flange``, ``tool0``; and the camera on its link), else on ``/tf``. A robot's root link hangs
from ``world`` at ``T_world_base`` (static). Rotations are unit quaternions (x, y, z, w) of
the rotation matrices; translations in metres. A transform is a :class:`FrameTransform` (no
message type here: :mod:`stereotrack.ros2.cycle_messages` makes the messages).
"""

from __future__ import annotations

from typing import Any, NamedTuple

import numpy as np
import pinocchio as pin

__all__ = ["CAMERA", "TARGET_FRAME", "WORLD", "FrameTransform", "RobotFrames", "transform_of"]

WORLD = "world"
TARGET_FRAME = "stereotrack/target"
CAMERA = "camera"
"""The camera's frame under the follower's role: ``follower/camera``."""


class FrameTransform(NamedTuple):
    """The pose of ``child`` in ``parent``: its translation (m) and rotation (x, y, z, w)."""

    parent: str
    child: str
    xyz_m: tuple[float, float, float]
    quat_xyzw: tuple[float, float, float, float]


def transform_of(parent: str, child: str, T: pin.SE3) -> FrameTransform:
    q = pin.Quaternion(T.rotation)
    p = T.translation
    return FrameTransform(parent, child, (float(p[0]), float(p[1]), float(p[2])),
                          (float(q.x), float(q.y), float(q.z), float(q.w)))


class RobotFrames:
    """Args: role: the frame prefix (``follower``); model: the robot's Pinocchio model;
    T_world_base: its base pose in the cell (4x4); camera_frame: the model frame of the camera
    (None: no camera frame published)."""

    def __init__(self, role: str, model: pin.Model, T_world_base: Any,
                 camera_frame: str | None = None) -> None:
        self.role = role
        self.model = model
        self._data = model.createData()
        self._T_wb = pin.SE3(np.asarray(T_world_base, dtype=float))
        frames = model.frames
        bodies = [i for i, f in enumerate(frames) if f.type == pin.FrameType.BODY]
        self.root = bodies[0]
        self._moving: list[tuple[int, int]] = []
        """(parent body, link) of every link on its own joint."""
        self._fixed: list[tuple[int, int]] = []
        for i in bodies[1:]:
            parent = self._parent_body(i)
            same_joint = frames[i].parentJoint == frames[parent].parentJoint
            (self._fixed if same_joint else self._moving).append((parent, i))
        self._camera: tuple[int, int] | None = None
        if camera_frame is not None and model.existFrame(camera_frame):
            c = model.getFrameId(camera_frame)
            self._camera = (c if frames[c].type == pin.FrameType.BODY else self._parent_body(c), c)

    def _parent_body(self, i: int) -> int:
        frames = self.model.frames
        j = frames[i].parentFrame
        while frames[j].type != pin.FrameType.BODY and j != 0:
            j = frames[j].parentFrame
        return j

    def name(self, i: int) -> str:
        return f"{self.role}/{self.model.frames[i].name}"

    @property
    def links(self) -> tuple[str, ...]:
        """Every link's frame name (root first)."""
        return (self.name(self.root), *(self.name(i) for _, i in self._fixed + self._moving))

    def static_transforms(self) -> list[FrameTransform]:
        """``world`` to the root link, the fixed links and the camera (module docstring)."""
        oMf = self._kinematics(pin.neutral(self.model))
        out = [transform_of(WORLD, self.name(self.root), self._T_wb * oMf[self.root])]
        out += [transform_of(self.name(p), self.name(i), oMf[p].actInv(oMf[i]))
                for p, i in self._fixed]
        if self._camera is not None:
            p, c = self._camera
            out.append(transform_of(self.name(p), f"{self.role}/{CAMERA}",
                                    oMf[p].actInv(oMf[c])))
        return out

    def moving_transforms(self, q_rad: Any) -> list[FrameTransform]:
        """Each link on its own joint, in its parent link, at joints ``q_rad``."""
        oMf = self._kinematics(np.asarray(q_rad, dtype=float))
        return [transform_of(self.name(p), self.name(i), oMf[p].actInv(oMf[i]))
                for p, i in self._moving]

    def _kinematics(self, q: np.ndarray) -> Any:
        pin.framesForwardKinematics(self.model, self._data, q)
        return self._data.oMf
