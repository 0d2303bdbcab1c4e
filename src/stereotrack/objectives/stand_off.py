"""Stand-off band: keep the camera between a minimum and a maximum distance from the target.

Moving the camera along its line of sight does not change the pointing error, so a pull on the
posture alone can drive the camera onto the target; this objective keeps d = |p - x| in
[min_m, max_m]:

    U = gain/2 (d - min_m)^2  if d < min_m,   gain/2 (d - max_m)^2  if d > max_m,   else 0

    dd/dq = -u^T Jv     (u = (p - x)/d, the world line of sight)

``gain_per_s`` is in 1/s: outside the band the unprojected F closes the distance error at
about that rate.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from stereotrack.errors import InvalidInputError
from stereotrack.line_of_sight import LineOfSight

__all__ = ["StandOffBand"]


@dataclass(frozen=True)
class StandOffBand:
    min_m: float = 0.5
    max_m: float = 3.0
    gain_per_s: float = 2.0

    def __post_init__(self) -> None:
        if not (0.0 <= self.min_m < self.max_m) or not np.isfinite(self.max_m):
            raise InvalidInputError("stand-off band", "0 <= min_m < max_m, finite",
                                    f"[{self.min_m}, {self.max_m}]")
        if not (np.isfinite(self.gain_per_s) and self.gain_per_s >= 0):
            raise InvalidInputError("gain_per_s", "a finite value >= 0", f"{self.gain_per_s}")

    def distance_error_m(self, distance_m: float) -> float:
        """How far outside the band (negative: too close), 0 inside."""
        if distance_m < self.min_m:
            return distance_m - self.min_m
        if distance_m > self.max_m:
            return distance_m - self.max_m
        return 0.0

    def gradient(self, q_rad: np.ndarray, los: LineOfSight) -> np.ndarray:
        e = self.distance_error_m(los.distance_m)
        if e == 0.0:
            return np.zeros(los.J_world.shape[1])
        return -self.gain_per_s * e * (los.u_world @ los.J_world[:3])
