"""Closed-form distances of a capsule to a capsule, a half-space and a box (compiled).

A capsule is the set of points within r of the segment p0-p1 (p0 = p1: a sphere). Every
distance below is the distance between the capsule's segment and the other shape, less the
radii (signed: negative is a penetration depth), with the witness points and the unit normal
n pointing from the other shape to the capsule (the direction that opens the gap).

Segment-segment (Ericson, Real-Time Collision Detection 5.1.9): with d1 = p1 - p0,
d2 = q1 - q0, w = p0 - q0, a = d1.d1, e = d2.d2, b = d1.d2, c = d1.w, f = d2.w, the closest
points p0 + s d1, q0 + t d2 minimize |w + s d1 - t d2|^2 over [0, 1]^2:

    s = clamp((b f - c e) / (a e - b^2)),  t = (b s + f) / e,
    t < 0: t = 0, s = clamp(-c / a);  t > 1: t = 1, s = clamp((b - c) / a)

Degenerate cases: a zero-length segment (a or e <= ``EPS_LENGTH2``) is its point (s or t = 0,
the other from the point's projection); near-parallel segments (a e - b^2 <= ``EPS_PARALLEL``
a e, the angle below ~1e-7 rad) take s = 0 and t from it, then s again from t: a pair of
closest points (not unique there; the distance is). Segments that cross (distance 0) have no
normal of their own: n is the direction between the segments' midpoints, world +z if those
coincide too.

Segment-half-space {x : n_h . x <= o} (solid): the endpoint deeper along -n_h (the first on a
tie): d = n_h . p - o - r, n = n_h.

Segment-box (centre c, rotation R, half sides h): in box coordinates x(t) = R^T (p0 + t d1 - c),
the squared distance of a point to the box is sum_k max(|x_k| - h_k, 0)^2, a convex function of
t that is one quadratic between the values of t where some x_k(t) crosses +-h_k (at most six
breakpoints); its minimum is the least of the quadratics' minima on their intervals (exact, no
iteration). A segment that enters the box has distance -r minus its depth, taken here as the
least translation along a face normal that moves the whole segment out: this is the exact
penetration depth when one face is nearest (every case the cell's objects meet in use) and an
upper bound of it otherwise (coal's EPA then reports at most as deep).
"""

from __future__ import annotations

import math

from stereotrack.fast.jit import inline_kernel, kernel

__all__ = [
    "EPS_LENGTH2",
    "EPS_PARALLEL",
    "capsule_box_into",
    "capsule_capsule_into",
    "capsule_halfspace_into",
    "segment_parameters",
]

EPS_LENGTH2 = 1e-24
"""m^2: a segment shorter than 1e-12 m is a point."""
EPS_PARALLEL = 1e-14
"""Relative a e - b^2 below which two segments count as parallel."""


@inline_kernel
def _clamp01(x):
    return 0.0 if x < 0.0 else (1.0 if x > 1.0 else x)


@inline_kernel
def segment_parameters(p0, p1, q0, q1):
    """(s, t) of the closest points p0 + s (p1 - p0), q0 + t (q1 - q0) (module docstring)."""
    d10 = p1[0] - p0[0]
    d11 = p1[1] - p0[1]
    d12 = p1[2] - p0[2]
    d20 = q1[0] - q0[0]
    d21 = q1[1] - q0[1]
    d22 = q1[2] - q0[2]
    w0 = p0[0] - q0[0]
    w1 = p0[1] - q0[1]
    w2 = p0[2] - q0[2]
    a = d10 * d10 + d11 * d11 + d12 * d12
    e = d20 * d20 + d21 * d21 + d22 * d22
    f = d20 * w0 + d21 * w1 + d22 * w2
    if a <= EPS_LENGTH2 and e <= EPS_LENGTH2:
        return 0.0, 0.0
    if a <= EPS_LENGTH2:
        return 0.0, _clamp01(f / e)
    c = d10 * w0 + d11 * w1 + d12 * w2
    if e <= EPS_LENGTH2:
        return _clamp01(-c / a), 0.0
    b = d10 * d20 + d11 * d21 + d12 * d22
    denom = a * e - b * b
    s = _clamp01((b * f - c * e) / denom) if denom > EPS_PARALLEL * a * e else 0.0
    t = (b * s + f) / e
    if t < 0.0:
        t = 0.0
        s = _clamp01(-c / a)
    elif t > 1.0:
        t = 1.0
        s = _clamp01((b - c) / a)
    return s, t


