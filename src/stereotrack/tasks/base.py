"""The task interface: an error Psi, its Jacobian Jt and the target-motion Jacobian.

A task parametrizes the view direction error (paper, Section III). Along the closed loop

    Psi_dot = Jt(q, p) q_dot + P,     P = (dPsi/dp) p_dot                       (eq 4, 19)

so a task reports three arrays at one line of sight: ``error`` (Psi, shape (m,)),
``jacobian`` (Jt = dPsi/dq, shape (m, n)) and ``target_jacobian`` (dPsi/dp, shape (m, 3)).
The controller forms P from the target velocity; the task does not know which controller
uses it.

Tasks defined through y (camera coordinates) share :func:`camera_frame_terms`: with
dPsi/dy known, Jt = dPsi/dy dy/dq and dPsi/dp = dPsi/dy dy/dp (eq 15, 19).
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from typing import ClassVar, NamedTuple

import numpy as np

from stereotrack.line_of_sight import LineOfSight

__all__ = ["Task", "TaskTerms", "camera_frame_terms", "pointing_angle_rad"]


class TaskTerms(NamedTuple):
    """A task evaluated at one line of sight."""

    error: np.ndarray
    """Psi, (m,)."""
    jacobian: np.ndarray
    """Jt = dPsi/dq, (m, n) (eq 15, 17)."""
    target_jacobian: np.ndarray
    """dPsi/dp, (m, 3); P = target_jacobian @ p_dot (eq 19)."""


class Task(ABC):
    """A view-direction task. Subclasses set ``name``, ``dim`` and implement ``evaluate``."""

    name: ClassVar[str]
    dim: ClassVar[int]
    equation: ClassVar[str]
    """Where it comes from in the paper, e.g. "eq 14"."""
    summary: ClassVar[str]

    @abstractmethod
    def evaluate(self, los: LineOfSight) -> TaskTerms:
        """Psi, Jt and dPsi/dp at ``los``; raises TaskUndefinedError where undefined."""

    def error(self, los: LineOfSight) -> np.ndarray:
        """Psi alone (evaluates the whole task)."""
        return self.evaluate(los).error

    def __repr__(self) -> str:
        return f"{type(self).__name__}()"


def camera_frame_terms(psi: np.ndarray, dpsi_dy: np.ndarray, los: LineOfSight) -> TaskTerms:
    """TaskTerms of a task Psi(y): Jt = dPsi/dy dy/dq, dPsi/dp = dPsi/dy dy/dp (eq 15, 19)."""
    return TaskTerms(psi, dpsi_dy @ los.dy_dq, dpsi_dy @ los.dy_dp)


def pointing_angle_rad(los: LineOfSight) -> float:
    """Angle between the view axis e3 and the line of sight, acos(y3), in [0, pi].

    Computed as atan2(|(y1, y2)|, y3), accurate near 0 and pi, unlike acos.
    """
    y = los.y
    return float(np.arctan2(np.hypot(y[0], y[1]), y[2]))
