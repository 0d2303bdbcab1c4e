"""The simulator's per-cycle figures, compiled: angle errors over a run, the safe follower loop.

* :func:`angle_errors_fast`: theta_k = angle(e3(q_k), p_k - x(q_k)) = atan2(|e3 x z|, e3 . z),
  z = p_k - x(q_k), for every row (nan where |z| < 1e-9 m), as
  :func:`stereotrack.sim.simulator.angle_errors_rad` (the reference, a Python loop).
* :func:`run_follower_with_angles_fast`: the compiled follower loop
  (:func:`stereotrack.fast.follower.run_follower_fast`, the same cycle) that also takes the
  angle error theta_k against the true target from the camera pose the cycle computes anyway
  (the last sample's from one more forward kinematics).
* :func:`run_safe_follower_fast`: the follower's closed loop with a compiled
  :class:`~stereotrack.collision.SafePointingController` (the update of
  :func:`stereotrack.sim.follower.run_follower`), the leader's joints q_leader[k] each cycle
  and their speeds as the safe controller takes them from its ``leader_source`` (backward
  difference over the period, zero on the first cycle). It also returns the clearance at
  every cycle (the smallest pair distance at (q_k, q_leader_k), which the cycle computes anyway),
  the avoidance mode of each cycle and, given the true target, theta_k against it from the
  camera pose the cycle computes anyway (as the follower loop above).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import NamedTuple, Protocol

import numpy as np

from stereotrack.controller import PointingController
from stereotrack.errors import InvalidInputError
from stereotrack.fast.compile_cache import warm
from stereotrack.fast.controller import FastPointingController
from stereotrack.fast.cycle import control_cycle
from stereotrack.fast.follower import FastFollowerRun
from stereotrack.fast.jit import kernel
from stereotrack.fast.kinematics import camera_state_into
from stereotrack.fast.layout import (
    S_PERIOD,
    V0,
    VEC_ROBOT_LOWER,
    VEC_ROBOT_SPEED,
    VEC_ROBOT_UPPER,
    pack_params,
)
from stereotrack.fast.safe_cycle import W_MIN_D, W_MODE, safe_cycle
from stereotrack.fast.workspace import OUT_ERROR, OUT_M, borrowed, views, work_shape
from stereotrack.robot import Robot
from stereotrack.tasks import make_task

__all__ = ["RowStreams", "SafeFollowerRun", "angle_errors_fast", "run_follower_with_angles_fast",
           "run_safe_follower_fast", "warm_follower_loop"]


class SafeFollowerRun(NamedTuple):
    q_rad: np.ndarray
    """(K+1, n) joint positions."""
    q_dot_rad_s: np.ndarray
    """(K, n) commanded speeds (after the robot's speed clip)."""
    error: np.ndarray
    """(K, m) task error."""
    status: np.ndarray
    """(K,) int8 status codes (positions in ControlStatus)."""
    clearance_m: np.ndarray
    """(K,) smallest pair distance at (q_k, q_leader_k)."""
    mode: np.ndarray
    """(K,) int8 avoidance mode codes (stereotrack.fast.safe_cycle.MODE_*)."""
    angle_error_rad: np.ndarray
    """(K+1,) theta_k against the true target (empty without one)."""


class RowStreams(Protocol):
    """Inputs filled in while a loop runs, outputs taken as they come (:mod:`stereotrack.sim.
    pipeline`)."""

    block_rows: int

    def ready(self, k: int) -> None:
        """Return once the input rows before k are there."""

    def done(self, k: int, q_rad: np.ndarray) -> None:
        """The loop's joints q_rad[0 .. k] are final."""


def _run_blocks(K: int, progress: Callable[[int, int], None] | None,
                streams: RowStreams | None, q_rad: np.ndarray,
                block: Callable[[int, int], None]) -> None:
    """Run a loop's cycles 0 .. K-1 as ``block(k0, k1)``: in K // 20 with a progress report
    (one line every 5 %), in the streams' block size with streams (waiting for each block's
    input rows, handing on its joints, then waiting for the last row), else at once."""
    chunk = max(streams.block_rows if streams is not None
                else K // 20 if progress is not None else K, 1)
    last = -1
    for k0 in range(0, K, chunk):
        k1 = min(k0 + chunk, K)
        step = 20 * k0 // K
        if progress is not None and step > last:
            progress(k0, K)
        last = step
        if streams is not None:
            streams.ready(k1)
        block(k0, k1)
        if streams is not None:
            streams.done(k1, q_rad)
    if streams is not None:
        streams.ready(K + 1)


@kernel
def _angle_at(x, R, p):
    """theta of the camera (x, R) to p (module docstring); nan within 1e-9 m."""
    z0 = p[0] - x[0]
    z1 = p[1] - x[1]
    z2 = p[2] - x[2]
    d = math.sqrt(z0 * z0 + z1 * z1 + z2 * z2)
    e0, e1, e2 = R[0, 2], R[1, 2], R[2, 2]
    c = e0 * z0 + e1 * z1 + e2 * z2
    s0 = e1 * z2 - e2 * z1
    s1 = e2 * z0 - e0 * z2
    s2 = e0 * z1 - e1 * z0
    s = math.sqrt(s0 * s0 + s1 * s1 + s2 * s2)
    return math.atan2(s, c) if d >= 1e-9 else math.nan


@kernel
def _angle_errors_kernel(params, work, Q, P, out):
    n = Q.shape[1]
    work = borrowed(work)
    (x, R, J, Rj, pj, aj, y, u, dy_dq, dy_dp, psi, Jt, TJ, r, F, lo, hi, sw, q_fixed,
     Jd, J0, Js, V, sig, tmp, tmp2) = views(work, n)
    for k in range(Q.shape[0]):
        camera_state_into(params, Q[k], x, R, J, Rj, pj, aj)
        out[k] = _angle_at(x, R, P[k])


@kernel
def _follower_angles_kernel(params, work, P, P_dot, has_p_dot, P_true, k0, k1, Q, Qd, E, S, A):
    """follower_kernel's cycles k0 .. k1 - 1, A[k] = theta_k against P_true[k]."""
    n = Q.shape[1]
    T = params[S_PERIOD]
    w = borrowed(work)
    x = w[1, :3]
    R = w[2:5, :3]
    for k in range(k0, k1):
        q = Q[k]
        q_dot = Qd[k]
        status = control_cycle(params, work, q, P[k], P_dot[k] if has_p_dot else P_dot[0], q_dot)
        A[k] = _angle_at(x, R, P_true[k])
        for j in range(n):
            v_max = params[V0 + VEC_ROBOT_SPEED * n + j]
            v = min(max(q_dot[j], -v_max), v_max)
            q_dot[j] = v
            Q[k + 1, j] = min(max(q[j] + v * T, params[V0 + VEC_ROBOT_LOWER * n + j]),
                              params[V0 + VEC_ROBOT_UPPER * n + j])
        m = int(work[0, OUT_M])
        for i in range(E.shape[1]):
            E[k, i] = work[0, OUT_ERROR + i] if i < m else 0.0
        S[k] = status


def run_follower_with_angles_fast(
    controller: PointingController, q0_rad: np.ndarray, p_world_m: np.ndarray,
    p_dot_world_m_s: np.ndarray | None, p_true_world_m: np.ndarray,
    progress: Callable[[int, int], None] | None = None, streams: RowStreams | None = None,
) -> tuple[FastFollowerRun, np.ndarray] | None:
    """(the loop's run, theta (K+1,) against p_true (K+1, 3)); None where the controller's
    settings are not compiled (the caller runs the reference). ``streams``: the inputs are
    still being filled in (the loop waits for each block's rows) and the caller is told each
    block's joints."""
    fast = FastPointingController.from_reference(controller)
    if fast.params is None:
        return None
    robot = controller.robot
    q0 = robot.check_joints(q0_rad, "q0_rad")
    P = np.ascontiguousarray(p_world_m, dtype=np.float64)
    K, n = P.shape[0], robot.n_joints
    has_p_dot = p_dot_world_m_s is not None
    P_dot = (np.ascontiguousarray(p_dot_world_m_s, dtype=np.float64) if has_p_dot
             else np.zeros((1, 3)))
    P_true = np.ascontiguousarray(p_true_world_m, dtype=np.float64)
    run = FastFollowerRun(np.empty((K + 1, n)), np.empty((K, n)),
                          np.zeros((K, controller.task.dim)), np.zeros(K, dtype=np.int8),
                          np.empty(K))
    run.q_rad[0] = q0
    theta = np.empty(K + 1)
    args = (fast.params, fast.work, P, P_dot, has_p_dot, P_true)
    warm(_follower_angles_kernel, (*args, 0, 0, *run[:4], theta), "compiled follower loop")
    _run_blocks(K, progress, streams, run.q_rad,
                lambda k0, k1: _follower_angles_kernel(*args, k0, k1, *run[:4], theta))
    work = np.zeros(work_shape(n))
    _angle_errors_kernel(fast.params, work, run.q_rad[K:], P_true[K:], theta[K:])
    run.angle_error_rad[:] = np.nan  # against the controller's target: not computed here
    return run, theta


def angle_errors_fast(robot: Robot, q_rad: np.ndarray, p_world_m: np.ndarray) -> np.ndarray:
    """theta_k for each row (module docstring); q_rad (K, n), p_world_m (K, 3)."""
    params = pack_params(PointingController(robot, make_task("stereographic")))
    Q = np.ascontiguousarray(q_rad, dtype=np.float64)
    P = np.ascontiguousarray(p_world_m, dtype=np.float64)
    work = np.zeros(work_shape(robot.n_joints))
    out = np.empty(Q.shape[0])
    warm(_angle_errors_kernel, (params, work, Q[:0], P[:0], out[:0]), "compiled angle errors")
    _angle_errors_kernel(params, work, Q, P, out)
    return out


@kernel
def _safe_follower_kernel(params, work, C, pairs, W, P, P_dot, has_p_dot, Ql, P_true, k0, k1, Q,
                          Qd, E, S, D, M, A, q_dot_leader):
    """The cycles k0 .. k1 - 1; A[k] = theta_k against P_true[k] where P_true has rows."""
    n = Q.shape[1]
    nl = Ql.shape[1]
    T = params[S_PERIOD]
    w = borrowed(work)
    x = w[1, :3]
    R = w[2:5, :3]
    angles = P_true.shape[0] > 0
    for k in range(k0, k1):
        if nl > 0:
            for j in range(nl):
                q_dot_leader[j] = 0.0 if k == 0 else (Ql[k, j] - Ql[k - 1, j]) / T
        q = Q[k]
        q_dot = Qd[k]
        status = safe_cycle(params, work, C, pairs, W, q, P[k],
                            P_dot[k] if has_p_dot else P_dot[0],
                            Ql[k] if nl > 0 else q_dot_leader, q_dot_leader, q_dot)
        if angles:  # the cycle's camera pose at q_k (both modes compute it first)
            A[k] = _angle_at(x, R, P_true[k])
        for j in range(n):
            v_max = params[V0 + VEC_ROBOT_SPEED * n + j]
            v = min(max(q_dot[j], -v_max), v_max)
            q_dot[j] = v
            Q[k + 1, j] = min(max(q[j] + v * T, params[V0 + VEC_ROBOT_LOWER * n + j]),
                              params[V0 + VEC_ROBOT_UPPER * n + j])
        m = int(work[0, OUT_M])
        for i in range(E.shape[1]):
            E[k, i] = work[0, OUT_ERROR + i] if i < m else 0.0
        S[k] = status
        D[k] = W[0, W_MIN_D]
        M[k] = int(W[0, W_MODE])


def run_safe_follower_fast(
    safe,  # noqa: ANN001 (a SafePointingController with a compiled cycle)
    q0_rad: np.ndarray,
    p_world_m: np.ndarray,
    p_dot_world_m_s: np.ndarray | None,
    q_leader_rad: np.ndarray | None,
    progress: Callable[[int, int], None] | None = None,
    p_true_world_m: np.ndarray | None = None,
    streams: RowStreams | None = None,
) -> SafeFollowerRun:
    """The loop of the module docstring over K target samples (arrays (K, 3), q_leader (K, nl)
    or None: the collision model's rest pose, at rest; p_true (K+1, 3) or None: no angles)."""
    fast = safe._compile()
    if fast is None:
        raise InvalidInputError("safe controller", "one with a compiled cycle",
                                "settings the compiled path does not cover")
    pointing: FastPointingController = fast.pointing
    robot = safe.robot
    q0 = robot.check_joints(q0_rad, "q0_rad")
    P = np.ascontiguousarray(p_world_m, dtype=np.float64)
    K = P.shape[0]
    n = robot.n_joints
    nl = safe.collision.n_leader
    if q_leader_rad is None:
        Ql = np.tile(safe.collision.q_leader_rest_rad, (K, 1)).reshape(K, nl)
    else:
        Ql = np.ascontiguousarray(q_leader_rad[:K], dtype=np.float64).reshape(K, nl)
    has_p_dot = p_dot_world_m_s is not None
    P_dot = (np.ascontiguousarray(p_dot_world_m_s, dtype=np.float64) if has_p_dot
             else np.zeros((1, 3)))
    P_true = (np.zeros((0, 3)) if p_true_world_m is None
              else np.ascontiguousarray(p_true_world_m, dtype=np.float64))
    if P_true.shape[0] not in (0, K + 1):
        raise InvalidInputError("p_true_world_m", f"({K + 1}, 3)", f"{P_true.shape}")
    run = SafeFollowerRun(np.empty((K + 1, n)), np.empty((K, n)),
                          np.zeros((K, safe.task.dim)), np.zeros(K, dtype=np.int8),
                          np.empty(K), np.zeros(K, dtype=np.int8), np.empty(P_true.shape[0]))
    run.q_rad[0] = q0
    q_dot_leader = np.zeros(max(nl, 1))
    args = (pointing.params, pointing.work, fast.C, fast.pairs, fast.W, P, P_dot, has_p_dot, Ql,
            P_true)
    warm(_safe_follower_kernel, (*args, 0, 0, *run, q_dot_leader), "compiled safe follower loop")
    _run_blocks(K, progress, streams, run.q_rad,
                lambda k0, k1: _safe_follower_kernel(*args, k0, k1, *run, q_dot_leader))
    if P_true.shape[0]:  # the last sample's angle: one more forward kinematics
        work = np.zeros(work_shape(n))
        _angle_errors_kernel(pointing.params, work, run.q_rad[K:], P_true[K:],
                             run.angle_error_rad[K:])
    return run


def warm_follower_loop() -> None:
    """Compile (or load from the cache) the simulator's loop kernels now (this loop and the
    one that also computes the angle errors, this module's), on a one-cycle run of
    the KR 16-2: a caller that times a run calls this first, so its wall time is the run's and
    not the compiler's (the kernels' types do not depend on the robot)."""
    from stereotrack.fast.follower import follower_kernel, run_follower_fast

    if follower_kernel.signatures and _follower_angles_kernel.signatures:
        return
    from stereotrack.robot import load_robot
    from stereotrack.tasks import make_task

    robot = load_robot("kr16_2")
    q = 0.5 * (robot.lower_rad + robot.upper_rad)
    controller = PointingController(robot, make_task("stereographic"))
    p = np.array([[2.0, 0.5, 1.0]])
    run_follower_fast(controller, q, p)
    run_follower_with_angles_fast(controller, q, p, None, np.vstack([p, p]))
