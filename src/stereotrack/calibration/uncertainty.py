"""The calibration's uncertainty: the covariance of the least-squares solution from the
Jacobian J of the residuals r at the solution (residuals independent, of equal variance),

    Sigma_theta = s^2 (J^T J)^-1,    s^2 = r^T r / (m - n),

m residuals (two per corner), n = 12 parameters theta = [omega_X, delta_X, omega_Z, delta_Z]
(:mod:`stereotrack.calibration.transforms`: rotation vectors in rad in each transform's own
frame, translations in m in its parent's). The values the cell file holds (the leader's base
xyz, rpy in the world; the camera's xyz, rpy on tool0) are functions g(theta) of these; their
covariance is J_g Sigma_theta J_g^T (J_g by central differences; first order).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

__all__ = ["Uncertainty", "covariance", "propagate"]


@dataclass(frozen=True)
class Uncertainty:
    covariance: np.ndarray
    """(12, 12) of theta."""
    sigma_px: float
    """s: the residuals' standard deviation estimated from the fit."""
    dof: int
    """m - n."""

    @property
    def std(self) -> np.ndarray:
        """(12,) standard deviations of theta (rad, m)."""
        return np.sqrt(np.diag(self.covariance))

    def mahalanobis2(self, theta_error: np.ndarray) -> float:
        """e^T Sigma^-1 e of an error in theta (chi^2 with 12 degrees of freedom if the model
        holds)."""
        e = np.asarray(theta_error, dtype=float)
        return float(e @ np.linalg.solve(self.covariance, e))


def covariance(J: np.ndarray, r: np.ndarray) -> Uncertainty:
    m, n = J.shape
    dof = max(m - n, 1)
    s2 = float(r @ r) / dof
    JtJ_inv = np.linalg.pinv(J.T @ J)
    return Uncertainty(s2 * JtJ_inv, float(np.sqrt(s2)), dof)


def propagate(g: Callable[[np.ndarray], np.ndarray], cov: np.ndarray, step: float = 1e-7
              ) -> tuple[np.ndarray, np.ndarray]:
    """(g(0), covariance of g) for theta ~ (0, cov) (module docstring)."""
    g0 = np.asarray(g(np.zeros(cov.shape[0])), dtype=float)
    Jg = np.empty((g0.size, cov.shape[0]))
    for k in range(cov.shape[0]):
        e = np.zeros(cov.shape[0])
        e[k] = step
        Jg[:, k] = (np.asarray(g(e)) - np.asarray(g(-e))) / (2 * step)
    return g0, Jg @ cov @ Jg.T
