"""Secondary velocity tasks, solved with strict priority in the primary task's null space.

Gradient projection (the objectives) only pulls toward a goal; a secondary *task* asks for a
velocity x2_dot = J2 q_dot and gets it whenever the primary task leaves room (the task-priority
scheme of Nakamura, Hanafusa and Yoshikawa):

    q_dot = q1 + N (J2 N)^+ (v2 - J2 q1) + N2 F,     q1 = J+ (-Kp Psi - P)

with N the primary's null-space projector and N2 = N (I - (J2 N)^+ J2 N) the null space of both,
where the objectives' F is projected last. (J2 N)^+ is a damped least-squares inverse (damping
``SECONDARY_DAMPING``) because J2 N loses rank wherever the secondary task conflicts with the
primary one: there the secondary task degrades, the primary never does.

A secondary task reports ``evaluate(q_rad, los) -> (J2 (k, n), v2 (k,))``.
"""

from __future__ import annotations

from typing import Protocol, runtime_checkable

import numpy as np

from stereotrack.line_of_sight import LineOfSight

__all__ = ["SECONDARY_DAMPING", "SecondaryTask", "secondary_terms", "solve_secondary"]

SECONDARY_DAMPING = 1e-3


@runtime_checkable
class SecondaryTask(Protocol):
    def evaluate(self, q_rad: np.ndarray, los: LineOfSight) -> tuple[np.ndarray, np.ndarray]:
        """J2 (k, n) and the desired velocity v2 (k,)."""
        ...


def secondary_terms(
    tasks: tuple[SecondaryTask, ...], q_rad: np.ndarray, los: LineOfSight
) -> tuple[np.ndarray, np.ndarray]:
    """The secondary tasks stacked: J2 (k, n), v2 (k,)."""
    parts = [t.evaluate(q_rad, los) for t in tasks]
    return np.vstack([p[0] for p in parts]), np.concatenate([p[1] for p in parts])


def solve_secondary(
    J2: np.ndarray, v2: np.ndarray, N: np.ndarray, q1: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """(N (J2 N)^+ (v2 - J2 q1), N2): the secondary correction and the remaining projector."""
    JN = J2 @ N
    k = JN.shape[0]
    pinv = JN.T @ np.linalg.inv(JN @ JN.T + SECONDARY_DAMPING**2 * np.eye(k))
    dq = N @ (pinv @ (v2 - J2 @ q1))
    N2 = N @ (np.eye(N.shape[0]) - pinv @ JN)
    return dq, N2
