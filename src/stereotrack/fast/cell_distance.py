"""Every collision pair's distance at a configuration, and the distance Jacobians, compiled.

The same quantities as :class:`stereotrack.collision.distances.CellDistances` (Pinocchio + coal,
the reference), from the arrays of :mod:`stereotrack.fast.collision_layout`:

1. forward kinematics of the joined tree: R_i = R_p P_i Rot(a_i, q_i), o_i = o_p + R_p t_i,
   w_i = R_p P_i a_i (world axis), the world frame for p = -1;
2. each capsule's segment in the world (its joint's frame applied to its end points);
3. each pair's signed distance, witness points a (first geometry) and b, and the unit normal n
   from b's shape to a's (:mod:`stereotrack.fast.segment_distance`);
4. for a chosen pair, the rate of its distance d_dot = sum_j c_j q_dot_j with

       c_j = n . (w_j x (a - o_j))   for the joints j carrying the first geometry,
       c_j -= n . (w_j x (b - o_j))  for the joints carrying the second,

   split into Jd = c[:n_follower] (m/rad) and the leader's share d_obs = c[n_follower:] .
   q_dot_leader (m/s): the reference's Jd_i and d_obs_i.

``frames`` (J, FRAME_WIDTH) holds R_i (9), o_i (3), w_i (3) and the state between calls;
``ends`` (G, 10) the capsules' world end points and midpoint (and 1 in column 9 once a capsule
fixed in the world is placed);
``out`` (P, 11) per pair: d, a (3), b (3), n (3), 1 where exact.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from stereotrack.fast.collision_layout import (
    CAPSULE,
    G_A,
    G_B,
    G_HALF,
    G_JOINT,
    G_KIND,
    G_R,
    G_RADIUS,
    HALFSPACE,
)
from stereotrack.fast.jit import inline_kernel, kernel, parallel_kernel
from stereotrack.fast.segment_distance import (
    capsule_box_into,
    capsule_capsule_into,
    capsule_halfspace_into,
)
from stereotrack.fast.workspace import borrowed

F_Q, F_MOTION, FRAME_WIDTH = 15, 16, 17
"""``frames`` columns after the frame (15): the joint's q at the last call, its chain's motion
since then (m); the width."""
S_VALID, S_BEST, SCRATCH_SIZE = 8, 9, 10
"""``scratch`` after the box query's 8: 1 once a call has filled ``out``, that call's closest
pair; the size."""
J_LEVER, J_AXIS, J_IDENTITY = 16, 17, 18
"""``joints`` columns (:mod:`stereotrack.fast.collision_layout`): the joint's lever L, its axis
code (+-k for +-e_k, 0 another axis), 1 where its placement rotation is the identity."""
_SLACK_M = 1e-12
"""Taken off every carried bound per call as well, above the rounding of the subtraction."""

__all__ = [
    "FRAME_WIDTH",
    "SCRATCH_SIZE",
    "cell_distances_into",
    "clearance_batch",
    "clearance_batch_parallel",
    "pair_extremes_batch",
    "pair_rate_into",
    "tree_frames_into",
]


@kernel
def tree_frames_into(joints, q, frames):
    """Forward kinematics of the joined tree into ``frames`` (module docstring, step 1).

    An identity placement rotation skips the product R_p P_i, and an axis +-e_k turns only the
    two other columns of M = R_p P_i (c, +-s), as :func:`stereotrack.fast.kinematics.
    camera_state_into` does; other axes take Rodrigues' formula.
    """
    joints = borrowed(joints)
    q = borrowed(q)
    frames = borrowed(frames)
    for i in range(joints.shape[0]):
        par = int(joints[i, 0])
        if par < 0:
            p00, p01, p02, p10, p11, p12, p20, p21, p22 = 1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, \
                0.0, 1.0
            o0, o1, o2 = 0.0, 0.0, 0.0
        else:
            f = frames[par]
            p00, p01, p02, p10, p11, p12, p20, p21, p22 = f[0], f[1], f[2], f[3], f[4], f[5], \
                f[6], f[7], f[8]
            o0, o1, o2 = f[9], f[10], f[11]
        jr = joints[i]
        if jr[J_IDENTITY] > 0.0:
            m00, m01, m02, m10, m11, m12, m20, m21, m22 = p00, p01, p02, p10, p11, p12, p20, \
                p21, p22
        else:
            c00, c01, c02, c10, c11, c12, c20, c21, c22 = jr[1], jr[2], jr[3], jr[4], jr[5], \
                jr[6], jr[7], jr[8], jr[9]
            m00 = p00 * c00 + p01 * c10 + p02 * c20
            m01 = p00 * c01 + p01 * c11 + p02 * c21
            m02 = p00 * c02 + p01 * c12 + p02 * c22
            m10 = p10 * c00 + p11 * c10 + p12 * c20
            m11 = p10 * c01 + p11 * c11 + p12 * c21
            m12 = p10 * c02 + p11 * c12 + p12 * c22
            m20 = p20 * c00 + p21 * c10 + p22 * c20
            m21 = p20 * c01 + p21 * c11 + p22 * c21
            m22 = p20 * c02 + p21 * c12 + p22 * c22
        t0, t1, t2 = jr[10], jr[11], jr[12]
        a0, a1, a2 = jr[13], jr[14], jr[15]
        fo = frames[i]
        fo[9] = o0 + p00 * t0 + p01 * t1 + p02 * t2
        fo[10] = o1 + p10 * t0 + p11 * t1 + p12 * t2
        fo[11] = o2 + p20 * t0 + p21 * t1 + p22 * t2
        fo[12] = m00 * a0 + m01 * a1 + m02 * a2
        fo[13] = m10 * a0 + m11 * a1 + m12 * a2
        fo[14] = m20 * a0 + m21 * a1 + m22 * a2
        s = math.sin(q[i])
        c = math.cos(q[i])
        code = int(jr[J_AXIS])
        if code != 0:
            fo[0], fo[1], fo[2] = m00, m01, m02
            fo[3], fo[4], fo[5] = m10, m11, m12
            fo[6], fo[7], fo[8] = m20, m21, m22
            k = abs(code) - 1
            if code < 0:
                s = -s
            ci = (k + 1) % 3
            cj = (k + 2) % 3
            for r in range(3):
                vi = fo[3 * r + ci]
                vj = fo[3 * r + cj]
                fo[3 * r + ci] = c * vi + s * vj
                fo[3 * r + cj] = c * vj - s * vi
            continue
        v = 1.0 - c
        g00, g01, g02 = c + a0 * a0 * v, a0 * a1 * v - a2 * s, a0 * a2 * v + a1 * s
        g10, g11, g12 = a1 * a0 * v + a2 * s, c + a1 * a1 * v, a1 * a2 * v - a0 * s
        g20, g21, g22 = a2 * a0 * v - a1 * s, a2 * a1 * v + a0 * s, c + a2 * a2 * v
        fo[0] = m00 * g00 + m01 * g10 + m02 * g20
        fo[1] = m00 * g01 + m01 * g11 + m02 * g21
        fo[2] = m00 * g02 + m01 * g12 + m02 * g22
        fo[3] = m10 * g00 + m11 * g10 + m12 * g20
        fo[4] = m10 * g01 + m11 * g11 + m12 * g21
        fo[5] = m10 * g02 + m11 * g12 + m12 * g22
        fo[6] = m20 * g00 + m21 * g10 + m22 * g20
        fo[7] = m20 * g01 + m21 * g11 + m22 * g21
        fo[8] = m20 * g02 + m21 * g12 + m22 * g22


@inline_kernel
def _capsule_ends_into(geoms, frames, ends):
    """ends[g] = the capsule's world end points (6) and midpoint (3)."""
    geoms = borrowed(geoms)
    frames = borrowed(frames)
    ends = borrowed(ends)
    for g in range(geoms.shape[0]):
        if geoms[g, G_KIND] != CAPSULE:
            continue
        j = int(geoms[g, G_JOINT])
        if j < 0 and ends[g, 9] == 1.0:  # fixed in the world: placed once
            continue
        capsule_world_ends_into(geoms, g, j, frames, ends)
        ends[g, 9] = 1.0 if j < 0 else 0.0


