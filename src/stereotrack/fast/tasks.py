"""Compiled task terms: Psi, Jt and dPsi/dp of every parametrization in TASKS.

Each branch is the formula of the task's module in :mod:`stereotrack.tasks` (see there for the
equations and degenerate cases), with the same undefined-below thresholds (``params``):

* camera-frame tasks Psi(y): Jt = dPsi/dy dy/dq, dPsi/dp = dPsi/dy dy/dp (eq 15, 19):
  stereographic (eq 14), perspective (eq 11), orthographic (eq 13), direction (eq 9);
* stereographic_factored (eq 28-32): Jt~ = (1/d) A R^T Jv + [A_2; -A_1] R^T Jw;
* world-frame tasks (eq 12, 22) from e3 and u, de3/dq = -S(e3) Jw, du/dq = (1/d) S(u)^2 Jv,
  du/dp = -(1/d) S(u)^2.

``task_terms_into`` returns the number of rows m, or -1 where the task is undefined.
"""

from __future__ import annotations

import math

from stereotrack.fast.jit import kernel
from stereotrack.fast.layout import (
    TASK_DIRECTION,
    TASK_FACTORED,
    TASK_ORTHOGRAPHIC,
    TASK_PAN_TILT,
    TASK_PERSPECTIVE,
    TASK_STEREOGRAPHIC,
    TASK_WORLD,
)

__all__ = ["remainder_2pi", "task_terms_into"]

_TWO_PI = 2.0 * math.pi


@kernel
def remainder_2pi(a):
    """math.remainder(a, 2 pi): a - 2 pi k, k the nearest integer (ties to even)."""
    k = a / _TWO_PI
    r = math.floor(k + 0.5)
    if r - k == 0.5 and r % 2.0 != 0.0:  # a tie: round to even
        r -= 1.0
    return a - r * _TWO_PI


@kernel
def _camera_frame_terms(D, dy_dq, dy_dp, Jt, TJ):
    """Jt = D dy_dq, TJ = D dy_dp for a 2x3 dPsi/dy given as a 6-tuple (row major)."""
    n = dy_dq.shape[1]
    for i in range(2):
        d0 = D[3 * i]
        d1 = D[3 * i + 1]
        d2 = D[3 * i + 2]
        for j in range(n):
            Jt[i, j] = d0 * dy_dq[0, j] + d1 * dy_dq[1, j] + d2 * dy_dq[2, j]
        for j in range(3):
            TJ[i, j] = d0 * dy_dp[0, j] + d1 * dy_dp[1, j] + d2 * dy_dp[2, j]


@kernel
def _factored(R, J, d, y, psi, Jt, TJ):
    y1 = y[0]
    y2 = y[1]
    y3 = y[2]
    s = y1 * y1 + y2 * y2
    if y3 >= 0.0:
        c = 1.0 + y3
        a11 = y1 * y1 / c
        a12 = y1 * y2 / c
        a22 = y2 * y2 / c
    elif s > 0.0:
        k = (1.0 - y3) / s
        a11 = y1 * y1 * k
        a12 = y1 * y2 * k
        a22 = y2 * y2 * k
    else:
        a11 = 1.0 - y3
        a12 = 0.0
        a22 = 0.0
    A = (2.0 * (a11 - 1.0), 2.0 * a12, 2.0 * y1, 2.0 * a12, 2.0 * (a22 - 1.0), 2.0 * y2)
    B = (A[3], A[4], A[5], -A[0], -A[1], -A[2])
    n = J.shape[1]
    for i in range(2):
        # rows of A R^T / d and B R^T
        ar = ((A[3 * i] * R[0, 0] + A[3 * i + 1] * R[0, 1] + A[3 * i + 2] * R[0, 2]) / d,
              (A[3 * i] * R[1, 0] + A[3 * i + 1] * R[1, 1] + A[3 * i + 2] * R[1, 2]) / d,
              (A[3 * i] * R[2, 0] + A[3 * i + 1] * R[2, 1] + A[3 * i + 2] * R[2, 2]) / d)
        br = (B[3 * i] * R[0, 0] + B[3 * i + 1] * R[0, 1] + B[3 * i + 2] * R[0, 2],
              B[3 * i] * R[1, 0] + B[3 * i + 1] * R[1, 1] + B[3 * i + 2] * R[1, 2],
              B[3 * i] * R[2, 0] + B[3 * i + 1] * R[2, 1] + B[3 * i + 2] * R[2, 2])
        for j in range(n):
            Jt[i, j] = (ar[0] * J[0, j] + ar[1] * J[1, j] + ar[2] * J[2, j]
                        + br[0] * J[3, j] + br[1] * J[4, j] + br[2] * J[5, j])
        for j in range(3):
            TJ[i, j] = -ar[j]
    psi[0] = 2.0 * y1
    psi[1] = 2.0 * y2
    return 2


