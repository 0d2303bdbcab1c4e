"""Many independent closed-loop trials at once: the Monte Carlo of static-target convergence.

Trial i starts at ``q0_rad[i]`` and looks for ``steps`` cycles at the static target
``p_world_m[i]`` (no target velocity), with the follower update of
:mod:`stereotrack.fast.follower`. Trials run in parallel over numba's threads (``prange``; as
many as cores unless NUMBA_NUM_THREADS says otherwise), each with its own scratch array.

Results per trial: the final configuration q_steps, the angle error there (the angle between
view axis and line of sight at the final pose; nan without a line of sight), the status of the
last cycle, and optionally the angle error history at q_0 .. q_{steps-1}.
"""

from __future__ import annotations

import logging
import math
from typing import NamedTuple

import numba
import numpy as np

from stereotrack.controller import PointingController
from stereotrack.errors import InvalidInputError, JointLimitError
from stereotrack.fast.compile_cache import warm
from stereotrack.fast.controller import FastPointingController
from stereotrack.fast.cycle import control_cycle
from stereotrack.fast.follower import FastFollowerRun, run_follower_fast
from stereotrack.fast.jit import kernel, parallel_kernel
from stereotrack.fast.kinematics import camera_state_into
from stereotrack.fast.layout import (
    S_MIN_DISTANCE,
    S_PERIOD,
    V0,
    VEC_ROBOT_LOWER,
    VEC_ROBOT_SPEED,
    VEC_ROBOT_UPPER,
)
from stereotrack.fast.line_of_sight import distance_m
from stereotrack.fast.workspace import OUT_ANGLE, views, work_shape

__all__ = ["BatchResult", "run_batch"]

logger = logging.getLogger(__name__)


class BatchResult(NamedTuple):
    q_final_rad: np.ndarray
    """(N, n) configuration after the last cycle."""
    angle_error_rad: np.ndarray
    """(N,) angle error at the final configuration."""
    status: np.ndarray
    """(N,) int8 status code of each trial's last cycle."""
    angle_error_history_rad: np.ndarray | None
    """(N, steps) angle error at q_0 .. q_{steps-1}, when asked for."""


@kernel
def _angle_at(params, work, q, p):
    """Angle between view axis and line of sight at q (nan at the camera centre)."""
    (x, R, J, Rj, pj, aj, y, u, dy_dq, dy_dp, psi, Jt, TJ, r, F, lo, hi, sw, q_fixed,
     Jd, J0, Js, V, sig, tmp, tmp2) = views(work, q.shape[0])
    camera_state_into(params, q, x, R, J, Rj, pj, aj)
    d = distance_m(x, p)
    if not d >= params[S_MIN_DISTANCE]:
        return math.nan
    for k in range(3):
        y[k] = (R[0, k] * (p[0] - x[0]) + R[1, k] * (p[1] - x[1]) + R[2, k] * (p[2] - x[2])) / d
    return math.atan2(math.hypot(y[0], y[1]), y[2])


@parallel_kernel
def batch_kernel(params, Q0, P, steps, rows, cols, keep_history, Qf, A, S, H):
    """All trials; Qf, A, S, H (N, steps or 0) receive the results."""
    N, n = Q0.shape
    T = params[S_PERIOD]
    for t in numba.prange(N):
        work = np.zeros((rows, cols))
        q = Q0[t].copy()
        q_dot = np.empty(n)
        p = P[t].copy()
        p_dot = np.zeros(3)
        status = 0
        for k in range(steps):
            status = control_cycle(params, work, q, p, p_dot, q_dot)
            if keep_history:
                H[t, k] = work[0, OUT_ANGLE]
            for j in range(n):
                v_max = params[V0 + VEC_ROBOT_SPEED * n + j]
                v = min(max(q_dot[j], -v_max), v_max)
                q[j] = min(max(q[j] + v * T, params[V0 + VEC_ROBOT_LOWER * n + j]),
                           params[V0 + VEC_ROBOT_UPPER * n + j])
        for j in range(n):
            Qf[t, j] = q[j]
        S[t] = status
        A[t] = _angle_at(params, work, q, p)


def _check_starts(controller: FastPointingController, q0: np.ndarray) -> np.ndarray:
    robot = controller.robot
    n = robot.n_joints
    q = np.ascontiguousarray(q0, dtype=np.float64)
    if q.ndim != 2 or q.shape[1] != n:
        raise InvalidInputError("q0_rad", f"shape (N, {n})", f"shape {q.shape}")
    if not np.all(np.isfinite(q)):
        raise InvalidInputError("q0_rad", "finite joint values", "non-finite values")
    tol = 1e-9
    bad = np.argwhere((q < robot.lower_rad - tol) | (q > robot.upper_rad + tol))
    if bad.size:
        t, i = (int(v) for v in bad[0])
        raise JointLimitError(i, float(q[t, i]), float(robot.lower_rad[i]),
                              float(robot.upper_rad[i]))
    return q


def run_batch(
    controller: FastPointingController | PointingController,
    q0_rad: np.ndarray,
    p_world_m: np.ndarray,
    steps: int,
    *,
    history: bool = False,
) -> BatchResult:
    """Run N independent trials (q0_rad (N, n), p_world_m (N, 3)) for ``steps`` cycles each.

    A controller the compiled path does not cover runs the trials one by one on the reference.
    """
    if not isinstance(controller, FastPointingController):
        controller = FastPointingController.from_reference(controller)
    if not (isinstance(steps, int | np.integer) and steps >= 1):
        raise InvalidInputError("steps", "an integer >= 1", f"{steps!r}")
    steps = int(steps)
    Q0 = _check_starts(controller, q0_rad)
    N, n = Q0.shape
    P = np.ascontiguousarray(p_world_m, dtype=np.float64)
    if P.shape != (N, 3):
        raise InvalidInputError("p_world_m", f"shape ({N}, 3)", f"shape {P.shape}")
    Qf = np.empty((N, n))
    A = np.empty(N)
    S = np.empty(N, dtype=np.int8)
    H = np.empty((N, steps if history else 0))
    if controller.params is None:
        _say_once(controller.fallback_reason)
        for t in range(N):
            run: FastFollowerRun = run_follower_fast(controller, Q0[t], np.tile(P[t], (steps, 1)))
            Qf[t] = run.q_rad[-1]
            S[t] = run.status[-1]
            step = controller.step_unchecked(Qf[t], P[t], None)
            A[t] = step.angle_error_rad
            if history:
                H[t] = run.angle_error_rad
        return BatchResult(Qf, A, S, H if history else None)
    rows, cols = work_shape(n)
    args = (controller.params, Q0, P, steps, rows, cols, history, Qf, A, S, H)
    warm(batch_kernel, (controller.params, Q0[:0], P[:0], 1, rows, cols, False, Qf[:0], A[:0],
                        S[:0], H[:0]), "fast batch kernel")
    batch_kernel(*args)
    return BatchResult(Qf, A, S, H if history else None)


_SAID: set[str] = set()


def _say_once(reason: str | None) -> None:
    """Warn, once per process and reason, that the trials run on the reference path."""
    key = reason or "unknown"
    if key not in _SAID:
        _SAID.add(key)
        logger.warning("the compiled path cannot take this controller (%s): the trials run on "
                       "the reference path", key)
