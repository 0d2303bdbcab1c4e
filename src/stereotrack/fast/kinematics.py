"""Compiled forward kinematics and camera Jacobian of a revolute chain (world coordinates).

For joint i with parent joint p (the base for p = -1), placement (R_i, t_i) in p's frame and
unit axis a_i in its own frame (see :mod:`stereotrack.fast.chain`):

    M_i = R_world_p R_i,                 o_i = o_p + R_world_p t_i        (joint origin)
    w_i = M_i a_i                        (world axis; Rot(a_i, q) leaves a_i fixed)
    R_world_i = M_i Rot(a_i, q_i),       Rot(a, q) = I + sin q S(a) + (1 - cos q) S(a)^2

starting from the base pose (R_world_base, p_world_base). For an axis +-e_k (the usual case,
and every joint of the KR 16-2) Rot only turns the two other columns of M (c, +-s), and an
identity placement rotation skips M's product: the generic path runs for other axes.

The camera is x = o_c + R_world_c t, R_world_camera = R_world_c R_c for its joint c; its
Jacobian (eq 2) has the columns

    J_i = [w_i x (x - o_i); w_i]         for the joints between the base and the camera,

and zero columns for the others: Pinocchio's LOCAL_WORLD_ALIGNED frame Jacobian, turned into
world coordinates. Tested against Pinocchio to 1e-12.
"""

from __future__ import annotations

import math

from stereotrack.fast.jit import kernel
from stereotrack.fast.layout import (
    B_P_JOINT_CAMERA,
    B_P_WORLD_BASE,
    B_R_JOINT_CAMERA,
    B_R_WORLD_BASE,
    H_CAMERA_JOINT,
    N_VECTORS,
    V0,
    VEC_AXIS,
    VEC_MOVES_CAMERA,
    VEC_PARENT,
    VEC_PLACEMENT_IS_IDENTITY,
)

__all__ = ["camera_state_into"]


