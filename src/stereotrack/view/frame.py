"""One instant of the cell as the viewer shows it, and how to make one from raw robot states.

A :class:`ViewFrame` is what every source hands the viewer (the live runner, the replay of a
simulated run, or a real-time loop such as the RSI demo): joint positions of both robots, the
true target, and the figures of merit of that instant:

    theta = angle(e3(q), p - x(q))                        (angle error, as in the paper's figures)
    rho_i = |q_dot_i| / v_max,i                           (joint speed as a share of its limit)
    s_leader = |p_dot|                                    (the leader's end-effector speed)
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from stereotrack.robot import Robot

__all__ = ["FrameBuilder", "ViewFrame", "angle_error_rad"]


class ViewFrame(NamedTuple):
    t_s: float
    q_follower_rad: np.ndarray
    """(n,) follower joints."""
    q_leader_rad: np.ndarray | None
    """(n,) leader joints, None when the target is a bare point."""
    p_target_world_m: np.ndarray
    """(3,) true target."""
    angle_error_rad: float
    """theta (nan without a line of sight)."""
    joint_speed_ratio: np.ndarray
    """(n,) rho_i."""
    leader_speed_m_s: float
    status: str = "ok"
    p_seen_world_m: np.ndarray | None = None
    """(3,) the target as the controller knew it (delayed, noisy or estimated), if known."""


def angle_error_rad(x_world_m: np.ndarray, R_world_camera: np.ndarray,
                    p_world_m: np.ndarray) -> float:
    """theta = atan2(|e3 x z|, e3 . z), z = p - x; nan when p is at the camera."""
    z = np.asarray(p_world_m, dtype=float) - x_world_m
    if float(np.linalg.norm(z)) < 1e-9:
        return math.nan
    e3 = R_world_camera[:, 2]
    return math.atan2(float(np.linalg.norm(np.cross(e3, z))), float(e3 @ z))


class FrameBuilder:
    """Makes ViewFrames from raw states; speeds by finite differences when not given.

    Has its own copy of the follower's kinematics (safe beside a controller in another thread).
    """

    def __init__(self, follower: Robot) -> None:
        self._follower = follower.placed(follower.T_world_base)
        self._v_max = follower.speed_limit_rad_s.copy()
        self._last: tuple[float, np.ndarray, np.ndarray] | None = None

    def reset(self) -> None:
        self._last = None

    def frame(
        self,
        t_s: float,
        q_follower_rad: np.ndarray,
        p_target_world_m: np.ndarray,
        q_leader_rad: np.ndarray | None = None,
        *,
        q_dot_rad_s: np.ndarray | None = None,
        leader_velocity_world_m_s: np.ndarray | None = None,
        status: str = "ok",
        p_seen_world_m: np.ndarray | None = None,
    ) -> ViewFrame:
        q = np.array(q_follower_rad, dtype=float)
        p = np.array(p_target_world_m, dtype=float)
        last = self._last
        dt = (t_s - last[0]) if last is not None else 0.0
        if q_dot_rad_s is None:
            q_dot = (q - last[1]) / dt if last is not None and dt > 0 else np.zeros_like(q)
        else:
            q_dot = np.asarray(q_dot_rad_s, dtype=float)
        if leader_velocity_world_m_s is None:
            v = (p - last[2]) / dt if last is not None and dt > 0 else np.zeros(3)
        else:
            v = np.asarray(leader_velocity_world_m_s, dtype=float)
        self._last = (float(t_s), q, p)
        x, R = self._follower.camera_pose(q)
        return ViewFrame(
            float(t_s), q, None if q_leader_rad is None else np.array(q_leader_rad, dtype=float),
            p, angle_error_rad(x, R, p), np.abs(q_dot) / self._v_max, float(np.linalg.norm(v)),
            status, None if p_seen_world_m is None else np.array(p_seen_world_m, dtype=float))
