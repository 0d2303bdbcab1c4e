"""One compiled collision-avoiding cycle: :class:`stereotrack.collision.SafePointingController`.

The same steps as the reference's ``step_unchecked`` after the leader's joints are known (the
reference is the readable specification; this kernel is tested equal to it over crossing runs):

1. every pair's distance (:mod:`stereotrack.fast.cell_distance`, exact within the influence
   distance and for the closest pair); the pairs closer than d_inf, sorted, at most
   ``max_pairs``; their distance Jacobians Jd_i and the leader's share d_obs_i;
2. the joint-range weights w(q) (:mod:`stereotrack.collision.joint_range_weighting`);
3. no pair near and every weight 1: the pointing cycle unchanged (mode FREE,
   :func:`stereotrack.fast.cycle.control_cycle`);
4. otherwise eq 8 with W = W_0 diag(w) and F + F_rep in the null space, with the range hold and
   speed scaling (mode NULL_SPACE); if a damper bound Jd_i q_dot + d_obs_i >= b(d_i) is broken,
   the priority-switched bounded least squares (mode AVOIDANCE_PRIMARY), solved by Murty's
   principal pivoting as :mod:`stereotrack.collision.bounded_least_squares` (dense Gaussian
   elimination with partial pivoting for the active rows).

Arrays (built by :mod:`stereotrack.fast.safe_controller`):

* ``C`` (rows, 20): row 0 the sizes and settings (``C_*``), row 1 the joint weights W_0, rows
  2-3 the robot's joint range (for the weighting), then the joined tree's joints (J rows) and the
  geometry (G rows) of :mod:`stereotrack.fast.collision_layout`;
* ``pairs`` (P, 2) int64;
* ``W`` (rows, width) scratch, row 0 the outputs (``W_*``), see :func:`safe_work_shape`.

The pointing outputs (status, angle, distance, scale, held joints, error) are in the pointing
controller's ``work[0]`` as for :func:`control_cycle`.
"""

from __future__ import annotations

import math

from stereotrack.fast.cell_distance import (
    FRAME_WIDTH,
    SCRATCH_SIZE,
    cell_distances_into,
    pair_rate_into,
)
from stereotrack.fast.cycle import control_cycle
from stereotrack.fast.jit import inline_kernel, kernel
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

__all__ = ["C_ROWS_HEAD", "MODE_FREE", "MODE_NULL_SPACE", "MODE_PRIMARY", "safe_cycle",
           "safe_work_shape"]

# C row 0
C_J, C_G, C_NL, C_MAX_PAIRS, C_INFLUENCE, C_SAFETY, C_DAMPER, C_SEPARATION = 0, 1, 2, 3, 4, 5, 6, 7
C_REPULSION, C_FLOOR, C_TOLERANCE, C_GAIN, C_MU, C_RHO, C_CONTACT, C_MAX_WEIGHT = (
    8, 9, 10, 11, 12, 13, 14, 15)
C_HARD_REG = 16
C_ROWS_HEAD = 4
"""Rows of C before the joints: settings, W_0, lower, upper."""

# W row 0
W_MODE, W_MIN_D, W_CLOSEST, W_ACTIVE, W_ENFORCED, W_VIOLATION, W_CONTACT, W_PIVOTS = range(8)
MODE_FREE, MODE_NULL_SPACE, MODE_PRIMARY = 0, 1, 2

_OVER_TOL = 1e-12
_SOLVE_TINY = 1e-300


def safe_work_shape(n: int, n_joints_all: int, n_geoms: int, n_pairs: int, max_pairs: int
                    ) -> tuple[int, int]:
    """Shape of W (see :func:`_views`)."""
    mr = max_pairs + 2 * n
    rows = 3 + n_joints_all + n_geoms + n_pairs + 2 + max_pairs + 3 + mr + mr + 2 * n + 6 + mr
    return rows, max(FRAME_WIDTH, n_joints_all, mr + 1)