@kernel
def _world_terms(R, J, d, u, G_e, G_u, Jt, TJ):
    """Rows i of Jt = G_e de3/dq - G_u du/dq and TJ = -G_u du/dp for 2x3 G (6-tuples)."""
    n = J.shape[1]
    e0 = R[0, 2]
    e1 = R[1, 2]
    e2 = R[2, 2]
    u0 = u[0]
    u1 = u[1]
    u2 = u[2]
    Su = (0.0, -u2, u1, u2, 0.0, -u0, -u1, u0, 0.0)
    # S(u)^2 / d
    M = ((Su[1] * Su[3] + Su[2] * Su[6]) / d, (Su[2] * Su[7]) / d, (Su[1] * Su[5]) / d,
         (Su[5] * Su[6]) / d, (Su[3] * Su[1] + Su[5] * Su[7]) / d, (Su[3] * Su[2]) / d,
         (Su[7] * Su[3]) / d, (Su[6] * Su[1]) / d, (Su[6] * Su[2] + Su[7] * Su[5]) / d)
    for j in range(n):
        w0 = J[3, j]
        w1 = J[4, j]
        w2 = J[5, j]
        # de3/dq column = -S(e3) w = -(e3 x w)
        de0 = -(e1 * w2 - e2 * w1)
        de1 = -(e2 * w0 - e0 * w2)
        de2 = -(e0 * w1 - e1 * w0)
        du0 = M[0] * J[0, j] + M[1] * J[1, j] + M[2] * J[2, j]
        du1 = M[3] * J[0, j] + M[4] * J[1, j] + M[5] * J[2, j]
        du2 = M[6] * J[0, j] + M[7] * J[1, j] + M[8] * J[2, j]
        for i in range(2):
            Jt[i, j] = ((G_e[3 * i] * de0 + G_e[3 * i + 1] * de1 + G_e[3 * i + 2] * de2)
                        - (G_u[3 * i] * du0 + G_u[3 * i + 1] * du1 + G_u[3 * i + 2] * du2))
    for i in range(2):
        for j in range(3):
            TJ[i, j] = -(G_u[3 * i] * -M[j] + G_u[3 * i + 1] * -M[3 + j]
                         + G_u[3 * i + 2] * -M[6 + j])


@kernel
def _stereo_world(R, J, d, u, eps, psi, Jt, TJ):
    e0 = R[0, 2]
    e1 = R[1, 2]
    e2 = R[2, 2]
    if not 1.0 + e2 >= eps:
        return -1
    if not 1.0 + u[2] >= eps:
        return -1
    ce = 1.0 + e2
    cu = 1.0 + u[2]
    G_e = (2.0 / ce, 0.0, -2.0 * e0 / (ce * ce), 0.0, 2.0 / ce, -2.0 * e1 / (ce * ce))
    G_u = (2.0 / cu, 0.0, -2.0 * u[0] / (cu * cu), 0.0, 2.0 / cu, -2.0 * u[1] / (cu * cu))
    psi[0] = 2.0 * e0 / ce - 2.0 * u[0] / cu
    psi[1] = 2.0 * e1 / ce - 2.0 * u[1] / cu
    _world_terms(R, J, d, u, G_e, G_u, Jt, TJ)
    return 2


@kernel
def _pan_tilt(R, J, d, u, eps, psi, Jt, TJ):
    e0 = R[0, 2]
    e1 = R[1, 2]
    e2 = R[2, 2]
    if not math.hypot(e0, e1) >= eps:
        return -1
    if not math.hypot(u[0], u[1]) >= eps:
        return -1
    w = remainder_2pi(math.atan2(e1, e0) - math.atan2(u[1], u[0]))
    psi[0] = math.pi if w == -math.pi else w
    psi[1] = e2 - u[2]
    he = e0 * e0 + e1 * e1
    hu = u[0] * u[0] + u[1] * u[1]
    G_e = (-e1 / he, e0 / he, 0.0, 0.0, 0.0, 1.0)
    G_u = (-u[1] / hu, u[0] / hu, 0.0, 0.0, 0.0, 1.0)
    _world_terms(R, J, d, u, G_e, G_u, Jt, TJ)
    return 2


@kernel
def task_terms_into(task, eps, R, J, d, u, y, dy_dq, dy_dp, psi, Jt, TJ):
    """Psi (m,), Jt (m, n), dPsi/dp (m, 3) of task ``task``; returns m, -1 where undefined."""
    y1 = y[0]
    y2 = y[1]
    y3 = y[2]
    if task == TASK_STEREOGRAPHIC:
        c = 1.0 + y3
        if not c >= eps:
            return -1
        psi[0] = 2.0 * y1 / c
        psi[1] = 2.0 * y2 / c
        D = (2.0 / c, 0.0, -2.0 * y1 / (c * c), 0.0, 2.0 / c, -2.0 * y2 / (c * c))
        _camera_frame_terms(D, dy_dq, dy_dp, Jt, TJ)
        return 2
    if task == TASK_FACTORED:
        return _factored(R, J, d, y, psi, Jt, TJ)
    if task == TASK_WORLD:
        return _stereo_world(R, J, d, u, eps, psi, Jt, TJ)
    if task == TASK_PERSPECTIVE:
        if not abs(y3) >= eps:
            return -1
        psi[0] = y1 / y3
        psi[1] = y2 / y3
        D = (1.0 / y3, 0.0, -y1 / (y3 * y3), 0.0, 1.0 / y3, -y2 / (y3 * y3))
        _camera_frame_terms(D, dy_dq, dy_dp, Jt, TJ)
        return 2
    if task == TASK_PAN_TILT:
        return _pan_tilt(R, J, d, u, eps, psi, Jt, TJ)
    n = dy_dq.shape[1]
    if task == TASK_ORTHOGRAPHIC:
        psi[0] = y1
        psi[1] = y2
        for i in range(2):
            for j in range(n):
                Jt[i, j] = dy_dq[i, j]
            for j in range(3):
                TJ[i, j] = dy_dp[i, j]
        return 2
    if task == TASK_DIRECTION:
        psi[0] = 0.0 - y1
        psi[1] = 0.0 - y2
        psi[2] = 1.0 - y3
        for i in range(3):
            for j in range(n):
                Jt[i, j] = -dy_dq[i, j]
            for j in range(3):
                TJ[i, j] = -dy_dp[i, j]
        return 3
    return -1
