"""One compiled control cycle: eq 8 with the joint-range loop and the speed limit.

Exactly :meth:`stereotrack.controller.PointingController.step_unchecked`, on the packed
``params`` (:mod:`stereotrack.fast.layout`) and the scratch ``work``
(:mod:`stereotrack.fast.workspace`):

    q_dot = q_fixed + Jd+ (r - Jt q_fixed) + (I - J0+ Jt) diag(free) F,   r = -Kp Psi - P  (eq 8)

repeated while some free joint's speed leaves [lo_i, hi_i] = [min((lower_i - q_i)/T, 0),
max((upper_i - q_i)/T, 0)]: the worst one is held at its bound and removed (at most n + 1
passes, then clipped). Then the whole vector is scaled by 1/max_i(|q_dot_i| / v_i) when that
exceeds 1. Where there is no line of sight or the task is undefined: q_dot = 0 and the status
says why (never an exception or a NaN).
"""

from __future__ import annotations

import math

from stereotrack.fast.jit import kernel
from stereotrack.fast.kinematics import camera_state_into
from stereotrack.fast.layout import (
    H_TASK,
    S_DAMPING_MAX,
    S_DAMPING_THRESHOLD,
    S_GAIN,
    S_GRAM_RTOL,
    S_MIN_DISTANCE,
    S_PERIOD,
    S_RANK_RTOL,
    S_TASK_EPS,
    V0,
    VEC_LOWER,
    VEC_SPEED_LIMIT,
    VEC_SQRT_W_INV,
    VEC_UPPER,
)
from stereotrack.fast.line_of_sight import distance_m, line_of_sight_into, pointing_angle_rad
from stereotrack.fast.objectives import null_space_force_into
from stereotrack.fast.pseudoinverse import weighted_pseudoinverse_into
from stereotrack.fast.tasks import task_terms_into
from stereotrack.fast.workspace import (
    OUT_ANGLE,
    OUT_AT_LIMIT,
    OUT_DISTANCE,
    OUT_ERROR,
    OUT_M,
    OUT_SCALE,
    OUT_STATUS,
    STATUS_DAMPED,
    STATUS_OK,
    STATUS_TARGET_AT_CAMERA,
    STATUS_TASK_UNDEFINED,
    borrowed,
    views,
)

__all__ = ["control_cycle"]

_OVER_TOL = 1e-12
"""A joint counts as past its bound when its speed exceeds the bound by more than this."""


@kernel
def _hold(work, q_dot, status, angle, d):
    for j in range(q_dot.shape[0]):
        q_dot[j] = 0.0
    work[0, OUT_STATUS] = status
    work[0, OUT_ANGLE] = angle
    work[0, OUT_DISTANCE] = d
    work[0, OUT_SCALE] = 1.0
    work[0, OUT_AT_LIMIT] = 0.0
    work[0, OUT_M] = 0.0
    return status


@kernel
def control_cycle(params, work, q, p, p_dot, q_dot):
    """Write q_dot (n,) and the outputs in work[0]; returns the status code.

    ``p_dot`` is the target velocity (zeros for none). No validation (hot path).
    """
    n = q.shape[0]
    params = borrowed(params)  # no reference counting of the arguments' views either
    q = borrowed(q)
    p = borrowed(p)
    p_dot = borrowed(p_dot)
    q_dot = borrowed(q_dot)
    (x, R, J, Rj, pj, aj, y, u, dy_dq, dy_dp, psi, Jt, TJ, r, F, lo, hi, sw, q_fixed,
     Jd, J0, Js, V, sig, tmp, tmp2) = views(work, n)
    camera_state_into(params, q, x, R, J, Rj, pj, aj)
    d = distance_m(x, p)
    if not d >= params[S_MIN_DISTANCE]:  # also NaN
        return _hold(work, q_dot, STATUS_TARGET_AT_CAMERA, math.nan, d)
    line_of_sight_into(x, R, J, p, d, y, u, dy_dq, dy_dp)
    m = task_terms_into(int(params[H_TASK]), params[S_TASK_EPS], R, J, d, u, y, dy_dq, dy_dp,
                        psi, Jt, TJ)
    if m < 0:
        return _hold(work, q_dot, STATUS_TASK_UNDEFINED, pointing_angle_rad(y), d)
    gain = params[S_GAIN]
    for i in range(m):
        r[i] = -gain * psi[i] - (TJ[i, 0] * p_dot[0] + TJ[i, 1] * p_dot[1] + TJ[i, 2] * p_dot[2])
    has_force = null_space_force_into(params, q, R, J, d, u, F)
    T = params[S_PERIOD]
    for j in range(n):
        lo[j] = min((params[V0 + VEC_LOWER * n + j] - q[j]) / T, 0.0)
        hi[j] = max((params[V0 + VEC_UPPER * n + j] - q[j]) / T, 0.0)
        sw[j] = params[V0 + VEC_SQRT_W_INV * n + j]
        q_fixed[j] = 0.0
    res = tmp
    jtf = tmp2
    damped = False
    settled = False
    for _ in range(n + 1):
        lam = weighted_pseudoinverse_into(Jt, m, sw, params[S_DAMPING_MAX],
                                          params[S_DAMPING_THRESHOLD], params[S_RANK_RTOL],
                                          params[S_GRAM_RTOL], Jd, J0, Js, V, sig)
        damped = lam > 0.0
        for i in range(m):
            s = 0.0
            f = 0.0
            for j in range(n):
                s += Jt[i, j] * q_fixed[j]
                if sw[j] > 0.0:
                    f += Jt[i, j] * F[j]
            res[i] = r[i] - s
            jtf[i] = f
        worst = 0
        over_max = -math.inf
        for j in range(n):
            v = q_fixed[j]
            for i in range(m):
                v += Jd[i, j] * res[i]
            if has_force:
                free_f = F[j] if sw[j] > 0.0 else 0.0
                for i in range(m):
                    free_f -= J0[i, j] * jtf[i]
                v += free_f
            q_dot[j] = v
            over = max(v - hi[j], lo[j] - v) if sw[j] > 0.0 else 0.0
            if over > over_max:
                over_max = over
                worst = j
        if over_max <= _OVER_TOL:
            settled = True
            break
        sw[worst] = 0.0
        q_fixed[worst] = hi[worst] if q_dot[worst] > hi[worst] else lo[worst]
    if not settled:  # every joint held: stay within the range
        for j in range(n):
            q_dot[j] = min(max(q_dot[j], lo[j]), hi[j])
    ratio = 0.0
    for j in range(n):
        ratio = max(ratio, abs(q_dot[j]) / params[V0 + VEC_SPEED_LIMIT * n + j])
    scale = 1.0 / ratio if ratio > 1.0 else 1.0
    if scale < 1.0:
        for j in range(n):
            q_dot[j] = q_dot[j] * scale
    held = 0
    for j in range(n):
        if sw[j] == 0.0:
            held += 1
    status = STATUS_DAMPED if damped else STATUS_OK
    work[0, OUT_STATUS] = status
    work[0, OUT_ANGLE] = pointing_angle_rad(y)
    work[0, OUT_DISTANCE] = d
    work[0, OUT_SCALE] = scale
    work[0, OUT_AT_LIMIT] = held
    work[0, OUT_M] = m
    for i in range(m):
        work[0, OUT_ERROR + i] = psi[i]
    return status

