"""The follower's closed loop, compiled: the simulator's hot loop in one kernel call.

The leader's trajectory, the measurements and the estimator do not depend on the follower, so
the target arrays are known in advance and the loop is a pure function of them (the same
update as :func:`stereotrack.sim.follower.run_follower`):

    q_dot_k = controller(q_k, p_k, p_dot_k),
    q_{k+1} = clip(q_k + clip(q_dot_k, -v_max, v_max) T, q_min, q_max)

with the robot's own speed and range limits in the clips. The result carries the simulator's
four arrays (same names and order as FollowerRun) and the angle error of every cycle.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import NamedTuple

import numpy as np

from stereotrack.controller import PointingController
from stereotrack.errors import InvalidInputError
from stereotrack.fast.compile_cache import warm
from stereotrack.fast.controller import STATUSES, FastPointingController
from stereotrack.fast.cycle import control_cycle
from stereotrack.fast.jit import kernel
from stereotrack.fast.layout import (
    S_PERIOD,
    V0,
    VEC_ROBOT_LOWER,
    VEC_ROBOT_SPEED,
    VEC_ROBOT_UPPER,
)
from stereotrack.fast.workspace import OUT_ANGLE, OUT_ERROR, OUT_M, borrowed

__all__ = ["FastFollowerRun", "run_follower_fast"]


class FastFollowerRun(NamedTuple):
    q_rad: np.ndarray
    """(K+1, n) joint positions, q_0 .. q_K."""
    q_dot_rad_s: np.ndarray
    """(K, n) commanded joint speeds (after the robot's speed clip)."""
    error: np.ndarray
    """(K, m) task error Psi seen by the controller (0 where held)."""
    status: np.ndarray
    """(K,) int8 status codes (positions in ControlStatus, as the simulator's STATUS_CODES)."""
    angle_error_rad: np.ndarray
    """(K,) angle between view axis and line of sight to the given target at q_k (nan: none)."""


@kernel
def follower_kernel(params, work, P, P_dot, has_p_dot, k0, k1, Q, Qd, E, S, A):
    """Cycles k0 .. k1 - 1 of the loop; Q[k0] must hold q_k0."""
    n = Q.shape[1]
    T = params[S_PERIOD]
    P = borrowed(P)
    P_dot = borrowed(P_dot)
    Q = borrowed(Q)
    Qd = borrowed(Qd)
    for k in range(k0, k1):
        q = Q[k]
        q_dot = Qd[k]
        status = control_cycle(params, work, q, P[k], P_dot[k] if has_p_dot else P_dot[0], q_dot)
        for j in range(n):
            v_max = params[V0 + VEC_ROBOT_SPEED * n + j]
            v = min(max(q_dot[j], -v_max), v_max)
            q_dot[j] = v
            Q[k + 1, j] = min(max(q[j] + v * T, params[V0 + VEC_ROBOT_LOWER * n + j]),
                              params[V0 + VEC_ROBOT_UPPER * n + j])
        m = int(work[0, OUT_M])
        for i in range(E.shape[1]):
            E[k, i] = work[0, OUT_ERROR + i] if i < m else 0.0
        A[k] = work[0, OUT_ANGLE]
        S[k] = status


def _targets(name: str, a: np.ndarray | None, K: int | None) -> np.ndarray:
    arr = np.ascontiguousarray(a, dtype=np.float64)
    if arr.ndim != 2 or arr.shape[1] != 3 or (K is not None and arr.shape[0] != K):
        want = f"shape ({K if K is not None else 'K'}, 3)"
        raise InvalidInputError(name, want, f"shape {arr.shape}")
    return arr


def _reference_loop(
    controller: FastPointingController, run: FastFollowerRun, P: np.ndarray,
    P_dot: np.ndarray | None, progress: Callable[[int, int], None] | None,
) -> None:
    robot = controller.robot
    T = controller.period_s
    v_max = robot.speed_limit_rad_s
    K = P.shape[0]
    every = max(K // 20, 1)
    for k in range(K):
        step = controller.step_unchecked(run.q_rad[k], P[k], None if P_dot is None else P_dot[k])
        q_dot = np.clip(step.q_dot_rad_s, -v_max, v_max)
        run.q_rad[k + 1] = np.clip(run.q_rad[k] + q_dot * T, robot.lower_rad, robot.upper_rad)
        run.q_dot_rad_s[k] = q_dot
        run.error[k, :step.error.size] = step.error
        run.status[k] = STATUSES.index(step.status)
        run.angle_error_rad[k] = step.angle_error_rad
        if progress is not None and k % every == 0:
            progress(k, K)


def run_follower_fast(
    controller: FastPointingController | PointingController,
    q0_rad: np.ndarray,
    p_world_m: np.ndarray,
    p_dot_world_m_s: np.ndarray | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> FastFollowerRun:
    """Run the closed loop over the K target samples (arrays (K, 3); q0 validated).

    A PointingController is compiled first (FastPointingController.from_reference); one whose
    settings the compiled path does not cover runs the same loop over the reference.
    ``progress(k, K)`` is called about 20 times.
    """
    if not isinstance(controller, FastPointingController):
        controller = FastPointingController.from_reference(controller)
    robot = controller.robot
    q0 = robot.check_joints(q0_rad, "q0_rad")
    P = _targets("p_world_m", p_world_m, None)
    K = P.shape[0]
    P_dot = None if p_dot_world_m_s is None else _targets("p_dot_world_m_s", p_dot_world_m_s, K)
    n = robot.n_joints
    run = FastFollowerRun(np.empty((K + 1, n)), np.empty((K, n)),
                          np.zeros((K, controller.task.dim)), np.zeros(K, dtype=np.int8),
                          np.empty(K))
    run.q_rad[0] = q0
    if controller.params is None:
        _reference_loop(controller, run, P, P_dot, progress)
        return run
    has_p_dot = P_dot is not None
    P_dot_arg = P_dot if P_dot is not None else np.zeros((1, 3))
    args = (controller.params, controller.work, P, P_dot_arg, has_p_dot)
    warm(follower_kernel, (*args, 0, 0, *run), "fast follower loop")
    chunk = max(K // 20, 1) if progress is not None else max(K, 1)
    for k0 in range(0, K, chunk):
        if progress is not None:
            progress(k0, K)
        follower_kernel(*args, k0, min(k0 + chunk, K), *run)
    return run
