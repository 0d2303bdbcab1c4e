"""A small least-squares problem under linear inequalities: the priority-switched solve.

    minimize    1/2 |C u - r|^2 + mu/2 |u - g|^2 + rho/2 |s|^2
    subject to  G_i u + s_i >= h_i   (soft rows: a slack s_i, penalized by rho)
                G_j u       >= h_j   (hard rows)

(u: n unknowns; C: the task rows, may be empty; g: the preferred u where the task leaves it
free; mu > 0 makes the problem strictly convex). Its dual is a linear complementarity problem
in the multipliers lambda >= 0 of the rows:

    u(lambda) = u0 + H^-1 G^T lambda,   H = C^T C + mu I,   u0 = H^-1 (C^T r + mu g)
    w = q + M lambda >= 0,  lambda >= 0,  w . lambda = 0,
    q = G u0 - h,   M = G H^-1 G^T + E,   E = diag(1/rho on the soft rows, ~0 on the hard rows)

(H^-1 by Woodbury's identity, C having at most a few rows), solved exactly by Murty's
principal pivoting with the least-index rule (flip the first row whose lambda < 0 or w < 0,
solve the active rows' equations again), which terminates on any positive definite M. M is
positive definite when the hard rows are linearly independent (the joint bounds here: one joint
each); the soft rows may be dependent or conflicting (their 1/rho makes M_AA definite), so the
problem always has a solution: soft rows are met exactly when they can be, and in the
least-squares sense (a slack) when they cannot.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from stereotrack.errors import InvalidInputError

__all__ = ["HARD_REGULARIZATION", "BoundedLeastSquares", "solve_bounded_least_squares"]

HARD_REGULARIZATION = 1e-12
"""Added to the hard rows' diagonal of M, so that dependent hard rows (a joint's lower and upper
bound, if a pivot ever took both) cannot make M_AA singular; a hard row may then be missed by
1e-12 times its multiplier."""


class BoundedLeastSquares(NamedTuple):
    u: np.ndarray
    """(n,) the solution."""
    multipliers: np.ndarray
    """(m,) lambda >= 0 of each row (0: the row is not binding)."""
    slack: np.ndarray
    """(m,) G u - h (negative only on soft rows that could not be met)."""
    pivots: int
    converged: bool


def _h_inverse(C: np.ndarray, mu: float, n: int) -> np.ndarray:
    """(C^T C + mu I)^-1 by Woodbury: (I - C^T (mu I + C C^T)^-1 C) / mu (C has 0-2 rows)."""
    m = C.shape[0]
    if m == 0:
        return np.eye(n) / mu
    G = C @ C.T + mu * np.eye(m)
    return (np.eye(n) - C.T @ _solve_small(G, C)) / mu


def _solve_small(A: np.ndarray, b: np.ndarray) -> np.ndarray:
    """A x = b; 1x1 and 2x2 in closed form (numpy's solver costs more than the work here)."""
    k = A.shape[0]
    if k == 1:
        return b / A[0, 0]
    if k == 2:
        det = A[0, 0] * A[1, 1] - A[0, 1] * A[1, 0]
        inv = np.array([[A[1, 1], -A[0, 1]], [-A[1, 0], A[0, 0]]]) / det
        return inv @ b
    return np.linalg.solve(A, b)


def solve_bounded_least_squares(
    C: np.ndarray,
    r: np.ndarray,
    g: np.ndarray,
    G: np.ndarray,
    h: np.ndarray,
    soft: np.ndarray,
    *,
    mu: float = 1e-3,
    rho: float = 1e6,
    tol: float = 1e-10,
) -> BoundedLeastSquares:
    """Solve the problem of the module docstring (C may have 0 rows, G may have 0 rows)."""
    n = g.shape[0]
    if not (mu > 0 and rho > 0):
        raise InvalidInputError("mu, rho", "positive weights", f"mu={mu}, rho={rho}")
    H_inv = _h_inverse(C, mu, n)
    u0 = H_inv @ (C.T @ r + mu * g)
    m = G.shape[0]
    if m == 0:
        return BoundedLeastSquares(u0, np.zeros(0), np.zeros(0), 0, True)
    HG = H_inv @ G.T
    M = G @ HG + np.diag(np.where(soft, 1.0 / rho, HARD_REGULARIZATION))
    q = G @ u0 - h
    active = np.zeros(m, dtype=bool)
    lam = np.zeros(m)
    pivots = 0
    converged = False
    for _ in range(8 * m + 8):
        lam[:] = 0.0
        if active.any():
            idx = np.flatnonzero(active)
            lam[idx] = _solve_small(M[np.ix_(idx, idx)], -q[idx])
        w = q + M @ lam
        bad = np.flatnonzero((active & (lam < -tol)) | (~active & (w < -tol)))
        if bad.size == 0:
            converged = True
            break
        active[bad[0]] = not active[bad[0]]
        pivots += 1
    lam = np.maximum(lam, 0.0)
    u = u0 + HG @ lam
    return BoundedLeastSquares(u, lam, G @ u - h, pivots, converged)