@kernel
def camera_state_into(params, q, x, R, J, Rj, pj, aj):
    """Fill x (3,), R (3, 3), J (6, n) at q; Rj (3n, 3), pj, aj (n, 3) get the joint frames.

    Written out in scalars: helper calls returning 3x3 tuples cost more than the arithmetic.
    """
    n = q.shape[0]
    j0 = V0 + N_VECTORS * n
    for i in range(n):
        par = int(params[V0 + VEC_PARENT * n + i])
        # the parent's frame P, o (the base for par = -1)
        if par < 0:
            b = B_R_WORLD_BASE
            p00, p01, p02 = params[b], params[b + 1], params[b + 2]
            p10, p11, p12 = params[b + 3], params[b + 4], params[b + 5]
            p20, p21, p22 = params[b + 6], params[b + 7], params[b + 8]
            b = B_P_WORLD_BASE
            o0, o1, o2 = params[b], params[b + 1], params[b + 2]
        else:
            b = 3 * par
            p00, p01, p02 = Rj[b, 0], Rj[b, 1], Rj[b, 2]
            p10, p11, p12 = Rj[b + 1, 0], Rj[b + 1, 1], Rj[b + 1, 2]
            p20, p21, p22 = Rj[b + 2, 0], Rj[b + 2, 1], Rj[b + 2, 2]
            o0, o1, o2 = pj[par, 0], pj[par, 1], pj[par, 2]
        # o_i = o + P t_i
        b = j0 + 9 * n + 3 * i
        t0, t1, t2 = params[b], params[b + 1], params[b + 2]
        pj[i, 0] = o0 + (p00 * t0 + p01 * t1 + p02 * t2)
        pj[i, 1] = o1 + (p10 * t0 + p11 * t1 + p12 * t2)
        pj[i, 2] = o2 + (p20 * t0 + p21 * t1 + p22 * t2)
        # M = P R_i
        if params[V0 + VEC_PLACEMENT_IS_IDENTITY * n + i] > 0.0:
            m00, m01, m02 = p00, p01, p02
            m10, m11, m12 = p10, p11, p12
            m20, m21, m22 = p20, p21, p22
        else:
            b = j0 + 9 * i
            c00, c01, c02 = params[b], params[b + 1], params[b + 2]
            c10, c11, c12 = params[b + 3], params[b + 4], params[b + 5]
            c20, c21, c22 = params[b + 6], params[b + 7], params[b + 8]
            m00 = p00 * c00 + p01 * c10 + p02 * c20
            m01 = p00 * c01 + p01 * c11 + p02 * c21
            m02 = p00 * c02 + p01 * c12 + p02 * c22
            m10 = p10 * c00 + p11 * c10 + p12 * c20
            m11 = p10 * c01 + p11 * c11 + p12 * c21
            m12 = p10 * c02 + p11 * c12 + p12 * c22
            m20 = p20 * c00 + p21 * c10 + p22 * c20
            m21 = p20 * c01 + p21 * c11 + p22 * c21
            m22 = p20 * c02 + p21 * c12 + p22 * c22
        b = 3 * i
        Rj[b, 0], Rj[b, 1], Rj[b, 2] = m00, m01, m02
        Rj[b + 1, 0], Rj[b + 1, 1], Rj[b + 1, 2] = m10, m11, m12
        Rj[b + 2, 0], Rj[b + 2, 1], Rj[b + 2, 2] = m20, m21, m22
        s = math.sin(q[i])
        c = math.cos(q[i])
        code = int(params[V0 + VEC_AXIS * n + i])
        if code != 0:
            # axis +-e_k: w_i = +-M e_k, and Rot turns the other two columns of M
            k = abs(code) - 1
            if code < 0:
                s = -s
            for r in range(3):
                aj[i, r] = Rj[b + r, k] if code > 0 else -Rj[b + r, k]
            ci = (k + 1) % 3
            cj = (k + 2) % 3
            for r in range(3):
                vi = Rj[b + r, ci]
                vj = Rj[b + r, cj]
                Rj[b + r, ci] = c * vi + s * vj
                Rj[b + r, cj] = c * vj - s * vi
            continue
        # any unit axis: w_i = M a_i, R_world_i = M Rot(a_i, q_i) (Rodrigues)
        b = j0 + 12 * n + 3 * i
        a0, a1, a2 = params[b], params[b + 1], params[b + 2]
        aj[i, 0] = m00 * a0 + m01 * a1 + m02 * a2
        aj[i, 1] = m10 * a0 + m11 * a1 + m12 * a2
        aj[i, 2] = m20 * a0 + m21 * a1 + m22 * a2
        v = 1.0 - c
        g00, g01, g02 = c + a0 * a0 * v, a0 * a1 * v - a2 * s, a0 * a2 * v + a1 * s
        g10, g11, g12 = a1 * a0 * v + a2 * s, c + a1 * a1 * v, a1 * a2 * v - a0 * s
        g20, g21, g22 = a2 * a0 * v - a1 * s, a2 * a1 * v + a0 * s, c + a2 * a2 * v
        b = 3 * i
        Rj[b, 0] = m00 * g00 + m01 * g10 + m02 * g20
        Rj[b, 1] = m00 * g01 + m01 * g11 + m02 * g21
        Rj[b, 2] = m00 * g02 + m01 * g12 + m02 * g22
        Rj[b + 1, 0] = m10 * g00 + m11 * g10 + m12 * g20
        Rj[b + 1, 1] = m10 * g01 + m11 * g11 + m12 * g21
        Rj[b + 1, 2] = m10 * g02 + m11 * g12 + m12 * g22
        Rj[b + 2, 0] = m20 * g00 + m21 * g10 + m22 * g20
        Rj[b + 2, 1] = m20 * g01 + m21 * g11 + m22 * g21
        Rj[b + 2, 2] = m20 * g02 + m21 * g12 + m22 * g22
    # the camera: R = R_world_c R_c, x = o_c + R_world_c t_c
    cam = int(params[H_CAMERA_JOINT])
    for k in range(3):
        if cam < 0:
            b = B_R_WORLD_BASE + 3 * k
            r0, r1, r2 = params[b], params[b + 1], params[b + 2]
            ok = params[B_P_WORLD_BASE + k]
        else:
            b = 3 * cam + k
            r0, r1, r2 = Rj[b, 0], Rj[b, 1], Rj[b, 2]
            ok = pj[cam, k]
        b = B_R_JOINT_CAMERA
        R[k, 0] = r0 * params[b] + r1 * params[b + 3] + r2 * params[b + 6]
        R[k, 1] = r0 * params[b + 1] + r1 * params[b + 4] + r2 * params[b + 7]
        R[k, 2] = r0 * params[b + 2] + r1 * params[b + 5] + r2 * params[b + 8]
        b = B_P_JOINT_CAMERA
        x[k] = ok + (r0 * params[b] + r1 * params[b + 1] + r2 * params[b + 2])
    # J_i = [w_i x (x - o_i); w_i] for the joints that move the camera
    for i in range(n):
        if params[V0 + VEC_MOVES_CAMERA * n + i] > 0.0:
            w0, w1, w2 = aj[i, 0], aj[i, 1], aj[i, 2]
            d0, d1, d2 = x[0] - pj[i, 0], x[1] - pj[i, 1], x[2] - pj[i, 2]
            J[0, i] = w1 * d2 - w2 * d1
            J[1, i] = w2 * d0 - w0 * d2
            J[2, i] = w0 * d1 - w1 * d0
            J[3, i] = w0
            J[4, i] = w1
            J[5, i] = w2
        else:
            for k in range(6):
                J[k, i] = 0.0