@inline_kernel
def capsule_world_ends_into(geoms, g, j, frames, ends):
    """ends[g, 0:9] = capsule g's end points (6) and midpoint (3) in the world, from its
    points in the frame of joint ``j`` (-1: already the world's)."""
    for e in range(2):
        b = G_A if e == 0 else G_B
        x0, x1, x2 = geoms[g, b], geoms[g, b + 1], geoms[g, b + 2]
        if j < 0:
            ends[g, 3 * e] = x0
            ends[g, 3 * e + 1] = x1
            ends[g, 3 * e + 2] = x2
        else:
            f = frames[j]
            ends[g, 3 * e] = f[9] + f[0] * x0 + f[1] * x1 + f[2] * x2
            ends[g, 3 * e + 1] = f[10] + f[3] * x0 + f[4] * x1 + f[5] * x2
            ends[g, 3 * e + 2] = f[11] + f[6] * x0 + f[7] * x1 + f[8] * x2
    for k in range(3):
        ends[g, 6 + k] = 0.5 * (ends[g, k] + ends[g, 3 + k])


@kernel
def _exact_into(geoms, ends, pairs, i, out, scratch):
    ga = pairs[i, 0]
    gb = pairs[i, 1]
    e = ends[ga]
    p0 = e[0:3]
    p1 = e[3:6]
    ra = geoms[ga, G_RADIUS]
    kind = int(geoms[gb, G_KIND])
    row = out[i]
    if kind == CAPSULE:
        f = ends[gb]
        return capsule_capsule_into(p0, p1, ra, f[0:3], f[3:6], geoms[gb, G_RADIUS], row)
    if kind == HALFSPACE:
        return capsule_halfspace_into(p0, p1, ra, geoms[gb, G_A:G_A + 3], geoms[gb, G_B], row)
    return capsule_box_into(p0, p1, ra, geoms[gb, G_A:G_A + 3], geoms[gb, G_R:G_R + 9],
                            geoms[gb, G_B:G_B + 3], row, scratch)


