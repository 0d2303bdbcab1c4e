"""Surfaces a tool is kept normal to (paper, Section V-A, eq 25): sphere and cylinder.

A surface reports, for a tool position x (world, m), the unit direction d(x) the tool must point
along to be normal to the surface (the negative outward normal at the closest surface point,
i.e. toward the surface), its derivative dd/dx, the signed distance s(x) from the surface
(positive outside) and its gradient n(x) (the outward normal).

* Sphere (centre c, radius rho): n = (x - c)/|x - c|, d = -n, s = |x - c| - rho,
  dd/dx = -(I - n n^T)/|x - c|.
* Cylinder (a point c on the axis, unit axis a, radius rho): with the radial vector
  w = (I - a a^T)(x - c), n = w/|w|, d = -n, s = |w| - rho, dd/dx = -(I - n n^T)(I - a a^T)/|w|.

Degenerate case: on the centre (sphere) or on the axis (cylinder) the normal is undefined;
below ``MIN_RADIAL_M`` :meth:`normal` raises TaskUndefinedError.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple, Protocol

import numpy as np

from stereotrack.errors import InvalidInputError, TaskUndefinedError
from stereotrack.validation import finite_vector

__all__ = ["MIN_RADIAL_M", "Cylinder", "Sphere", "Surface", "SurfaceNormal"]

MIN_RADIAL_M = 1e-6


class SurfaceNormal(NamedTuple):
    d_world: np.ndarray
    """Unit direction the tool must point along (toward the surface), (3,)."""
    dd_dx: np.ndarray
    """(3, 3) derivative of d with respect to the tool position."""
    distance_m: float
    """Signed distance from the surface (positive outside)."""
    n_world: np.ndarray
    """Outward normal = gradient of the distance, (3,)."""


class Surface(Protocol):
    def normal(self, x_world_m: np.ndarray) -> SurfaceNormal: ...


@dataclass(frozen=True)
class Sphere:
    centre_m: np.ndarray
    radius_m: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "centre_m", finite_vector("centre_m", self.centre_m, 3))
        if not (np.isfinite(self.radius_m) and self.radius_m > 0):
            raise InvalidInputError("radius_m", "a finite radius > 0", f"{self.radius_m}")

    def normal(self, x_world_m: np.ndarray) -> SurfaceNormal:
        w = x_world_m - self.centre_m
        r = float(np.linalg.norm(w))
        if r < MIN_RADIAL_M:
            raise TaskUndefinedError("surface_normal", "the tool is at the sphere's centre")
        n = w / r
        return SurfaceNormal(-n, -(np.eye(3) - np.outer(n, n)) / r, r - self.radius_m, n)


@dataclass(frozen=True)
class Cylinder:
    point_m: np.ndarray
    axis: np.ndarray
    radius_m: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "point_m", finite_vector("point_m", self.point_m, 3))
        a = finite_vector("axis", self.axis, 3)
        norm = float(np.linalg.norm(a))
        if norm < 1e-12:
            raise InvalidInputError("axis", "a non-zero axis", f"{a.tolist()}")
        object.__setattr__(self, "axis", a / norm)
        if not (np.isfinite(self.radius_m) and self.radius_m > 0):
            raise InvalidInputError("radius_m", "a finite radius > 0", f"{self.radius_m}")

    def normal(self, x_world_m: np.ndarray) -> SurfaceNormal:
        a = self.axis
        P = np.eye(3) - np.outer(a, a)
        w = P @ (x_world_m - self.point_m)
        r = float(np.linalg.norm(w))
        if r < MIN_RADIAL_M:
            raise TaskUndefinedError("surface_normal", "the tool is on the cylinder's axis")
        n = w / r
        return SurfaceNormal(-n, -((np.eye(3) - np.outer(n, n)) @ P) / r, r - self.radius_m, n)
