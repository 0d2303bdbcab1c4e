"""One compiled collision-avoiding step into one fresh buffer: the cycle and its outputs.

:func:`safe_step_into` runs :func:`stereotrack.fast.safe_cycle.safe_cycle` and writes, into
``out`` (n joints, ``step_size(n)`` long),

    out[:n] = q_dot,   out[n:2n] = q + q_dot T,   out[2n:2n+3] = Psi (m rows, zeros after),
    out[2n+3:] = status, angle, distance, speed scale, joints held, m, then the avoidance
                 outputs W[0, W_MODE .. W_CONTACT] (mode, min distance, closest pair, active,
                 enforced, violation, contact),

so that the Python side allocates one array per cycle and converts the scalars with one
``tolist`` (the step's cost there is mostly such conversions, not the cycle).
"""

from __future__ import annotations

from stereotrack.fast.jit import kernel
from stereotrack.fast.layout import S_PERIOD
from stereotrack.fast.safe_cycle import W_CONTACT, W_MODE, safe_cycle
from stereotrack.fast.workspace import (
    OUT_ANGLE,
    OUT_AT_LIMIT,
    OUT_DISTANCE,
    OUT_ERROR,
    OUT_M,
    OUT_SCALE,
)

__all__ = ["V_ANGLE", "V_AT_LIMIT", "V_DISTANCE", "V_M", "V_SCALE", "V_STATUS", "V_W",
           "safe_step_into", "step_size"]

V_STATUS, V_ANGLE, V_DISTANCE, V_SCALE, V_AT_LIMIT, V_M, V_W = 0, 1, 2, 3, 4, 5, 6
"""Positions in out[2n+3:] (V_W + k: W[0, W_MODE + k])."""
_N_W = W_CONTACT - W_MODE + 1


def step_size(n: int) -> int:
    return 2 * n + 3 + V_W + _N_W


@kernel
def safe_step_into(params, work, C, pairs, W, q, p, p_dot, q_leader, q_dot_leader, out):
    """The module docstring's buffer; returns the status code."""
    n = q.shape[0]
    q_dot = out[:n]
    code = safe_cycle(params, work, C, pairs, W, q, p, p_dot, q_leader, q_dot_leader, q_dot)
    T = params[S_PERIOD]
    for j in range(n):
        out[n + j] = q[j] + q_dot[j] * T
    w = work[0]
    m = int(w[OUT_M])
    b = 2 * n
    for i in range(3):
        out[b + i] = w[OUT_ERROR + i] if i < m else 0.0
    b += 3
    out[b + V_STATUS] = code
    out[b + V_ANGLE] = w[OUT_ANGLE]
    out[b + V_DISTANCE] = w[OUT_DISTANCE]
    out[b + V_SCALE] = w[OUT_SCALE]
    out[b + V_AT_LIMIT] = w[OUT_AT_LIMIT]
    out[b + V_M] = m
    for k in range(_N_W):
        out[b + V_W + k] = W[0, W_MODE + k]
    return code
