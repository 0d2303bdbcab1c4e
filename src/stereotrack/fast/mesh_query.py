"""The mesh surface's per-cycle query, compiled: closest point on one triangle, blended normal,
its derivative and the signed distance (:mod:`stereotrack.mesh_surface` is the specification:
``closest_point_on_triangle`` and ``MeshSurface.normal``'s reference path, tested equal).

``mesh_normal_kernel(x, a, b, c, A, n_a, out_d, out_dd, out_grad) -> s``: with the triangle
(a, b, c) that coal's BVH found closest to x, its blend map A (N(p) = n_a + A (p - a)), writes
d = -N/|N|, dd/dx = -(I - n n^T)/|N| A dc/dx and the gradient of s, and returns s.
"""

from __future__ import annotations

import numpy as np

from stereotrack.fast.jit import kernel

__all__ = ["mesh_normal_kernel"]


@kernel
def mesh_normal_kernel(x, a, b, c, A, n_a, out_d, out_dd, out_grad):  # noqa: ANN001, ANN201
    ab = b - a
    ac = c - a
    ap = x - a
    d1 = ab @ ap
    d2 = ac @ ap
    P = np.zeros((3, 3))
    p = a.copy()
    bp = x - b
    d3 = ab @ bp
    d4 = ac @ bp
    cp = x - c
    d5 = ab @ cp
    d6 = ac @ cp
    vc = d1 * d4 - d3 * d2
    vb = d5 * d2 - d1 * d6
    va = d3 * d6 - d5 * d4
    if d1 <= 0.0 and d2 <= 0.0:
        p = a.copy()
    elif d3 >= 0.0 and d4 <= d3:
        p = b.copy()
    elif vc <= 0.0 and d1 >= 0.0 and d3 <= 0.0:
        p = a + (d1 / (d1 - d3)) * ab
        P = np.outer(ab, ab) / (ab @ ab)
    elif d6 >= 0.0 and d5 <= d6:
        p = c.copy()
    elif vb <= 0.0 and d2 >= 0.0 and d6 <= 0.0:
        p = a + (d2 / (d2 - d6)) * ac
        P = np.outer(ac, ac) / (ac @ ac)
    elif va <= 0.0 and (d4 - d3) >= 0.0 and (d5 - d6) >= 0.0:
        bc = c - b
        p = b + ((d4 - d3) / ((d4 - d3) + (d5 - d6))) * bc
        P = np.outer(bc, bc) / (bc @ bc)
    else:
        denom = 1.0 / (va + vb + vc)
        p = a + ab * (vb * denom) + ac * (vc * denom)
        nf = np.cross(ab, ac)
        nf = nf / np.sqrt(nf @ nf)
        P = np.eye(3) - np.outer(nf, nf)
    N = n_a + A @ (p - a)
    length = np.sqrt(N @ N)
    n = N / length
    M = (np.eye(3) - np.outer(n, n)) @ A @ P / length
    for i in range(3):
        out_d[i] = -n[i]
        for j in range(3):
            out_dd[i, j] = -M[i, j]
    w = x - p
    r = np.sqrt(w @ w)
    sign = 1.0 if w @ n >= 0.0 else -1.0
    for i in range(3):
        out_grad[i] = sign * w[i] / r if r > 1e-12 else n[i]
    return sign * r
