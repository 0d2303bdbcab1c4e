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

__all__ = ["STATUS_CODES", "FollowerRun", "TargetAt", "run_follower", "run_follower_online"]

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


TargetAt = Callable[[int, np.ndarray], tuple[np.ndarray | None, np.ndarray | None]]
"""(k, q_k) -> the target (p_k, p_dot_k or None) the controller is given at cycle k, p_k None
while there is none yet (the follower stays at rest)."""


def run_follower(
    controller: PointingController,
    q0_rad: np.ndarray,
    p_world_m: np.ndarray,
    p_dot_world_m_s: np.ndarray | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> FollowerRun:
    """Run the closed loop over the K target samples (validated q0; arrays of shape (K, 3))."""
    def target(k: int, q: np.ndarray) -> tuple[np.ndarray, np.ndarray | None]:
        return p_world_m[k], None if p_dot_world_m_s is None else p_dot_world_m_s[k]

    return run_follower_online(controller, q0_rad, p_world_m.shape[0], target, progress)


def run_follower_online(
    controller: PointingController,
    q0_rad: np.ndarray,
    n_cycles: int,
    target: TargetAt,
    progress: Callable[[int, int], None] | None = None,
) -> FollowerRun:
    """The closed loop of :func:`run_follower` with the target asked for at each cycle, from
    the joints reached so far (a target that depends on the follower: what its camera sees)."""
    robot = controller.robot
    q = robot.check_joints(q0_rad, "q0_rad").copy()
    K = n_cycles
    n = robot.n_joints
    m = controller.task.dim
    T = controller.period_s
    v_max = robot.speed_limit_rad_s
    Q = np.empty((K + 1, n))
    Qd = np.zeros((K, n))
    E = np.zeros((K, m))
    S = np.full(K, STATUS_CODES[ControlStatus.OK], dtype=np.int8)
    Q[0] = q
    every = max(K // 20, 1)
    for k in range(K):
        p, p_dot = target(k, q)
        if p is not None:
            step = controller.step_unchecked(q, p, p_dot)
            q_dot = np.clip(step.q_dot_rad_s, -v_max, v_max)
            q = np.clip(q + q_dot * T, robot.lower_rad, robot.upper_rad)
            Qd[k] = q_dot
            if step.error.size:
                E[k] = step.error
            S[k] = STATUS_CODES[step.status]
        Q[k + 1] = q
        if progress is not None and k % every == 0:
            progress(k, K)
    return FollowerRun(Q, Qd, E, S)
