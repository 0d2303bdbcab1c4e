"""Compiled line of sight and its derivatives (eq 33-37), as :mod:`stereotrack.line_of_sight`.

With z = p - x, d = |z|, u = z / d, y = R^T u and S = S(y):

    dy/dq = (1/d) S^2 R^T Jv + S R^T Jw,     dy/dp = -(1/d) S^2 R^T              (eq 37)

and the pointing angle atan2(|(y1, y2)|, y3). The caller checks d >= MIN_DISTANCE_M first
(no line of sight at the camera centre).
"""

from __future__ import annotations

import math

from stereotrack.fast.jit import kernel

__all__ = ["distance_m", "line_of_sight_into", "pointing_angle_rad"]


@kernel
def distance_m(x, p):
    """|p - x|."""
    z0 = p[0] - x[0]
    z1 = p[1] - x[1]
    z2 = p[2] - x[2]
    return math.sqrt(z0 * z0 + z1 * z1 + z2 * z2)


@kernel
def line_of_sight_into(x, R, J, p, d, y, u, dy_dq, dy_dp):
    """Fill u, y (3,), dy_dq (3, n) and dy_dp (3, 3) for a camera-target distance d > 0."""
    n = J.shape[1]
    inv_d = 1.0 / d
    for k in range(3):
        u[k] = (p[k] - x[k]) / d
    for k in range(3):
        y[k] = R[0, k] * u[0] + R[1, k] * u[1] + R[2, k] * u[2]
    y0 = y[0]
    y1 = y[1]
    y2 = y[2]
    # S(y)^2 = y y^T - |y|^2 I, formed as the product S S like the reference
    S = (0.0, -y2, y1, y2, 0.0, -y0, -y1, y0, 0.0)
    S2 = (S[1] * S[3] + S[2] * S[6], S[2] * S[7], S[1] * S[5],
          S[5] * S[6], S[3] * S[1] + S[5] * S[7], S[3] * S[2],
          S[7] * S[3], S[6] * S[1], S[6] * S[2] + S[7] * S[5])
    # S2_RT = S^2 R^T
    for k in range(3):
        for m in range(3):
            dy_dp[k, m] = S2[3 * k] * R[m, 0] + S2[3 * k + 1] * R[m, 1] + S2[3 * k + 2] * R[m, 2]
    for j in range(n):
        v0 = J[0, j]
        v1 = J[1, j]
        v2 = J[2, j]
        # b = R^T w
        b0 = R[0, 0] * J[3, j] + R[1, 0] * J[4, j] + R[2, 0] * J[5, j]
        b1 = R[0, 1] * J[3, j] + R[1, 1] * J[4, j] + R[2, 1] * J[5, j]
        b2 = R[0, 2] * J[3, j] + R[1, 2] * J[4, j] + R[2, 2] * J[5, j]
        for k in range(3):
            a = dy_dp[k, 0] * v0 + dy_dp[k, 1] * v1 + dy_dp[k, 2] * v2
            c = S[3 * k] * b0 + S[3 * k + 1] * b1 + S[3 * k + 2] * b2
            dy_dq[k, j] = a * inv_d + c
    for k in range(3):
        for m in range(3):
            dy_dp[k, m] = -dy_dp[k, m] * inv_d


@kernel
def pointing_angle_rad(y):
    """Angle between the view axis and the line of sight, in [0, pi]."""
    return math.atan2(math.hypot(y[0], y[1]), y[2])
