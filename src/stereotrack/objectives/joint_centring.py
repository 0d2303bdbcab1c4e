"""Joint-range centring: keep every joint near the middle of its range (Liegeois' objective).

    U(q) = gain / 2 * sum_i ((q_i - m_i) / h_i)^2,     dU/dq_i = gain (q_i - m_i) / h_i^2

with m_i the middle and h_i the half-width of joint i's range. ``gain`` is in 1/s: the
unprojected F = -dU/dq moves a joint at the range's edge back at gain / h_i rad/s.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from stereotrack.errors import InvalidInputError
from stereotrack.line_of_sight import LineOfSight

__all__ = ["JointCentring"]


@dataclass(frozen=True)
class JointCentring:
    lower_rad: np.ndarray
    upper_rad: np.ndarray
    gain_per_s: float = 0.5
    weights: np.ndarray | None = None
    """Per-joint factors (default 1); 0 leaves a joint out."""
    _mid: np.ndarray = field(init=False, repr=False)
    _inv_h2: np.ndarray = field(init=False, repr=False)

    def __post_init__(self) -> None:
        lo = np.asarray(self.lower_rad, dtype=float)
        hi = np.asarray(self.upper_rad, dtype=float)
        if lo.shape != hi.shape or not np.all(hi > lo):
            raise InvalidInputError("joint range", "lower < upper, same shapes", f"{lo}, {hi}")
        if not (np.isfinite(self.gain_per_s) and self.gain_per_s >= 0):
            raise InvalidInputError("gain_per_s", "a finite value >= 0", f"{self.gain_per_s}")
        w = np.ones_like(lo) if self.weights is None else np.asarray(self.weights, dtype=float)
        h = (hi - lo) / 2.0
        object.__setattr__(self, "_mid", (hi + lo) / 2.0)
        object.__setattr__(self, "_inv_h2", self.gain_per_s * w / (h * h))

    def cost(self, q_rad: np.ndarray) -> float:
        d = q_rad - self._mid
        return 0.5 * float(d @ (self._inv_h2 * d))

    def gradient(self, q_rad: np.ndarray, los: LineOfSight) -> np.ndarray:
        return self._inv_h2 * (q_rad - self._mid)