@inline_kernel
def _views(W, n, J, G, P, k):
    mr = k + 2 * n
    qfull = W[1, :J]
    bp = W[2, :SCRATCH_SIZE]
    o = 3
    frames = W[o:o + J, :FRAME_WIDTH]
    o += J
    ends = W[o:o + G, :10]
    o += G
    out = W[o:o + P, :11]
    o += P
    near_d = W[o, :k]
    near_i = W[o + 1, :k]
    o += 2
    A = W[o:o + k, :n]
    o += k
    c = W[o, :mr]
    frep = W[o + 1, :n]
    rate = W[o + 2, :k]
    o += 3
    Gm = W[o:o + mr, :n]
    o += mr
    M = W[o:o + mr, :mr]
    o += mr
    Hinv = W[o:o + n, :n]
    o += n
    HG = W[o:o + n, :mr]
    o += n
    h = W[o, :mr]
    qv = W[o + 1, :mr]
    lam = W[o + 2, :mr]
    wv = W[o + 3, :mr]
    u0 = W[o + 4, :n]
    act = W[o + 5, :mr]
    o += 6
    S = W[o:o + mr, :mr + 1]  # the active rows' system, eliminated in place
    return (qfull, bp, frames, ends, out, near_d, near_i, A, c, frep, rate, Gm, M, Hinv, HG, h,
            qv, lam, wv, u0, act, S)


@kernel
def _solve_active(M, qv, act, lam, S, mr):
    """lam[active] = -M[A, A]^-1 qv[A] (Gaussian elimination, partial pivoting); others 0."""
    na = 0
    for i in range(mr):
        lam[i] = 0.0
        if act[i] > 0.0:
            na += 1
    if na == 0:
        return
    # gather into S (na x na+1), the right-hand side in the last column
    r = 0
    for i in range(mr):
        if act[i] > 0.0:
            col = 0
            for j in range(mr):
                if act[j] > 0.0:
                    S[r, col] = M[i, j]
                    col += 1
            S[r, na] = -qv[i]
            r += 1
    for col in range(na):
        piv = col
        best = abs(S[col, col])
        for rr in range(col + 1, na):
            if abs(S[rr, col]) > best:
                best = abs(S[rr, col])
                piv = rr
        if piv != col:
            for j in range(col, na + 1):
                tmp = S[col, j]
                S[col, j] = S[piv, j]
                S[piv, j] = tmp
        d = S[col, col]
        if abs(d) < _SOLVE_TINY:
            d = _SOLVE_TINY
        for rr in range(col + 1, na):
            f = S[rr, col] / d
            if f != 0.0:
                for j in range(col, na + 1):
                    S[rr, j] -= f * S[col, j]
    for col in range(na - 1, -1, -1):
        s = S[col, na]
        for j in range(col + 1, na):
            s -= S[col, j] * S[j, na]
        d = S[col, col]
        S[col, na] = s / (d if abs(d) >= _SOLVE_TINY else _SOLVE_TINY)
    r = 0
    for i in range(mr):
        if act[i] > 0.0:
            lam[i] = S[r, na]
            r += 1


