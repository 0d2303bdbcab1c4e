"""The follower's closed loop: one controller cycle per period, increments applied to the robot.

The target arrays are known in advance (the leader does not react to the follower), so the loop
is a pure function of them:

    q_{k+1} = clip(q_k + clip(q_dot_k, -v_max, v_max) T, q_min, q_max),
    q_dot_k = controller(q_k, p_k, p_dot_k)

(the clip is the robot's own speed and range limit; the controller already respects both, so
it only matters for a controller that does not).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import NamedTuple

import numpy as np

from stereotrack.controller import ControlStatus, PointingController

__all__ = ["STATUS_CODES", "FollowerRun", "run_follower"]

STATUS_CODES: dict[ControlStatus, int] = {s: i for i, s in enumerate(ControlStatus)}
"""Integer code of each ControlStatus in FollowerRun.status."""


class FollowerRun(NamedTuple):
    q_rad: np.ndarray
    """(K+1, n) joint positions, q_0 .. q_K."""
    q_dot_rad_s: np.ndarray
    """(K, n) commanded joint speeds."""
    error: np.ndarray
    """(K, m) task error Psi seen by the controller (0 where held)."""
    status: np.ndarray
    """(K,) STATUS_CODES of each cycle."""


def run_follower(
    controller: PointingController,
    q0_rad: np.ndarray,
    p_world_m: np.ndarray,
    p_dot_world_m_s: np.ndarray | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> FollowerRun:
    """Run the closed loop over the K target samples (validated q0; arrays of shape (K, 3))."""
    robot = controller.robot
    q = robot.check_joints(q0_rad, "q0_rad").copy()
    K = p_world_m.shape[0]
    n = robot.n_joints
    m = controller.task.dim
    T = controller.period_s
    v_max = robot.speed_limit_rad_s
    Q = np.empty((K + 1, n))
    Qd = np.empty((K, n))
    E = np.zeros((K, m))
    S = np.empty(K, dtype=np.int8)
    Q[0] = q
    every = max(K // 20, 1)
    for k in range(K):
        p_dot = None if p_dot_world_m_s is None else p_dot_world_m_s[k]
        step = controller.step_unchecked(q, p_world_m[k], p_dot)
        q_dot = np.clip(step.q_dot_rad_s, -v_max, v_max)
        q = np.clip(q + q_dot * T, robot.lower_rad, robot.upper_rad)
        Q[k + 1] = q
        Qd[k] = q_dot
        if step.error.size:
            E[k] = step.error
        S[k] = STATUS_CODES[step.status]
        if progress is not None and k % every == 0:
            progress(k, K)
    return FollowerRun(Q, Qd, E, S)
