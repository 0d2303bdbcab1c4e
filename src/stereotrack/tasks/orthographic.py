"""Orthographic projection of the line of sight (paper, eq 13).

    Psi = [y1, y2],    dPsi/dy = [[1, 0, 0], [0, 1, 0]]

(The paper writes e1^T (x - p), e2^T (x - p); with the unit line of sight this is y1, y2 up to
sign and the factor |p - x|.) Defined everywhere, but the zero set includes y = (0, 0, -1), the
target straight behind, a stable equilibrium of (8): from a start more than 90 degrees off the
camera settles 180 degrees wrong (with a scalar gain, dtheta/dt = -k tan(theta)).

Rank: the projection of the sphere onto the y1 y2 plane folds along the camera plane, so where
y3 = 0 (target 90 degrees off) dPsi/dy kills the tangent direction e3 and Jt has rank 1
(the paper's unnormalized form keeps rank 2 there through the factor |p - x|). Elsewhere Jt has
rank 2 wherever the camera Jacobian has full rank; the controller's damping handles the fold.
"""

from __future__ import annotations

from typing import ClassVar

import numpy as np

from stereotrack.line_of_sight import LineOfSight
from stereotrack.tasks.base import Task, TaskTerms, camera_frame_terms

__all__ = ["OrthographicTask"]

_DPSI_DY = np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])


class OrthographicTask(Task):
    name: ClassVar[str] = "orthographic"
    dim: ClassVar[int] = 2
    equation: ClassVar[str] = "eq 13"
    summary: ClassVar[str] = "orthographic projection y1, y2 (settles 180 deg wrong from behind)"

    def evaluate(self, los: LineOfSight) -> TaskTerms:
        return camera_frame_terms(los.y[:2].copy(), _DPSI_DY, los)
