"""The stereographic task with (y3 + 1)^-1 factored out, for use near the projection point.

Section VII of the paper: with E = (y3 + 1)^-1 E~ and Psi = (y3 + 1)^-1 Psi~ (eq 28), the
pseudoinverse law q_dot = Jt^+ (-Kp Psi) takes the same form in the factored quantities
(eq 29, 30), because the scalar cancels:

    Psi~ = 2 [y1, y2],     Jt~ = (y3 + 1) Jt,     (dPsi/dp)~ = (y3 + 1) dPsi/dp.

With A = (y3 + 1) dPsi/dy S(y)^2 (eq 31, times 2 because Psi carries the factor 2),

    A = 2 [[y1^2/(y3+1) - 1, y1 y2/(y3+1),     y1],
           [y1 y2/(y3+1),    y2^2/(y3+1) - 1,  y2]],

and (y3 + 1) dPsi/dy S(y) = [A_2; -A_1] (the structure of eq 21), so

    Jt~ = (1/|z|) A R^T Jv + [A_2; -A_1] R^T Jw,      (dPsi/dp)~ = -(1/|z|) A R^T.

Every entry is bounded: y1^2/(y3+1) = (1 - y3) cos^2(theta) for y = (sin phi cos theta,
sin phi sin theta, cos phi). It is evaluated as y1^2 (1 - y3)/(y1^2 + y2^2) when y3 < 0, which
avoids the cancellation in 1 + y3. At the projection point itself the limit depends on the
approach angle theta (eq 32); the code takes theta = 0 there. Psi~ = 0 at that point, so the
joint velocity is zero: an unstable equilibrium of the closed loop, left by any perturbation.

Note that ``jacobian`` is NOT dPsi~/dq: it is (y3 + 1) dPsi/dq, the matrix of eq 30. The joint
velocities, P term and null-space projector equal those of the plain task wherever both are
defined (as long as the controller's damping is off for both: its threshold compares the
singular values of Jt~, (y3 + 1) times those of Jt); Psi~ also vanishes at the projection point,
so this task is for control, not for judging alignment (use the angle error for that).
"""

from __future__ import annotations

from typing import ClassVar

import numpy as np

from stereotrack.line_of_sight import LineOfSight
from stereotrack.tasks.base import Task, TaskTerms

__all__ = ["StereographicFactoredTask", "factored_tangent_matrix"]


def factored_tangent_matrix(y: np.ndarray) -> np.ndarray:
    """A = (y3 + 1) dPsi/dy S(y)^2 of eq 31 (times 2), bounded everywhere on the sphere."""
    y1, y2, y3 = float(y[0]), float(y[1]), float(y[2])
    s = y1 * y1 + y2 * y2
    if y3 >= 0.0:
        c = 1.0 + y3
        a11, a12, a22 = y1 * y1 / c, y1 * y2 / c, y2 * y2 / c
    elif s > 0.0:
        k = (1.0 - y3) / s  # 1/(1 + y3) for a unit y, without cancellation
        a11, a12, a22 = y1 * y1 * k, y1 * y2 * k, y2 * y2 * k
    else:  # the projection point: the theta = 0 limit of eq 32
        a11, a12, a22 = 1.0 - y3, 0.0, 0.0
    return 2.0 * np.array([[a11 - 1.0, a12, y1], [a12, a22 - 1.0, y2]])


class StereographicFactoredTask(Task):
    name: ClassVar[str] = "stereographic_factored"
    dim: ClassVar[int] = 2
    equation: ClassVar[str] = "eq 28-32"
    summary: ClassVar[str] = "stereographic, (y3+1) factored out: finite at the projection point"

    def evaluate(self, los: LineOfSight) -> TaskTerms:
        y = los.y
        A = factored_tangent_matrix(y)
        B = np.array([A[1], -A[0]])
        RT = los.R_world_camera.T
        J = los.J_world
        A_RT = (A @ RT) / los.distance_m
        jac = A_RT @ J[:3] + (B @ RT) @ J[3:]
        psi = np.array([2.0 * y[0], 2.0 * y[1]])
        return TaskTerms(psi, jac, -A_RT)
