"""The leader robot following its end-effector reference r(t) (the operator's command).

Resolved-rate position control of the leader's end effector (its tool0 frame origin), on its
own kinematics and within its limits:

    q_dot = Jv^T (Jv Jv^T + lambda^2 I)^-1 (r_dot + K (r - p)) + (I - Jv+ Jv) F_centre

with a small constant damping lambda (the leader is a simulated operator's robot, it must never
blow up near a singularity), joint-range centring in the null space, the whole vector scaled to
the speed limits and the joints clipped to their range. The target the follower looks at is the
leader's actual end effector p(t) = FK(q(t)), with its actual velocity Jv q_dot.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from stereotrack.fast.leader_arm import LeaderArmLoop
from stereotrack.robot import Robot

__all__ = ["LeaderRun", "leader_loop", "track_reference"]

_DAMPING = 1e-2


class LeaderRun(NamedTuple):
    q_rad: np.ndarray
    """(K, n) leader joint positions."""
    p_world_m: np.ndarray
    """(K, 3) end-effector positions: the follower's target."""
    v_world_m_s: np.ndarray
    """(K, 3) end-effector velocities."""


def leader_loop(leader: Robot, q0_rad: np.ndarray, t_s: np.ndarray, r_world_m: np.ndarray,
                r_dot_world_m_s: np.ndarray, *, gain_per_s: float = 20.0,
                centring_gain_per_s: float = 0.2) -> LeaderArmLoop:
    """:func:`track_reference`'s compiled loop, to be run a block of rows at a time."""
    return LeaderArmLoop(leader, leader.check_joints(q0_rad, "leader q0_rad"), t_s, r_world_m,
                         r_dot_world_m_s, gain_per_s=gain_per_s,
                         centring_gain_per_s=centring_gain_per_s, damping=_DAMPING)


def track_reference(
    leader: Robot,
    q0_rad: np.ndarray,
    t_s: np.ndarray,
    r_world_m: np.ndarray,
    r_dot_world_m_s: np.ndarray,
    *,
    gain_per_s: float = 20.0,
    centring_gain_per_s: float = 0.2,
    compiled: bool = True,
) -> LeaderRun:
    """Simulate the leader tracking r(t) at the sample times t_s (uniform steps).

    ``compiled`` runs the same loop compiled (:mod:`stereotrack.fast.leader_arm`); the Python
    loop below is its reference.
    """
    q = leader.check_joints(q0_rad, "leader q0_rad").copy()
    if compiled:
        loop = leader_loop(leader, q, t_s, r_world_m, r_dot_world_m_s, gain_per_s=gain_per_s,
                           centring_gain_per_s=centring_gain_per_s)
        loop.run(0, t_s.size)
        return LeaderRun(loop.q_rad, loop.p_world_m, loop.v_world_m_s)
    K = t_s.size
    n = leader.n_joints
    # work in the leader's base frame (no base transform per step), map back at the end
    R_wb, t_wb = leader.T_world_base[:3, :3], leader.T_world_base[:3, 3]
    arm = leader.placed(np.eye(4))
    r_base = (r_world_m - t_wb) @ R_wb
    r_dot_base = r_dot_world_m_s @ R_wb
    mid = 0.5 * (leader.upper_rad + leader.lower_rad)
    inv_h2 = centring_gain_per_s / (0.5 * (leader.upper_rad - leader.lower_rad)) ** 2
    v_max = leader.speed_limit_rad_s
    lower, upper = leader.lower_rad, leader.upper_rad
    Q = np.empty((K, n))
    P = np.empty((K, 3))
    V = np.empty((K, 3))
    damping = np.eye(3) * _DAMPING**2
    eye_n = np.eye(n)
    dt = np.diff(t_s, append=t_s[-1])
    for k in range(K):
        x, _, J = arm.camera_state(q)
        Jv = J[:3]
        v_cmd = r_dot_base[k] + gain_per_s * (r_base[k] - x)
        Jp = Jv.T @ np.linalg.inv(Jv @ Jv.T + damping)
        q_dot = Jp @ v_cmd - (eye_n - Jp @ Jv) @ (inv_h2 * (q - mid))
        ratio = float(np.max(np.abs(q_dot) / v_max))
        if ratio > 1.0:
            q_dot /= ratio
        Q[k], P[k], V[k] = q, x, Jv @ q_dot
        q = np.clip(q + q_dot * dt[k], lower, upper)
    return LeaderRun(Q, P @ R_wb.T + t_wb, V @ R_wb.T)
