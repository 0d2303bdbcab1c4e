"""Stereographic projection of the line of sight in camera coordinates (paper, eq 14-19).

    Psi = 2 / (y3 + 1) [y1, y2]                                                  (eq 14)

    dPsi/dy = 2 [[1/(y3+1), 0, -y1/(y3+1)^2],
                 [0, 1/(y3+1), -y2/(y3+1)^2]]                                    (eq 16)

Psi = 0 exactly when the camera looks at the target (y = e3), and the map is a diffeomorphism
of the sphere minus the projection point y = (0, 0, -1), the target straight behind the camera:
the only representation singularity. Jt has rank 2 wherever the camera Jacobian has full rank.

Degenerate case: where 1 + y3 < ``UNDEFINED_BELOW`` (the target within about 0.008 degrees of
straight behind) the entries of dPsi/dy exceed 1e20 and the 2x2 solve carries no information,
so ``evaluate`` raises TaskUndefinedError. The factored form (``stereographic_factored``,
eq 28-30) gives the same joint velocities and stays finite up to the projection point.
"""

from __future__ import annotations

from typing import ClassVar

import numpy as np

from stereotrack.errors import TaskUndefinedError
from stereotrack.line_of_sight import LineOfSight
from stereotrack.tasks.base import Task, TaskTerms, camera_frame_terms

__all__ = ["StereographicTask"]

UNDEFINED_BELOW = 1e-8


class StereographicTask(Task):
    name: ClassVar[str] = "stereographic"
    dim: ClassVar[int] = 2
    equation: ClassVar[str] = "eq 14-19"
    summary: ClassVar[str] = "stereographic projection in camera coordinates (the paper's task)"

    def evaluate(self, los: LineOfSight) -> TaskTerms:
        y1, y2, y3 = los.y
        c = 1.0 + y3
        if not c >= UNDEFINED_BELOW:
            raise TaskUndefinedError(
                self.name, f"target behind the camera at the projection point (1 + y3 = {c:.3g})"
            )
        psi = np.array([2.0 * y1 / c, 2.0 * y2 / c])
        dpsi_dy = np.array(
            [[2.0 / c, 0.0, -2.0 * y1 / (c * c)], [0.0, 2.0 / c, -2.0 * y2 / (c * c)]]
        )
        return camera_frame_terms(psi, dpsi_dy, los)