@inline_kernel
def _bounds(geoms, ends, ga, gb):
    """(lower, upper) bounds of the distance of capsule ga to shape gb from ga's midpoint m:
    the distance from m to gb's core (midpoint, plane or box) less the radii, less both half
    lengths for the lower bound."""
    e = ends[ga]
    m0, m1, m2 = e[6], e[7], e[8]
    ra = geoms[ga, G_RADIUS]
    kind = int(geoms[gb, G_KIND])
    if kind == CAPSULE:
        f = ends[gb]
        c0 = f[6] - m0
        c1 = f[7] - m1
        c2 = f[8] - m2
        upper = math.sqrt(c0 * c0 + c1 * c1 + c2 * c2) - ra - geoms[gb, G_RADIUS]
        return upper - geoms[ga, G_HALF] - geoms[gb, G_HALF], upper
    if kind == HALFSPACE:
        h = (geoms[gb, G_A] * m0 + geoms[gb, G_A + 1] * m1 + geoms[gb, G_A + 2] * m2
             - geoms[gb, G_B]) - ra
        return h - geoms[ga, G_HALF], h
    w0 = m0 - geoms[gb, G_A]
    w1 = m1 - geoms[gb, G_A + 1]
    w2 = m2 - geoms[gb, G_A + 2]
    total = 0.0
    for k in range(3):
        x = geoms[gb, G_R + k] * w0 + geoms[gb, G_R + 3 + k] * w1 + geoms[gb, G_R + 6 + k] * w2
        g = abs(x) - geoms[gb, G_B + k]
        if g > 0.0:
            total += g * g
    upper = math.sqrt(total) - ra
    return upper - geoms[ga, G_HALF], upper


