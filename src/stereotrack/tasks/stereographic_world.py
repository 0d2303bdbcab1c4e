"""Stereographic projection in world coordinates (paper, eq 22).

Each of the two world unit vectors, the view axis e3 and the line of sight u, is projected
separately and the projections are subtracted:

    sigma(v) = 2 / (v3 + 1) [v1, v2],     Psi_n = sigma(e3) - sigma(u)                (eq 22)

    dsigma/dv = 2 [[1/(v3+1), 0, -v1/(v3+1)^2], [0, 1/(v3+1), -v2/(v3+1)^2]]

Unlike eq 14 it does not depend on the camera's roll (dPsi_n/dq_n = 0 for a last joint that
rolls the camera about its axis, eq 24), so the camera does not drift in roll (Section V).

Degenerate cases: undefined when the camera looks straight down (e3z = -1) or the target is
straight below the camera (uz = -1): where 1 + e3z or 1 + uz is below ``UNDEFINED_BELOW``
``evaluate`` raises TaskUndefinedError.
"""

from __future__ import annotations

from typing import ClassVar

import numpy as np

from stereotrack.errors import TaskUndefinedError
from stereotrack.line_of_sight import LineOfSight
from stereotrack.tasks.base import Task, TaskTerms
from stereotrack.tasks.world_frame import world_directions

__all__ = ["StereographicWorldTask"]

UNDEFINED_BELOW = 1e-8


def _project(v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """sigma(v) and dsigma/dv for a unit vector with 1 + v3 > 0."""
    c = 1.0 + v[2]
    sigma = np.array([2.0 * v[0] / c, 2.0 * v[1] / c])
    dsigma = np.array(
        [[2.0 / c, 0.0, -2.0 * v[0] / (c * c)], [0.0, 2.0 / c, -2.0 * v[1] / (c * c)]]
    )
    return sigma, dsigma


class StereographicWorldTask(Task):
    name: ClassVar[str] = "stereographic_world"
    dim: ClassVar[int] = 2
    equation: ClassVar[str] = "eq 22"
    summary: ClassVar[str] = "stereographic projection in world coordinates (no roll drift)"

    def evaluate(self, los: LineOfSight) -> TaskTerms:
        w = world_directions(los)
        if not 1.0 + w.e3[2] >= UNDEFINED_BELOW:
            raise TaskUndefinedError(self.name, "the camera looks straight down (e3z = -1)")
        if not 1.0 + w.u[2] >= UNDEFINED_BELOW:
            raise TaskUndefinedError(self.name, "the target is straight below the camera")
        s_e, ds_e = _project(w.e3)
        s_u, ds_u = _project(w.u)
        return TaskTerms(s_e - s_u, ds_e @ w.de3_dq - ds_u @ w.du_dq, -ds_u @ w.du_dp)
