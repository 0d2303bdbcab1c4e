"""Perspective (pinhole) projection of the line of sight (paper, eq 11).

    Psi = [y1 / y3, y2 / y3],    dPsi/dy = [[1/y3, 0, -y1/y3^2], [0, 1/y3, -y2/y3^2]]

Psi is the target's normalized image point. Its zero set has two points: y = (0, 0, 1) (the
goal) and y = (0, 0, -1), the target straight behind, which the closed loop (8) makes stable:
from a start more than 90 degrees off, the camera settles 180 degrees wrong (with a scalar gain,
dtheta/dt = -k sin(theta) cos(theta)).

Degenerate case: points in the camera plane (y3 = 0, 90 degrees off) map to infinity; where
|y3| < ``UNDEFINED_BELOW`` ``evaluate`` raises TaskUndefinedError.
"""

from __future__ import annotations

from typing import ClassVar

import numpy as np

from stereotrack.errors import TaskUndefinedError
from stereotrack.line_of_sight import LineOfSight
from stereotrack.tasks.base import Task, TaskTerms, camera_frame_terms

__all__ = ["PerspectiveTask"]

UNDEFINED_BELOW = 1e-9


class PerspectiveTask(Task):
    name: ClassVar[str] = "perspective"
    dim: ClassVar[int] = 2
    equation: ClassVar[str] = "eq 11"
    summary: ClassVar[str] = "pinhole image point y1/y3, y2/y3 (visual servoing)"

    def evaluate(self, los: LineOfSight) -> TaskTerms:
        y1, y2, y3 = los.y
        if not abs(y3) >= UNDEFINED_BELOW:
            raise TaskUndefinedError(self.name, f"target in the camera plane (y3 = {y3:.3g})")
        psi = np.array([y1 / y3, y2 / y3])
        dpsi_dy = np.array(
            [[1.0 / y3, 0.0, -y1 / (y3 * y3)], [0.0, 1.0 / y3, -y2 / (y3 * y3)]]
        )
        return camera_frame_terms(psi, dpsi_dy, los)