@inline_kernel
def _chain_motion_into(joints, q, frames):
    """frames[j, F_MOTION]: how far any point carried by joint j can have moved since the last
    call, sum over the chain of |q_i - q_i,last| L_i (L_i = joints[i, J_LEVER]); then
    frames[j, F_Q] = q_j. Parents come before their children."""
    for j in range(joints.shape[0]):
        par = int(joints[j, 0])
        moved = 0.0 if par < 0 else frames[par, F_MOTION]
        frames[j, F_MOTION] = moved + abs(q[j] - frames[j, F_Q]) * joints[j, J_LEVER]
        frames[j, F_Q] = q[j]


@inline_kernel
def _pair_motion(geoms, frames, ga, gb):
    """Bound on the decrease of pair (ga, gb)'s distance since the last call (m)."""
    ja = int(geoms[ga, G_JOINT])
    jb = int(geoms[gb, G_JOINT])
    moved = _SLACK_M
    if ja >= 0:
        moved += frames[ja, F_MOTION]
    if jb >= 0:
        moved += frames[jb, F_MOTION]
    return moved


@kernel
def _all_pairs(geoms, ends, pairs, out, scratch, cutoff_m):
    """The first call: every pair's bounds, then the exact distance where they do not prove
    the pair farther than cutoff_m and the closest pair."""
    P = pairs.shape[0]
    bound = math.inf
    for i in range(P):
        lower, upper = _bounds(geoms, ends, pairs[i, 0], pairs[i, 1])
        out[i, 0] = lower
        bound = min(bound, upper)
    cut = max(cutoff_m, bound)
    best = -1
    best_d = math.inf
    for i in range(P):
        if out[i, 0] < cut:
            d = _exact_into(geoms, ends, pairs, i, out, scratch)
            out[i, 10] = 1.0
        else:
            d = out[i, 0]
            out[i, 10] = 0.0
        if d < best_d:
            best_d = d
            best = i
    return best


@kernel
def cell_distances_into(joints, geoms, pairs, q, frames, ends, out, scratch, cutoff_m):
    """Steps 1-3 of the module docstring at q; returns the index of the closest pair (-1: none).

    Exact for every pair that could be closer than ``cutoff_m`` or be the closest pair; the
    others hold a lower bound of their distance in ``out[i, 0]`` and ``out[i, 10] = 0`` (1 where
    exact). ``cutoff_m = inf``: every pair exact.

    Between calls (``scratch[S_VALID] = 1``, the same arrays) a pair's distance falls by at most
    the motion of its two geometries, each bounded by sum_i |q_i - q_i,last| L_i over its
    chain (L_i bounds the distance of any point carried by joint i from that joint's origin,
    whatever the joints between; a signed distance is 1-Lipschitz in the points). The last
    closest pair is computed exactly first; every other pair keeps last call's lower bound less
    that motion (and 1e-12 m) while this proves it no closer than the current closest distance
    or the cutoff, else gets its bounding-sphere bounds, then its exact distance if those do
    not prove it either. The result is the full evaluation's (ties: the lower index), at a few
    pairs' cost per call. ``frames`` (J, FRAME_WIDTH) and ``scratch`` (SCRATCH_SIZE,) carry the
    state; zeros: a first call.
    """
    geoms = borrowed(geoms)
    out = borrowed(out)
    ends = borrowed(ends)
    pairs = borrowed(pairs)
    scratch = borrowed(scratch)
    frames = borrowed(frames)
    joints = borrowed(joints)
    _chain_motion_into(joints, q, frames)
    tree_frames_into(joints, q, frames)
    _capsule_ends_into(geoms, frames, ends)
    P = pairs.shape[0]
    prev = int(scratch[S_BEST])
    if scratch[S_VALID] != 1.0 or not 0 <= prev < P:
        best = _all_pairs(geoms, ends, pairs, out, scratch, cutoff_m)
        scratch[S_VALID] = 1.0
        scratch[S_BEST] = best
        return best
    best = prev
    best_d = _exact_into(geoms, ends, pairs, prev, out, scratch)
    out[prev, 10] = 1.0
    cut = max(cutoff_m, best_d)
    for i in range(P):
        if i == prev:
            continue
        ga = pairs[i, 0]
        gb = pairs[i, 1]
        lb = out[i, 0] - _pair_motion(geoms, frames, ga, gb)
        if not lb >= cut:  # also NaN
            lower, upper = _bounds(geoms, ends, ga, gb)
            if not lb >= lower:
                lb = lower
        if lb >= cut:
            out[i, 0] = lb
            out[i, 10] = 0.0
            continue
        d = _exact_into(geoms, ends, pairs, i, out, scratch)
        out[i, 10] = 1.0
        if d < best_d or (d == best_d and i < best):
            best_d = d
            best = i
            cut = max(cutoff_m, best_d)
    scratch[S_BEST] = best
    return best