@kernel
def _avoidance_first(C, A, c, Jt, m, r, F, sw, lo, hi, k, n, Gm, h, M, Hinv, HG, qv, lam, wv,
                     u0, act, S, q_dot):
    """The priority-switched solve; q_dot out; returns (held, enforced, pivots)."""
    mu = C[0, C_MU]
    rho = C[0, C_RHO]
    hard = C[0, C_HARD_REG]
    mr = k + 2 * n
    for i in range(mr):
        for j in range(n):
            Gm[i, j] = 0.0
    for i in range(k):
        for j in range(n):
            Gm[i, j] = A[i, j] * sw[j]
        h[i] = c[i]
    for j in range(n):
        Gm[k + j, j] = sw[j]
        Gm[k + n + j, j] = -sw[j]
        h[k + j] = lo[j]
        h[k + n + j] = -hi[j]
    # H^-1 = (I - Ct^T (mu I + Ct Ct^T)^-1 Ct) / mu, Ct = Jt D (m <= 3 rows; Woodbury)
    for i in range(n):
        for j in range(n):
            Hinv[i, j] = (1.0 if i == j else 0.0) / mu
    if m > 0:
        # the m x m system in S[:m, :m], its inverse applied to Ct column by column
        for a in range(m):
            for b in range(m):
                s = mu if a == b else 0.0
                for j in range(n):
                    s += Jt[a, j] * sw[j] * Jt[b, j] * sw[j]
                S[a, b] = s
        # invert S[:m, :m] by Gauss-Jordan into S[:m, m:2m]
        for a in range(m):
            for b in range(m):
                S[a, m + b] = 1.0 if a == b else 0.0
        for col in range(m):
            piv = col
            for rr in range(col + 1, m):
                if abs(S[rr, col]) > abs(S[piv, col]):
                    piv = rr
            if piv != col:
                for j in range(2 * m):
                    tmp = S[col, j]
                    S[col, j] = S[piv, j]
                    S[piv, j] = tmp
            d = S[col, col]
            for j in range(2 * m):
                S[col, j] /= d
            for rr in range(m):
                if rr != col:
                    f = S[rr, col]
                    if f != 0.0:
                        for j in range(2 * m):
                            S[rr, j] -= f * S[col, j]
        for i in range(n):
            for j in range(n):
                s = 0.0
                for a in range(m):
                    for b in range(m):
                        s += Jt[a, i] * sw[i] * S[a, m + b] * Jt[b, j] * sw[j]
                Hinv[i, j] -= s / mu
    # u0 = H^-1 (Ct^T r + mu g), g = F / D
    for j in range(n):
        s = mu * F[j] / sw[j]
        for a in range(m):
            s += Jt[a, j] * sw[j] * r[a]
        wv[j] = s
    for i in range(n):
        s = 0.0
        for j in range(n):
            s += Hinv[i, j] * wv[j]
        u0[i] = s
    # HG = H^-1 G^T, M = G HG + E, qv = G u0 - h
    for i in range(n):
        for a in range(mr):
            s = 0.0
            for j in range(n):
                s += Hinv[i, j] * Gm[a, j]
            HG[i, a] = s
    for a in range(mr):
        s = 0.0
        for j in range(n):
            s += Gm[a, j] * u0[j]
        qv[a] = s - h[a]
        for b in range(mr):
            s = 0.0
            for j in range(n):
                s += Gm[a, j] * HG[j, b]
            M[a, b] = s
        M[a, a] += (1.0 / rho) if a < k else hard
        act[a] = 0.0
    tol = 1e-10
    pivots = 0
    for _ in range(8 * mr + 8):
        _solve_active(M, qv, act, lam, S, mr)
        bad = -1
        for a in range(mr):
            s = qv[a]
            for b in range(mr):
                s += M[a, b] * lam[b]
            wv[a] = s
            if bad < 0 and ((act[a] > 0.0 and lam[a] < -tol) or (act[a] == 0.0 and s < -tol)):
                bad = a
        if bad < 0:
            break
        act[bad] = 0.0 if act[bad] > 0.0 else 1.0
        pivots += 1
    enforced = 0
    held = 0
    for a in range(mr):
        if lam[a] < 0.0:
            lam[a] = 0.0
        if lam[a] > 0.0:
            if a < k:
                enforced += 1
            else:
                held += 1
    for i in range(n):
        s = u0[i]
        for a in range(mr):
            s += HG[i, a] * lam[a]
        v = sw[i] * s
        q_dot[i] = min(max(v, lo[i]), hi[i])
    return held, enforced, pivots


@kernel
def _weights_all_one(C, q, sw_out, n):
    """sw_out = 1 / sqrt(W_0 w(q)); returns True when every range weight w is exactly 1."""
    gain = C[0, C_GAIN]
    cap = C[0, C_MAX_WEIGHT]
    all_one = True
    for j in range(n):
        w = 1.0
        if gain != 0.0:
            lo = C[2, j]
            hi = C[3, j]
            r24 = 0.25 * (hi - lo) * (hi - lo)
            den = ((hi - q[j]) * (q[j] - lo)) ** 2
            if den < 1e-300:
                den = 1e-300
            w = min(1.0 + gain * abs(r24 * (2.0 * q[j] - hi - lo) / den), cap)
        if w != 1.0:
            all_one = False
        sw_out[j] = 1.0 / math.sqrt(C[1, j] * w)
    return all_one


