"""Compiled null-space force F = -sum_i dU_i/dq of the packed objectives (paper, Section II-C).

The gradients of :mod:`stereotrack.objectives`, in the controller's order:

* joint centring:  dU/dq_i = gain w_i (q_i - m_i) / h_i^2   (packed as m and gain w / h^2);
* stand-off band:  dU/dq = -gain e u^T Jv,  e = d - min_m below the band, d - max_m above, else 0;
* roll lock:       dU/dq = gain wrap(phi - phi_ref) dphi/dq,  a = e1.up, b = -e2.up,
  dphi/dq = (b da/dq - a db/dq) / (a^2 + b^2),  da/dq = -(up x e1)^T Jw,  db/dq = (up x e2)^T Jw;
  zero where a^2 + b^2 < ROLL_EPS (view axis vertical).
"""

from __future__ import annotations

import math

from stereotrack.fast.jit import kernel
from stereotrack.fast.layout import (
    H_N_OBJ,
    H_OBJ_STRIDE,
    N_VECTORS,
    OBJ_CENTRING,
    OBJ_ROLL_LOCK,
    OBJ_STAND_OFF,
    S_ROLL_EPS,
    V0,
)
from stereotrack.fast.tasks import remainder_2pi

__all__ = ["null_space_force_into"]


@kernel
def _roll_lock(params, b0, R, J, F):
    n = F.shape[0]
    gain = params[b0 + 1]
    ref = params[b0 + 2]
    up0 = params[b0 + 3]
    up1 = params[b0 + 4]
    up2 = params[b0 + 5]
    a = R[0, 0] * up0 + R[1, 0] * up1 + R[2, 0] * up2
    b = -R[0, 1] * up0 + -R[1, 1] * up1 + -R[2, 1] * up2
    h2 = a * a + b * b
    if h2 < params[S_ROLL_EPS]:
        return
    # up x e1 and up x e2
    c1 = (up1 * R[2, 0] - up2 * R[1, 0], up2 * R[0, 0] - up0 * R[2, 0],
          up0 * R[1, 0] - up1 * R[0, 0])
    c2 = (up1 * R[2, 1] - up2 * R[1, 1], up2 * R[0, 1] - up0 * R[2, 1],
          up0 * R[1, 1] - up1 * R[0, 1])
    err = remainder_2pi(math.atan2(a, b) - ref)
    for j in range(n):
        da = -(c1[0] * J[3, j] + c1[1] * J[4, j] + c1[2] * J[5, j])
        db = c2[0] * J[3, j] + c2[1] * J[4, j] + c2[2] * J[5, j]
        dphi = (b * da - a * db) / h2
        F[j] -= gain * err * dphi


@kernel
def null_space_force_into(params, q, R, J, d, u, F):
    """F (n,) = -sum of the objectives' gradients; returns False when there are none."""
    n = q.shape[0]
    n_obj = int(params[H_N_OBJ])
    if n_obj == 0:
        return False
    stride = int(params[H_OBJ_STRIDE])
    o0 = V0 + N_VECTORS * n + 15 * n
    for j in range(n):
        F[j] = 0.0
    for k in range(n_obj):
        b0 = o0 + k * stride
        kind = int(params[b0])
        if kind == OBJ_CENTRING:
            for j in range(n):
                F[j] -= params[b0 + 1 + n + j] * (q[j] - params[b0 + 1 + j])
        elif kind == OBJ_STAND_OFF:
            lo = params[b0 + 1]
            hi = params[b0 + 2]
            e = 0.0
            if d < lo:
                e = d - lo
            elif d > hi:
                e = d - hi
            if e != 0.0:
                g = params[b0 + 3]
                for j in range(n):
                    F[j] -= -g * e * (u[0] * J[0, j] + u[1] * J[1, j] + u[2] * J[2, j])
        elif kind == OBJ_ROLL_LOCK:
            _roll_lock(params, b0, R, J, F)
    return True