@kernel
def pair_rate_into(joints, geoms, pairs, frames, out, i, n_follower, q_dot_leader, jd):
    """Step 4 for pair i: Jd into ``jd`` (n_follower,); returns d_obs (m/s)."""
    geoms = borrowed(geoms)
    frames = borrowed(frames)
    out = borrowed(out)
    for j in range(n_follower):
        jd[j] = 0.0
    rate = 0.0
    row = out[i]
    n0, n1, n2 = row[7], row[8], row[9]
    for side in range(2):
        g = pairs[i, side]
        j = int(geoms[g, G_JOINT])
        b = 1 if side == 0 else 4
        sign = 1.0 if side == 0 else -1.0
        x0, x1, x2 = row[b], row[b + 1], row[b + 2]
        while j >= 0:
            f = frames[j]
            d0, d1, d2 = x0 - f[9], x1 - f[10], x2 - f[11]
            w0, w1, w2 = f[12], f[13], f[14]
            c = sign * (n0 * (w1 * d2 - w2 * d1) + n1 * (w2 * d0 - w0 * d2)
                        + n2 * (w0 * d1 - w1 * d0))
            if j < n_follower:
                jd[j] += c
            else:
                rate += c * q_dot_leader[j - n_follower]
            j = int(joints[j, 0])
    return rate


@kernel
def clearance_batch(joints, geoms, pairs, Q, frames, ends, out, scratch, clearance, closest):
    """clearance[k] = min over pairs of d at Q[k] (inf without pairs), closest[k] its pair."""
    for k in range(Q.shape[0]):
        i = cell_distances_into(joints, geoms, pairs, Q[k], frames, ends, out, scratch,
                                -math.inf)
        closest[k] = i
        clearance[k] = out[i, 0] if i >= 0 else math.inf


@kernel
def pair_extremes_batch(joints, geoms, pairs, Q, frames, ends, out, scratch, lowest, highest):
    """lowest[i], highest[i] = min and max over the rows of Q of pair i's distance (exact)."""
    for i in range(pairs.shape[0]):
        lowest[i] = math.inf
        highest[i] = -math.inf
    for k in range(Q.shape[0]):
        cell_distances_into(joints, geoms, pairs, Q[k], frames, ends, out, scratch, math.inf)
        for i in range(pairs.shape[0]):
            d = out[i, 0]
            lowest[i] = min(lowest[i], d)
            highest[i] = max(highest[i], d)


@parallel_kernel
def clearance_batch_parallel(joints, geoms, pairs, Q, chunk, clearance, closest):
    """:func:`clearance_batch` over numba's threads, ``chunk`` rows per task (own scratch)."""
    K = Q.shape[0]
    n_chunks = (K + chunk - 1) // chunk
    for c in numba.prange(n_chunks):
        frames = np.zeros((joints.shape[0], FRAME_WIDTH))
        ends = np.zeros((geoms.shape[0], 10))
        out = np.zeros((pairs.shape[0], 11))
        scratch = np.zeros(SCRATCH_SIZE)
        for k in range(c * chunk, min((c + 1) * chunk, K)):
            i = cell_distances_into(joints, geoms, pairs, Q[k], frames, ends, out, scratch,
                                    -math.inf)
            closest[k] = i
            clearance[k] = out[i, 0] if i >= 0 else math.inf
