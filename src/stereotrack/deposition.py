"""Paint deposited on a mesh by a spray cone moved along a path (the footprint model of
spray-painting path planning: a cone of half-angle alpha, a radial profile, the flow shared
over its footprint).

For a tool at x_k with its axis a_k (unit, the tool's z) during dt with the spray on, a vertex v
with unit normal n_v at height h = (v - x_k) . a_k > 0 in front of the tool and at distance
r = |(v - x_k) - h a_k| from the axis receives

    dT = flow dt (beta / (pi R^2)) (1 - r^2 / R^2)^(beta - 1) max(0, -n_v . a_k),   r < R,

with R = h tan(alpha) the footprint's radius at that height: the beta profile (beta = 1 flat,
2 parabolic, larger: more peaked), normalized so that the whole flow lands on the footprint's
disk (its integral over the disk is flow dt), and the obliquity factor for a surface tilted
against the spray. Thickness in units of flow (the estimate is relative: :func:`uniformity`
divides by the mean).

Degenerate cases: a vertex behind the tool (h <= 0) or outside the cone gets nothing; a path
with the spray never on gives zero thickness, and uniformity raises InvalidInputError.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from stereotrack.errors import InvalidInputError

__all__ = ["SprayCone", "Uniformity", "deposit", "uniformity"]


@dataclass(frozen=True)
class SprayCone:
    half_angle_deg: float = 20.0
    beta: float = 2.0
    flow: float = 1.0
    """Paint per second (any unit: the thickness comes out per unit area in it)."""

    def __post_init__(self) -> None:
        if not (math.isfinite(self.half_angle_deg) and 0 < self.half_angle_deg < 80):
            raise InvalidInputError("spray half angle", "an angle in (0, 80) deg",
                                    f"{self.half_angle_deg}")
        if not (math.isfinite(self.beta) and self.beta >= 1):
            raise InvalidInputError("spray profile beta", "a finite value >= 1", f"{self.beta}")
        if not (math.isfinite(self.flow) and self.flow > 0):
            raise InvalidInputError("spray flow", "a finite value > 0", f"{self.flow}")

    def footprint_radius_m(self, height_m: float) -> float:
        return height_m * math.tan(math.radians(self.half_angle_deg))


@dataclass(frozen=True)
class Uniformity:
    """Thickness over a patch relative to its mean."""

    min: float
    max: float
    std: float


def deposit(vertices_m: np.ndarray, normals: np.ndarray, x_tool_m: np.ndarray,
            axis: np.ndarray, spray_on: np.ndarray, dt_s: float, cone: SprayCone,
            chunk: int = 256) -> np.ndarray:
    """Thickness (n,) at the vertices (n, 3) after the tool samples (K, 3) (module docstring)."""
    tan_a = math.tan(math.radians(cone.half_angle_deg))
    on = np.flatnonzero(spray_on)
    out = np.zeros(len(vertices_m))
    for k0 in range(0, len(on), chunk):
        idx = on[k0:k0 + chunk]
        a = axis[idx]  # (k, 3)
        d = vertices_m[None] - x_tool_m[idx][:, None]  # (k, n, 3)
        h = np.einsum("kni,ki->kn", d, a)
        r2 = np.einsum("kni,kni->kn", d, d) - h * h
        R2 = (np.maximum(h, 0.0) * tan_a) ** 2
        inside = (h > 0) & (r2 < R2)
        R2s = np.where(inside, R2, 1.0)
        profile = np.where(inside, np.maximum(1.0 - r2 / R2s, 0.0) ** (cone.beta - 1), 0.0)
        oblique = np.maximum(-(a @ normals.T), 0.0)  # (k, n)
        out += (cone.flow * dt_s * cone.beta / math.pi) * np.sum(profile / R2s * oblique, axis=0)
    return out


def uniformity(thickness: np.ndarray) -> Uniformity:
    """min / max / std of thickness / mean thickness."""
    t = np.asarray(thickness, dtype=float)
    mean = float(t.mean()) if t.size else 0.0
    if not mean > 0:
        raise InvalidInputError("deposition", "paint on the patch (the spray on over it)",
                                "no thickness anywhere")
    rel = t / mean
    return Uniformity(float(rel.min()), float(rel.max()), float(rel.std()))
