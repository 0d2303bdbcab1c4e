"""Compiled weighted, damped pseudoinverse: :mod:`stereotrack.pseudoinverse` step by step.

With D = W^-1/2 (``sw``, 0 for a held joint) and Js = Jt D (m x n, m <= 3):

* m = 2 and sigma_min > GRAM_RTOL sqrt(tr(G)/2): the 2x2 Gram matrix G = Js Js^T in closed
  form, its smallest eigenvalue for sigma_min, J0+ = D Js^T G^-1 and, when damping engages,
  Jd+ = D Js^T (G + lambda^2 I)^-1.
* otherwise (m = 3, eq 9, or a 2-row Js near rank one): the SVD Js = V Sigma U~^T by one-sided
  Jacobi rotations of the rows of Js (accurate small singular values, so the rank
  decision sigma > RANK_RTOL sigma_max is the reference's), then
  J0+ = D sum_kept u~_k v_k^T / sigma_k and Jd+ = D sum_k u~_k v_k^T sigma_k / (sigma_k^2 +
  lambda^2).

Damping: lambda^2 = lambda_max^2 (1 - (sigma_min / threshold)^2) when sigma_min < threshold
(sigma_min the smallest kept singular value for m > 2). Returns lambda (0: no damping).
"""

from __future__ import annotations

import math

from stereotrack.fast.jit import kernel

__all__ = ["weighted_pseudoinverse_into"]

_JACOBI_TOL = 1e-15
_JACOBI_SWEEPS = 60


@kernel
def _jacobi_svd(Js, m, V, sig):
    """Orthogonalize the m rows of Js (m x n) in place; V (m x m) the rotations, sig the norms."""
    n = Js.shape[1]
    for i in range(m):
        for k in range(m):
            V[i, k] = 1.0 if i == k else 0.0
    for _ in range(_JACOBI_SWEEPS):
        rotated = False
        for i in range(m - 1):
            for k in range(i + 1, m):
                alpha = 0.0
                beta = 0.0
                gamma = 0.0
                for c in range(n):
                    alpha += Js[i, c] * Js[i, c]
                    beta += Js[k, c] * Js[k, c]
                    gamma += Js[i, c] * Js[k, c]
                if gamma == 0.0 or abs(gamma) <= _JACOBI_TOL * math.sqrt(alpha * beta):
                    continue
                rotated = True
                zeta = (beta - alpha) / (2.0 * gamma)
                if abs(zeta) > 1e150:
                    t = 0.5 / zeta
                else:
                    t = math.copysign(1.0, zeta) / (abs(zeta) + math.sqrt(1.0 + zeta * zeta))
                cs = 1.0 / math.sqrt(1.0 + t * t)
                sn = cs * t
                for c in range(n):
                    ai = Js[i, c]
                    ak = Js[k, c]
                    Js[i, c] = cs * ai - sn * ak
                    Js[k, c] = sn * ai + cs * ak
                for r in range(m):
                    vi = V[r, i]
                    vk = V[r, k]
                    V[r, i] = cs * vi - sn * vk
                    V[r, k] = sn * vi + cs * vk
        if not rotated:
            break
    for k in range(m):
        s2 = 0.0
        for c in range(n):
            s2 += Js[k, c] * Js[k, c]
        sig[k] = math.sqrt(s2)


@kernel
def _damping2(sigma_min, damping_max, threshold):
    if threshold > 0.0 and sigma_min < threshold:
        ratio = sigma_min / threshold
        return damping_max * damping_max * (1.0 - ratio * ratio)
    return 0.0


@kernel
def weighted_pseudoinverse_into(Jt, m, sw, damping_max, threshold, rtol, gram_rtol, Jd, J0, Js,
                                V, sig):
    """Jd (damped) and J0 (undamped) J+ of Jt[:m] for D = sw, both transposed (m x n).

    Returns lambda (0: no damping). Js, V, sig: scratch.
    """
    n = sw.shape[0]
    for i in range(m):
        for j in range(n):
            Js[i, j] = Jt[i, j] * sw[j]
    if m == 2:
        g11 = 0.0
        g12 = 0.0
        g22 = 0.0
        for j in range(n):
            g11 += Js[0, j] * Js[0, j]
            g12 += Js[0, j] * Js[1, j]
            g22 += Js[1, j] * Js[1, j]
        half_tr = 0.5 * (g11 + g22)
        det = g11 * g22 - g12 * g12
        lam_min = half_tr - math.sqrt(max(half_tr * half_tr - det, 0.0))
        sigma_min = math.sqrt(max(lam_min, 0.0))
        if sigma_min > gram_rtol * math.sqrt(max(half_tr, 1e-300)) and det > 0.0:
            lam2 = _damping2(sigma_min, damping_max, threshold)
            i00 = g22 / det
            i01 = -g12 / det
            i11 = g11 / det
            for j in range(n):
                J0[0, j] = sw[j] * (Js[0, j] * i00 + Js[1, j] * i01)
                J0[1, j] = sw[j] * (Js[0, j] * i01 + Js[1, j] * i11)
            if lam2 > 0.0:
                a = g11 + lam2
                dd = g22 + lam2
                det_d = a * dd - g12 * g12
                d00 = dd / det_d
                d01 = -g12 / det_d
                d11 = a / det_d
                for j in range(n):
                    Jd[0, j] = sw[j] * (Js[0, j] * d00 + Js[1, j] * d01)
                    Jd[1, j] = sw[j] * (Js[0, j] * d01 + Js[1, j] * d11)
            else:
                for j in range(n):
                    Jd[0, j] = J0[0, j]
                    Jd[1, j] = J0[1, j]
            return math.sqrt(lam2)
    _jacobi_svd(Js, m, V, sig)
    s_max = 0.0
    s_low = math.inf
    for k in range(m):
        s_max = max(s_max, sig[k])
        s_low = min(s_low, sig[k])
    keep_above = rtol * max(s_max, 1e-300)
    sigma_min = s_low
    if m > 2:
        sigma_min = 0.0
        found = False
        for k in range(m):
            if sig[k] > keep_above and (not found or sig[k] < sigma_min):
                sigma_min = sig[k]
                found = True
    lam2 = _damping2(sigma_min, damping_max, threshold)
    for i in range(m):
        for j in range(n):
            z0 = 0.0
            zd = 0.0
            for k in range(m):
                s = sig[k]
                # row k of Js is s_k u~_k^T: u~_k v_k^T / s_k = Js[k] v_k^T / s_k^2
                if s > keep_above:
                    z0 += Js[k, j] * V[i, k] / (s * s)
                if lam2 > 0.0:
                    zd += Js[k, j] * V[i, k] / (s * s + lam2)
            J0[i, j] = sw[j] * z0
            Jd[i, j] = sw[j] * (zd if lam2 > 0.0 else z0)
    return math.sqrt(lam2)