@inline_kernel
def _write(out, d, a0, a1, a2, b0, b1, b2, n0, n1, n2):
    """out[0] = d, out[1:4] = a (capsule side), out[4:7] = b (other side), out[7:10] = n."""
    out[0] = d
    out[1] = a0
    out[2] = a1
    out[3] = a2
    out[4] = b0
    out[5] = b1
    out[6] = b2
    out[7] = n0
    out[8] = n1
    out[9] = n2


@kernel
def capsule_capsule_into(p0, p1, ra, q0, q1, rb, out):
    """Capsule (p0, p1, ra) against capsule (q0, q1, rb): out as :func:`_write`; returns d."""
    s, t = segment_parameters(p0, p1, q0, q1)
    c0 = p0[0] + s * (p1[0] - p0[0])
    c1 = p0[1] + s * (p1[1] - p0[1])
    c2 = p0[2] + s * (p1[2] - p0[2])
    e0 = q0[0] + t * (q1[0] - q0[0])
    e1 = q0[1] + t * (q1[1] - q0[1])
    e2 = q0[2] + t * (q1[2] - q0[2])
    g0 = c0 - e0
    g1 = c1 - e1
    g2 = c2 - e2
    norm = math.sqrt(g0 * g0 + g1 * g1 + g2 * g2)
    if norm > 0.0:
        n0, n1, n2 = g0 / norm, g1 / norm, g2 / norm
    else:  # crossing segments: between the midpoints, else +z
        g0 = 0.5 * (p0[0] + p1[0] - q0[0] - q1[0])
        g1 = 0.5 * (p0[1] + p1[1] - q0[1] - q1[1])
        g2 = 0.5 * (p0[2] + p1[2] - q0[2] - q1[2])
        m = math.sqrt(g0 * g0 + g1 * g1 + g2 * g2)
        if m > 1e-9:
            n0, n1, n2 = g0 / m, g1 / m, g2 / m
        else:
            n0, n1, n2 = 0.0, 0.0, 1.0
    d = norm - ra - rb
    _write(out, d, c0 - ra * n0, c1 - ra * n1, c2 - ra * n2,
           e0 + rb * n0, e1 + rb * n1, e2 + rb * n2, n0, n1, n2)
    return d


@kernel
def capsule_halfspace_into(p0, p1, r, normal, offset, out):
    """Capsule against the half-space normal . x <= offset (solid); returns d."""
    h0 = normal[0] * p0[0] + normal[1] * p0[1] + normal[2] * p0[2] - offset
    h1 = normal[0] * p1[0] + normal[1] * p1[1] + normal[2] * p1[2] - offset
    if h1 < h0:
        h = h1
        c0, c1, c2 = p1[0], p1[1], p1[2]
    else:
        h = h0
        c0, c1, c2 = p0[0], p0[1], p0[2]
    n0, n1, n2 = normal[0], normal[1], normal[2]
    d = h - r
    _write(out, d, c0 - r * n0, c1 - r * n1, c2 - r * n2,
           c0 - h * n0, c1 - h * n1, c2 - h * n2, n0, n1, n2)
    return d


@inline_kernel
def _box_sq(x0, x1, x2, d0, d1, d2, h0, h1, h2, t):
    """Squared distance of x + t d (box coordinates) to the box of half sides h."""
    total = 0.0
    for k in range(3):
        if k == 0:
            v, h = x0 + t * d0, h0
        elif k == 1:
            v, h = x1 + t * d1, h1
        else:
            v, h = x2 + t * d2, h2
        g = abs(v) - h
        if g > 0.0:
            total += g * g
    return total