@kernel
def safe_cycle(params, work, C, pairs, W, q, p, p_dot, q_leader, q_dot_leader, q_dot):
    """Write q_dot (n,), the pointing outputs (work[0]) and the avoidance outputs (W[0]);
    returns the status code. q_leader, q_dot_leader: the leader's joints and speeds (any
    array of length >= 1 without a leader)."""
    n = q.shape[0]
    params = borrowed(params)
    C = borrowed(C)
    W = borrowed(W)
    J = int(C[0, C_J])
    G = int(C[0, C_G])
    nl = int(C[0, C_NL])
    kmax = int(C[0, C_MAX_PAIRS])
    P = pairs.shape[0]
    joints = C[C_ROWS_HEAD:C_ROWS_HEAD + J]
    geoms = C[C_ROWS_HEAD + J:C_ROWS_HEAD + J + G]
    (qfull, bp, frames, ends, out, near_d, near_i, A, c, frep, rate, Gm, M, Hinv, HG, h, qv,
     lam, wv, u0, act, S) = _views(W, n, J, G, P, kmax)
    (x, R, Jc, Rj, pj, aj, y, u, dy_dq, dy_dp, psi, Jt, TJ, r, F, lo, hi, sw, q_fixed,
     Jd, J0, Js, V, sig, tmp, tmp2) = views(work, n)
    influence = C[0, C_INFLUENCE]
    for j in range(n):
        qfull[j] = q[j]
    for j in range(nl):
        qfull[n + j] = q_leader[j]
    best = cell_distances_into(joints, geoms, pairs, qfull, frames, ends, out, bp, influence)
    out0 = W[0]
    out0[W_MIN_D] = out[best, 0] if best >= 0 else math.inf
    out0[W_CLOSEST] = best
    # the near pairs, closest first (ties: the lower index first), at most kmax
    k = 0
    for i in range(P):
        d = out[i, 0]
        if out[i, 10] == 0.0 or not d < influence:
            continue
        if k == kmax and d >= near_d[k - 1]:
            continue
        pos = k if k < kmax else kmax - 1
        while pos > 0 and near_d[pos - 1] > d:
            if pos < kmax:
                near_d[pos] = near_d[pos - 1]
                near_i[pos] = near_i[pos - 1]
            pos -= 1
        near_d[pos] = d
        near_i[pos] = i
        if k < kmax:
            k += 1
    contact = False
    for a in range(k):
        rate[a] = pair_rate_into(joints, geoms, pairs, frames, out, int(near_i[a]), n,
                                 q_dot_leader, A[a])
        if near_d[a] <= C[0, C_CONTACT]:
            contact = True
    all_one = _weights_all_one(C, q, frep, n)  # frep: 1/sqrt(W_0 w) for now
    out0[W_ACTIVE] = k
    out0[W_CONTACT] = 1.0 if contact else 0.0
    out0[W_ENFORCED] = 0.0
    out0[W_VIOLATION] = 0.0
    out0[W_PIVOTS] = 0.0
    if k == 0 and all_one:
        out0[W_MODE] = MODE_FREE
        return control_cycle(params, work, q, p, p_dot, q_dot)
    out0[W_MODE] = MODE_NULL_SPACE
    T = params[S_PERIOD]
    for j in range(n):
        sw[j] = frep[j]
        q_fixed[j] = 0.0
        lo[j] = min((params[V0 + VEC_LOWER * n + j] - q[j]) / T, 0.0)
        hi[j] = max((params[V0 + VEC_UPPER * n + j] - q[j]) / T, 0.0)
    # line of sight and task
    camera_state_into(params, q, x, R, Jc, Rj, pj, aj)
    dist = distance_m(x, p)
    status = STATUS_OK
    m = 0
    angle = math.nan
    if not dist >= params[S_MIN_DISTANCE]:
        status = STATUS_TARGET_AT_CAMERA
    else:
        line_of_sight_into(x, R, Jc, p, dist, y, u, dy_dq, dy_dp)
        angle = pointing_angle_rad(y)
        m = task_terms_into(int(params[H_TASK]), params[S_TASK_EPS], R, Jc, dist, u, y, dy_dq,
                            dy_dp, psi, Jt, TJ)
        if m < 0:
            status = STATUS_TASK_UNDEFINED
            m = 0
    has_task = status == STATUS_OK
    # F = F_rep + F_objectives
    s_inf = influence
    s_safe = C[0, C_SAFETY]
    eps2 = C[0, C_FLOOR] * C[0, C_FLOOR]
    for j in range(n):
        frep[j] = 0.0
    for a in range(k):
        d = near_d[a]
        xr = min((s_inf - d) / (s_inf - s_safe), 1.0)
        v = C[0, C_REPULSION] * xr * xr if d < s_inf else 0.0
        if v > 0.0:
            nn = 0.0
            for j in range(n):
                nn += A[a, j] * A[a, j]
            f = v / (nn + eps2)
            for j in range(n):
                frep[j] += A[a, j] * f
        gap = s_inf - d
        b = -math.inf if gap <= 0.0 else min(-C[0, C_DAMPER] * (d - s_safe) / gap,
                                              C[0, C_SEPARATION])
        c[a] = b - rate[a]
    if has_task:
        gain = params[S_GAIN]
        for i in range(m):
            r[i] = -gain * psi[i] - (TJ[i, 0] * p_dot[0] + TJ[i, 1] * p_dot[1]
                                     + TJ[i, 2] * p_dot[2])
        if null_space_force_into(params, q, R, Jc, dist, u, F):
            for j in range(n):
                frep[j] += F[j]
    # F lives in frep from here
    damped = False
    scale = 1.0
    held = 0
    if has_task:
        res = tmp
        jtf = tmp2
        settled = False
        for _ in range(n + 1):
            lam_d = weighted_pseudoinverse_into(Jt, m, sw, params[S_DAMPING_MAX],
                                                params[S_DAMPING_THRESHOLD], params[S_RANK_RTOL],
                                                params[S_GRAM_RTOL], Jd, J0, Js, V, sig)
            damped = lam_d > 0.0
            for i in range(m):
                s = 0.0
                f = 0.0
                for j in range(n):
                    s += Jt[i, j] * q_fixed[j]
                    if sw[j] > 0.0:
                        f += Jt[i, j] * frep[j]
                res[i] = r[i] - s
                jtf[i] = f
            worst = 0
            over_max = -math.inf
            for j in range(n):
                v = q_fixed[j]
                for i in range(m):
                    v += Jd[i, j] * res[i]
                free_f = frep[j] if sw[j] > 0.0 else 0.0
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
        if not settled:
            for j in range(n):
                q_dot[j] = min(max(q_dot[j], lo[j]), hi[j])
        for j in range(n):
            if sw[j] == 0.0:
                held += 1
    else:
        for j in range(n):
            q_dot[j] = min(max(frep[j], lo[j]), hi[j]) if k > 0 else 0.0
    if has_task or k > 0:
        ratio = 0.0
        for j in range(n):
            ratio = max(ratio, abs(q_dot[j]) / params[V0 + VEC_SPEED_LIMIT * n + j])
        scale = 1.0 / ratio if ratio > 1.0 else 1.0
        if scale < 1.0:
            for j in range(n):
                q_dot[j] = q_dot[j] * scale
    # the damper bounds
    worst_slack = math.inf
    for a in range(k):
        s = -c[a]
        for j in range(n):
            s += A[a, j] * q_dot[j]
        worst_slack = min(worst_slack, s)
    if k > 0 and worst_slack < -C[0, C_TOLERANCE]:
        out0[W_MODE] = MODE_PRIMARY
        _weights_all_one(C, q, sw, n)  # the full weights again (the hold zeroed some)
        for j in range(n):
            v = params[V0 + VEC_SPEED_LIMIT * n + j]
            lo[j] = max(lo[j], -v)
            hi[j] = min(hi[j], v)
        held, enforced, pivots = _avoidance_first(C, A, c, Jt, m if has_task else 0, r, frep,
                                                  sw, lo, hi, k, n, Gm, h, M, Hinv, HG, qv, lam,
                                                  wv, u0, act, S, q_dot)
        out0[W_ENFORCED] = enforced
        out0[W_PIVOTS] = pivots
        scale = 1.0
        damped = False
        worst_slack = math.inf
        for a in range(k):
            s = -c[a]
            for j in range(n):
                s += A[a, j] * q_dot[j]
            worst_slack = min(worst_slack, s)
    out0[W_VIOLATION] = max(0.0, -worst_slack) if k > 0 else 0.0
    if status == STATUS_OK and damped:
        status = STATUS_DAMPED
    w0 = work[0]
    w0[OUT_STATUS] = status
    w0[OUT_ANGLE] = angle
    w0[OUT_DISTANCE] = dist
    w0[OUT_SCALE] = scale
    w0[OUT_AT_LIMIT] = held
    w0[OUT_M] = m
    for i in range(m):
        w0[OUT_ERROR + i] = psi[i]
    return status
