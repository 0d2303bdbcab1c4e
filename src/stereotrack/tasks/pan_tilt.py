"""Pan/tilt (Euler, spherical-coordinate) error in world coordinates (paper, eq 12).

With the azimuth az(v) = atan2(v2, v1) of a world vector and its height v3,

    Psi = [wrap(az(e3) - az(u)),  e3z - uz]                                       (eq 12)

where e3 is the view axis, u = (p - x)/|p - x|, and wrap() maps the azimuth difference into
(-pi, pi]: the shorter of the two rotations about the vertical (the paper's remark on
non-uniqueness). (The paper writes atan2(e3x, e3y), a different zero for the azimuth and the
same error; its second row compares e3z with the unnormalized p3 - x3, which we normalize.)
Psi = 0 exactly at alignment.

    d az/dv = [-v2, v1, 0] / (v1^2 + v2^2)

Degenerate cases: the azimuth is undefined for a vertical vector, so where the horizontal
part of e3 or of u is shorter than ``UNDEFINED_BELOW`` (camera or line of sight straight up or
down) ``evaluate`` raises TaskUndefinedError. Near those poles the azimuth row of Jt grows
without bound: the representation singularity of Euler angles.
"""

from __future__ import annotations

import math
from typing import ClassVar

import numpy as np

from stereotrack.errors import TaskUndefinedError
from stereotrack.line_of_sight import LineOfSight
from stereotrack.tasks.base import Task, TaskTerms
from stereotrack.tasks.world_frame import world_directions

__all__ = ["PanTiltTask"]

UNDEFINED_BELOW = 1e-9
_Z = np.array([0.0, 0.0, 1.0])


def _azimuth_gradient(v: np.ndarray) -> np.ndarray:
    h2 = v[0] * v[0] + v[1] * v[1]
    return np.array([-v[1] / h2, v[0] / h2, 0.0])


def wrap_angle_rad(a: float) -> float:
    """a mapped into (-pi, pi]."""
    w = math.remainder(a, 2.0 * math.pi)
    return math.pi if w == -math.pi else w


class PanTiltTask(Task):
    name: ClassVar[str] = "pan_tilt"
    dim: ClassVar[int] = 2
    equation: ClassVar[str] = "eq 12"
    summary: ClassVar[str] = "pan/tilt (azimuth, height) in world coordinates; poles singular"

    def evaluate(self, los: LineOfSight) -> TaskTerms:
        w = world_directions(los)
        if not math.hypot(w.e3[0], w.e3[1]) >= UNDEFINED_BELOW:
            raise TaskUndefinedError(self.name, "the camera looks straight up or down")
        if not math.hypot(w.u[0], w.u[1]) >= UNDEFINED_BELOW:
            raise TaskUndefinedError(self.name, "the target is straight above or below")
        az_e = math.atan2(w.e3[1], w.e3[0])
        az_u = math.atan2(w.u[1], w.u[0])
        psi = np.array([wrap_angle_rad(az_e - az_u), w.e3[2] - w.u[2]])
        g_e = _azimuth_gradient(w.e3)
        g_u = _azimuth_gradient(w.u)
        jac = np.vstack([g_e @ w.de3_dq - g_u @ w.du_dq, _Z @ w.de3_dq - _Z @ w.du_dq])
        target = np.vstack([-g_u @ w.du_dp, -_Z @ w.du_dp])
        return TaskTerms(psi, jac, target)