@kernel
def capsule_box_into(p0, p1, r, center, R, half, out, bp):
    """Capsule against the box (centre, R_world_box (9,) row major, half sides); returns d.

    ``bp`` (8,) is scratch (the breakpoints).
    """
    # the segment in box coordinates
    w0 = p0[0] - center[0]
    w1 = p0[1] - center[1]
    w2 = p0[2] - center[2]
    v0 = p1[0] - p0[0]
    v1 = p1[1] - p0[1]
    v2 = p1[2] - p0[2]
    x0 = R[0] * w0 + R[3] * w1 + R[6] * w2
    x1 = R[1] * w0 + R[4] * w1 + R[7] * w2
    x2 = R[2] * w0 + R[5] * w1 + R[8] * w2
    d0 = R[0] * v0 + R[3] * v1 + R[6] * v2
    d1 = R[1] * v0 + R[4] * v1 + R[7] * v2
    d2 = R[2] * v0 + R[5] * v1 + R[8] * v2
    h0, h1, h2 = half[0], half[1], half[2]
    # breakpoints in (0, 1), sorted (insertion sort of at most 6 values)
    bp[0] = 0.0
    bp[1] = 1.0
    nb = 2
    for k in range(3):
        xk = x0 if k == 0 else (x1 if k == 1 else x2)
        dk = d0 if k == 0 else (d1 if k == 1 else d2)
        hk = h0 if k == 0 else (h1 if k == 1 else h2)
        if dk != 0.0:
            for sgn in (-1.0, 1.0):
                tb = (sgn * hk - xk) / dk
                if 0.0 < tb < 1.0:
                    bp[nb] = tb
                    nb += 1
    for i in range(1, nb):
        v = bp[i]
        j = i - 1
        while j >= 0 and bp[j] > v:
            bp[j + 1] = bp[j]
            j -= 1
        bp[j + 1] = v
    best_t = 0.0
    best = _box_sq(x0, x1, x2, d0, d1, d2, h0, h1, h2, 0.0)
    for i in range(nb - 1):
        ta = bp[i]
        tb = bp[i + 1]
        tm = 0.5 * (ta + tb)
        num = 0.0
        den = 0.0
        for k in range(3):
            xk = x0 if k == 0 else (x1 if k == 1 else x2)
            dk = d0 if k == 0 else (d1 if k == 1 else d2)
            hk = h0 if k == 0 else (h1 if k == 1 else h2)
            v = xk + tm * dk
            if v > hk:
                num += dk * (hk - xk)
                den += dk * dk
            elif v < -hk:
                num += dk * (-hk - xk)
                den += dk * dk
        t = tm if den == 0.0 else min(max(num / den, ta), tb)
        for cand in (t, tb):
            val = _box_sq(x0, x1, x2, d0, d1, d2, h0, h1, h2, cand)
            if val < best:
                best = val
                best_t = cand
    # closest points in box coordinates
    s0 = x0 + best_t * d0
    s1 = x1 + best_t * d1
    s2 = x2 + best_t * d2
    if best > 0.0:
        c0 = min(max(s0, -h0), h0)
        c1 = min(max(s1, -h1), h1)
        c2 = min(max(s2, -h2), h2)
        g0, g1, g2 = s0 - c0, s1 - c1, s2 - c2
        dist = math.sqrt(g0 * g0 + g1 * g1 + g2 * g2)
        l0, l1, l2 = g0 / dist, g1 / dist, g2 / dist
        depth = -dist
        e0, e1, e2 = s0, s1, s2
    else:  # the segment enters the box: least face-normal translation moving it out
        depth = math.inf
        l0 = l1 = l2 = 0.0
        e0, e1, e2 = s0, s1, s2
        for k in range(3):
            xa = x0 if k == 0 else (x1 if k == 1 else x2)
            dk = d0 if k == 0 else (d1 if k == 1 else d2)
            hk = h0 if k == 0 else (h1 if k == 1 else h2)
            xb = xa + dk
            for sgn in (-1.0, 1.0):
                low = min(sgn * xa, sgn * xb)  # the endpoint deepest behind face sgn e_k
                pen = hk - low
                if pen < depth:
                    depth = pen
                    l0 = sgn if k == 0 else 0.0
                    l1 = sgn if k == 1 else 0.0
                    l2 = sgn if k == 2 else 0.0
                    t_deep = 0.0 if sgn * xa <= sgn * xb else 1.0
                    e0 = x0 + t_deep * d0
                    e1 = x1 + t_deep * d1
                    e2 = x2 + t_deep * d2
        c0 = e0 + l0 * depth
        c1 = e1 + l1 * depth
        c2 = e2 + l2 * depth
    # back to the world
    n0 = R[0] * l0 + R[1] * l1 + R[2] * l2
    n1 = R[3] * l0 + R[4] * l1 + R[5] * l2
    n2 = R[6] * l0 + R[7] * l1 + R[8] * l2
    a0 = center[0] + R[0] * e0 + R[1] * e1 + R[2] * e2 - r * n0
    a1 = center[1] + R[3] * e0 + R[4] * e1 + R[5] * e2 - r * n1
    a2 = center[2] + R[6] * e0 + R[7] * e1 + R[8] * e2 - r * n2
    b0 = center[0] + R[0] * c0 + R[1] * c1 + R[2] * c2
    b1 = center[1] + R[3] * c0 + R[4] * c1 + R[5] * c2
    b2 = center[2] + R[6] * c0 + R[7] * c1 + R[8] * c2
    d = -depth - r
    _write(out, d, a0, a1, a2, b0, b1, b2, n0, n1, n2)
    return d
