"""Weighted, optionally damped pseudoinverse of the task Jacobian and its null-space projector.

For a task Jacobian Jt (m x n) and a diagonal joint weighting W (a larger weight makes a joint
move less), the weighted pseudoinverse (eq 6 with the metric W, Section V's fix for the roll)

    J+ = W^-1 Jt^T (Jt W^-1 Jt^T)^-1

minimizes q_dot^T W q_dot among the solutions of Jt q_dot = v. With D = W^(-1/2) and
Js = Jt D, J+ = D Js^T (Js Js^T)^-1 = D pinv(Js).

* m = 2 (the minimal tasks): the 2x2 Gram matrix G = Js Js^T is inverted in closed form while
  sigma_min > ``GRAM_RTOL`` * sqrt(tr(G)/2). G squares the condition number, so its smallest
  eigenvalue carries an absolute error of about eps * sigma_max^2 (sigma_min is then only known
  to about 1e-8 sigma_max); closer to rank one the SVD below is used instead.
* m > 2 (eq 9): a rank-revealing pseudoinverse from the SVD, singular values below
  ``RANK_RTOL`` * sigma_max dropped (rank <= 2 by construction).

Damping near a singular Jt (Nakamura & Hanafusa's variable damping): when the smallest
singular value sigma_min of Js falls below ``threshold``, J+ becomes D Js^T (G + lambda^2 I)^-1
with lambda^2 = lambda_max^2 (1 - (sigma_min / threshold)^2). It bounds the joint speeds at
the price of a task error along the weak direction: with damping on, Jt J+ has the
eigenvalue sigma^2/(sigma^2 + lambda^2) < 1 there, so that direction is tracked that much
slower. Away from the singularity (sigma_min >= threshold) it costs nothing.

The null-space projector N = I - J0+ Jt is always built from the undamped, rank-revealing J0+,
so null-space motion never disturbs the task wherever the task has full rank.

Joints can be taken out of the solution (``free`` mask, used for joints held at a limit): their
weight is set to infinity (D_i = 0), which zeroes their rows of J+ and their rows and columns of
N = (I - J0+ Jt) diag(free), so that Jt N = 0 still holds and a null-space force on a held joint
neither moves it nor leaks into the task.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

__all__ = ["GRAM_RTOL", "RANK_RTOL", "PseudoinverseResult", "weighted_pseudoinverse"]

RANK_RTOL = 1e-9
"""Relative tolerance below which a singular value counts as zero."""

GRAM_RTOL = 1e-4
"""Relative sigma_min below which a two-row Jt goes to the SVD instead of the 2x2 closed form."""


class PseudoinverseResult(NamedTuple):
    J_pinv: np.ndarray
    """(n, m), damped where damping engaged."""
    projector: np.ndarray
    """(n, n) (I - J0+ Jt) diag(free): restricted to the free joints (undamped)."""
    sigma_min: float
    """Smallest singular value of Jt W^-1/2 (m > 2: the smallest one kept, eq 9's rank 2)."""
    damping: float
    """lambda applied (0: none)."""


def _pinv_svd(Js: np.ndarray, lam2: float) -> tuple[np.ndarray, np.ndarray, float]:
    """(damped pinv, undamped rank-revealing pinv, sigma_min) of Js by SVD."""
    U, s, Vt = np.linalg.svd(Js, full_matrices=False)
    keep = s > RANK_RTOL * max(float(s[0]) if s.size else 0.0, 1e-300)
    s_inv = np.where(keep, 1.0 / np.where(keep, s, 1.0), 0.0)
    s_damped = s / (s * s + lam2) if lam2 > 0 else s_inv
    J0 = (Vt.T * s_inv) @ U.T
    Jd = (Vt.T * s_damped) @ U.T
    sigma_min = float(s[-1]) if keep.all() else 0.0
    return Jd, J0, sigma_min


def weighted_pseudoinverse(
    Jt: np.ndarray,
    sqrt_w_inv: np.ndarray,
    *,
    damping_max: float = 0.0,
    damping_threshold: float = 0.0,
) -> PseudoinverseResult:
    """J+ and N for ``Jt`` with D = ``sqrt_w_inv`` (W^-1/2 diagonal, 0 for a removed joint)."""
    m, n = Jt.shape
    Js = Jt * sqrt_w_inv
    free_mask = (sqrt_w_inv > 0).astype(float)
    free = np.diag(free_mask)
    Jt_free = Jt * free_mask  # N = (I - J0 Jt) diag(free): held joints' columns zeroed too
    if m == 2:
        g11 = float(Js[0] @ Js[0])
        g12 = float(Js[0] @ Js[1])
        g22 = float(Js[1] @ Js[1])
        half_tr = 0.5 * (g11 + g22)
        det = g11 * g22 - g12 * g12
        lam_min = half_tr - np.sqrt(max(half_tr * half_tr - det, 0.0))
        sigma_min = float(np.sqrt(max(lam_min, 0.0)))
        well_posed = sigma_min > GRAM_RTOL * np.sqrt(max(half_tr, 1e-300)) and det > 0.0
        if well_posed:
            lam2 = 0.0
            if damping_threshold > 0.0 and sigma_min < damping_threshold:
                lam2 = damping_max**2 * (1.0 - (sigma_min / damping_threshold) ** 2)
            inv0 = np.array([[g22, -g12], [-g12, g11]]) / det
            J0 = sqrt_w_inv[:, None] * (Js.T @ inv0)
            if lam2 > 0.0:
                a, d = g11 + lam2, g22 + lam2
                invd = np.array([[d, -g12], [-g12, a]]) / (a * d - g12 * g12)
                Jd = sqrt_w_inv[:, None] * (Js.T @ invd)
            else:
                Jd = J0
            return PseudoinverseResult(Jd, free - J0 @ Jt_free, sigma_min, float(np.sqrt(lam2)))
    lam2 = 0.0
    U_s = np.linalg.svd(Js, compute_uv=False)
    sigma_min = float(U_s[-1]) if U_s.size else 0.0
    if m > 2:  # eq 9: rank <= 2 by construction; judge damping on the last kept value
        kept = U_s[U_s > RANK_RTOL * max(float(U_s[0]), 1e-300)]
        sigma_min = float(kept[-1]) if kept.size else 0.0
    if damping_threshold > 0.0 and sigma_min < damping_threshold:
        lam2 = damping_max**2 * (1.0 - (sigma_min / damping_threshold) ** 2)
    Jd, J0, _ = _pinv_svd(Js, lam2)
    J0 = sqrt_w_inv[:, None] * J0
    Jd = sqrt_w_inv[:, None] * Jd
    return PseudoinverseResult(Jd, free - J0 @ Jt_free, sigma_min, float(np.sqrt(lam2)))
