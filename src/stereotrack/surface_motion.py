"""Secondary tasks for surface work (eq 25): hold a stand-off distance, sweep along the surface.

With the surface's signed distance s(x), outward normal n(x) and a tangent field t(x):

* :class:`SurfaceStandOff`: J2 = n^T Jv, v2 = -gain (s - stand_off_m): the distance error
  decays at ``gain_per_s`` whenever the pointing task leaves room (moving along the normal does
  not turn the normal, so it always does for a sphere or cylinder).
* :class:`SurfaceSweep`: J2 = t^T Jv, v2 = speed_m_s: the tool moves along t at that speed.
  For a cylinder t is around the axis (a x n); for a sphere, about the vertical through the
  centre (any tangent at its poles).
* :class:`SurfacePathTracking`: the tool's foot f(x) = x + s(x) d(x) (the stand-off along the
  tool's direction: on a mesh it moves smoothly where the closest point rests on an edge)
  follows a path point p handed to the controller as its target: with T (3 x 2) an orthonormal
  basis of the tangent plane (normal to d), J2 = T^T Jv, v2 = gain T^T (p - f). For a point p
  that moves along the path at speed V and leads the tool's reference by V/gain, the foot
  follows the path at V without lag on a straight stretch.

Used as ``PointingController(..., secondary=[SurfaceStandOff(...), SurfaceSweep(...)])`` with
the :class:`~stereotrack.tasks.surface_normal.SurfaceNormalTask`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from stereotrack.errors import InvalidInputError
from stereotrack.line_of_sight import LineOfSight
from stereotrack.surfaces import Cylinder, Surface

__all__ = ["SurfacePathTracking", "SurfaceStandOff", "SurfaceSweep", "sweep_tangent"]


def sweep_tangent(surface: Surface, x_world_m: np.ndarray) -> np.ndarray:
    """The unit tangent the sweep follows at x (around the axis, or about the vertical)."""
    n = surface.normal(x_world_m).n_world
    axis = surface.axis if isinstance(surface, Cylinder) else np.array([0.0, 0.0, 1.0])
    t = np.cross(axis, n)
    norm = float(np.linalg.norm(t))
    if norm < 1e-9:  # at a pole of the sphere: any tangent
        t = np.cross(np.array([1.0, 0.0, 0.0]), n)
        norm = float(np.linalg.norm(t))
    return t / norm


@dataclass(frozen=True)
class SurfaceStandOff:
    surface: Surface
    stand_off_m: float = 0.25
    gain_per_s: float = 2.0

    def __post_init__(self) -> None:
        if not (np.isfinite(self.stand_off_m) and np.isfinite(self.gain_per_s)
                and self.gain_per_s >= 0):
            raise InvalidInputError("surface stand-off", "finite stand-off and gain >= 0",
                                    f"{self.stand_off_m}, {self.gain_per_s}")

    def evaluate(self, q_rad: np.ndarray, los: LineOfSight) -> tuple[np.ndarray, np.ndarray]:
        nrm = self.surface.normal(los.x_world_m)
        J2 = (nrm.n_world @ los.J_world[:3])[None, :]
        return J2, np.array([-self.gain_per_s * (nrm.distance_m - self.stand_off_m)])


@dataclass(frozen=True)
class SurfaceSweep:
    surface: Surface
    speed_m_s: float = 0.05

    def __post_init__(self) -> None:
        if not np.isfinite(self.speed_m_s):
            raise InvalidInputError("speed_m_s", "a finite speed", f"{self.speed_m_s}")

    def evaluate(self, q_rad: np.ndarray, los: LineOfSight) -> tuple[np.ndarray, np.ndarray]:
        t = sweep_tangent(self.surface, los.x_world_m)
        return (t @ los.J_world[:3])[None, :], np.array([self.speed_m_s])


def tangent_basis(n: np.ndarray) -> np.ndarray:
    """(3, 2) orthonormal columns normal to the unit vector n."""
    helper = np.eye(3)[int(np.argmin(np.abs(n)))]
    t1 = np.cross(n, helper)
    t1 /= np.linalg.norm(t1)
    return np.column_stack([t1, np.cross(n, t1)])


@dataclass(frozen=True)
class SurfacePathTracking:
    surface: Surface
    gain_per_s: float = 8.0

    def __post_init__(self) -> None:
        if not (np.isfinite(self.gain_per_s) and self.gain_per_s > 0):
            raise InvalidInputError("path tracking gain", "a finite gain > 0",
                                    f"{self.gain_per_s}")

    def evaluate(self, q_rad: np.ndarray, los: LineOfSight) -> tuple[np.ndarray, np.ndarray]:
        nrm = self.surface.normal(los.x_world_m)
        foot = los.x_world_m + nrm.distance_m * nrm.d_world
        T = tangent_basis(-nrm.d_world)
        return T.T @ los.J_world[:3], self.gain_per_s * (T.T @ (los.p_world_m - foot))
