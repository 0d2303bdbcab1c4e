"""Keep a tool normal to a curved surface (paper, eq 25: spray painting, polishing).

    Psi_spray(q) = Psi(y_spray(q)),     y_spray = R^T d(x)

with Psi the stereographic projection of eq 14 and d(x) the direction toward the surface along
its normal (:mod:`stereotrack.surfaces`). Differentiating, with x_dot = Jv q_dot, w = Jw q_dot:

    dy_spray/dq = R^T (dd/dx) Jv + S(y_spray) R^T Jw

The task ignores the line of sight's target (a surface task has none; its target_jacobian is
zero). The distance from the surface and the motion along it are left to the null space
(:class:`~stereotrack.objectives.SurfaceDistance`, :class:`~stereotrack.objectives.SurfaceSweep`).

Degenerate cases: those of the stereographic projection (the tool pointing straight away from
the surface: TaskUndefinedError) and of the surface's normal (on a sphere's centre or a
cylinder's axis: TaskUndefinedError).
"""

from __future__ import annotations

from typing import ClassVar

import numpy as np

from stereotrack.errors import TaskUndefinedError
from stereotrack.line_of_sight import LineOfSight, skew
from stereotrack.surfaces import Surface
from stereotrack.tasks.base import Task, TaskTerms
from stereotrack.tasks.stereographic import UNDEFINED_BELOW

__all__ = ["SurfaceNormalTask"]


class SurfaceNormalTask(Task):
    name: ClassVar[str] = "surface_normal"
    dim: ClassVar[int] = 2
    equation: ClassVar[str] = "eq 25"
    summary: ClassVar[str] = "tool normal to a sphere or cylinder (spray painting, polishing)"

    def __init__(self, surface: Surface) -> None:
        self.surface = surface

    def evaluate(self, los: LineOfSight) -> TaskTerms:
        R = los.R_world_camera
        J = los.J_world
        normal = self.surface.normal(los.x_world_m)
        y = R.T @ normal.d_world
        c = 1.0 + y[2]
        if not c >= UNDEFINED_BELOW:
            raise TaskUndefinedError(self.name, "the tool points straight away from the surface")
        psi = np.array([2.0 * y[0] / c, 2.0 * y[1] / c])
        dpsi_dy = np.array(
            [[2.0 / c, 0.0, -2.0 * y[0] / (c * c)], [0.0, 2.0 / c, -2.0 * y[1] / (c * c)]]
        )
        dy_dq = R.T @ normal.dd_dx @ J[:3] + skew(y) @ (R.T @ J[3:])
        return TaskTerms(psi, dpsi_dy @ dy_dq, np.zeros((2, 3)))

    def __repr__(self) -> str:
        return f"SurfaceNormalTask({self.surface!r})"
