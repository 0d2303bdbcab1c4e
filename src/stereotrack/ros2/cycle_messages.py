"""A robot's cycle rows (:mod:`stereotrack.recording.cycle_record`) as ROS 2 messages.

* :meth:`CycleMessages.joint_state`: ``sensor_msgs/JointState`` with the controller's joint names
  (the URDF's, ``joint_a1`` ..), the measured position (rad) and the commanded velocity
  (rad/s), the step between two consecutive commands over the time between them:

      qdot_command = (q_command[k] - q_command[k-1]) / (t[k] - t[k-1])

  empty where not known (the first row, a monitored leader, which is not commanded);
* :meth:`CycleMessages.target` and :meth:`CycleMessages.pointing_error`: the follower's
  estimated (or measured) target as ``geometry_msgs/PointStamped`` in ``world``
  (``p_world = T_world_base p_base``: rows carry it in the follower's base frame) and the
  pointing error as ``std_msgs/Float64`` in degrees (None: the row has none);
* :func:`tf_message`: :class:`~stereotrack.ros2.tf_tree.FrameTransform` values as a
  ``tf2_msgs/TFMessage``.

Stamps are the wall clock: ``clock_offset_ns + t_s * 1e9`` (``t_s`` the run clock of the row).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from stereotrack.recording.cycle_record import CycleLayout
from stereotrack.ros2.messages import (
    Float64,
    Header,
    JointState,
    Point,
    PointStamped,
    Quaternion,
    TFMessage,
    Transform,
    TransformStamped,
    Vector3,
    stamp_of,
)
from stereotrack.ros2.tf_tree import WORLD, FrameTransform

__all__ = ["CycleMessages", "tf_message"]


class CycleMessages:
    """Args: layout: the rows' layout; joint_names; clock_offset_ns: wall clock minus run
    clock; T_world_base: the follower's base pose (the rows' target frame)."""

    def __init__(self, layout: CycleLayout, joint_names: Sequence[str], clock_offset_ns: int,
                 T_world_base: Any = None) -> None:
        self.layout = layout
        self.joint_names = list(joint_names)
        self.clock_offset_ns = int(clock_offset_ns)
        T = np.eye(4) if T_world_base is None else np.asarray(T_world_base, dtype=float)
        self._R, self._t = T[:3, :3].copy(), T[:3, 3].copy()
        self._prev: tuple[float, list[float]] | None = None

    def t_ns(self, t_s: float) -> int:
        return self.clock_offset_ns + int(t_s * 1e9)

    def joint_state(self, row: Sequence[float]) -> JointState | None:
        """The row's joint state (None: no measured position)."""
        L = self.layout
        q = list(row[L.Q_MEASURED])
        if not all(math.isfinite(v) for v in q):
            return None
        t = float(row[L.T_S])
        cmd = list(row[L.Q_COMMAND])
        velocity: list[float] = []
        if all(math.isfinite(v) for v in cmd):
            prev = self._prev
            if prev is not None and t > prev[0]:
                dt = t - prev[0]
                velocity = [(a - b) / dt for a, b in zip(cmd, prev[1], strict=True)]
            self._prev = (t, cmd)
        return JointState(Header(stamp_of(self.t_ns(t)), ""), self.joint_names, q, velocity, [])

    def target_world_m(self, row: Sequence[float], measured: bool = False) -> np.ndarray | None:
        L = self.layout
        p = np.asarray(row[L.P_MEASURED if measured else L.P_ESTIMATED], dtype=float)
        if not np.all(np.isfinite(p)):
            return None
        return self._R @ p + self._t

    def target(self, row: Sequence[float], measured: bool = False) -> PointStamped | None:
        """The estimated target (the controller's), or the measured one."""
        p = self.target_world_m(row, measured)
        if p is None:
            return None
        return PointStamped(Header(stamp_of(self.t_ns(float(row[self.layout.T_S]))), WORLD),
                            Point(float(p[0]), float(p[1]), float(p[2])))

    def pointing_error(self, row: Sequence[float]) -> Float64 | None:
        e = float(row[self.layout.ERROR])
        return Float64(math.degrees(e)) if math.isfinite(e) else None


def tf_message(transforms: Sequence[FrameTransform], t_ns: int) -> TFMessage:
    stamp = stamp_of(t_ns)
    return TFMessage([TransformStamped(Header(stamp, f.parent), f.child, Transform(
        Vector3(*f.xyz_m), Quaternion(*f.quat_xyzw))) for f in transforms])
