"""The over-parametrized direction error (paper, eq 9, written in camera coordinates eq 10).

    Psi0 = [0, 0, 1] - y,    dPsi0/dy = -I

Three rows for a two-degree-of-freedom task: since |y| = 1, Jt = -dy/dq has rank at most 2
everywhere, so the controller must use a rank-revealing pseudoinverse (it does, for any task
with more than two rows). Psi0 = 0 only at alignment; from straight behind (y = -e3) Jt keeps
rank 2 but -Kp Psi0 = -2 Kp e3 is normal to the sphere there, so J+ maps it to zero: a
(repelling) equilibrium. Defined everywhere.
"""

from __future__ import annotations

from typing import ClassVar

import numpy as np

from stereotrack.line_of_sight import LineOfSight
from stereotrack.tasks.base import Task, TaskTerms

__all__ = ["DirectionTask"]

_E3 = np.array([0.0, 0.0, 1.0])


class DirectionTask(Task):
    name: ClassVar[str] = "direction"
    dim: ClassVar[int] = 3
    equation: ClassVar[str] = "eq 9-10"
    summary: ClassVar[str] = "over-parametrized direction error e3 - y (3 rows, rank <= 2)"

    def evaluate(self, los: LineOfSight) -> TaskTerms:
        return TaskTerms(_E3 - los.y, -los.dy_dq, -los.dy_dp)
