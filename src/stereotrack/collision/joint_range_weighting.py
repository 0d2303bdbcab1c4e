"""Joint-range weighting of the pseudoinverse (after Chan and Dubey's weighted least-norm method).

The weighted pseudoinverse J+ = W^-1 Jt^T (Jt W^-1 Jt^T)^-1 (see :mod:`stereotrack.pseudoinverse`)
makes a joint with a larger weight move less. Weighting each joint by how close it is to the
ends of its range keeps the joints inside their ranges without a separate task:

    H(q) = sum_i (u_i - l_i)^2 / (4 (u_i - q_i) (q_i - l_i))      (1 per joint at mid-range)
    dH/dq_i = (u_i - l_i)^2 (2 q_i - u_i - l_i) / (4 (u_i - q_i)^2 (q_i - l_i)^2)
    w_i = 1 + gain |dH/dq_i|

(gain in rad: |dH/dq| is in 1/rad). w_i is 1 at mid-range, 1 + gain * 1.8 / h_i three quarters
of the way to a limit (h_i the half range) and grows without bound at the limit; it is capped at
``MAX_WEIGHT`` (the joint is then all but frozen; the controller's range clamp holds it).

Chan and Dubey weight a joint only while it moves toward its limit (deciding on the sign of
the change of |dH/dq|, i.e. of the last command). At a 12 ms cycle with the avoidance active,
that decision flipped from cycle to cycle in the simulator (second differences of the joint
command up to 0.8 rad/s in the approach scenario); the weight here is therefore the same in
both directions, a smooth function of q alone, and the joint-centring objective in the null
space brings a joint back from the end of its range.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from stereotrack.errors import InvalidInputError

__all__ = ["MAX_WEIGHT", "JointRangeWeighting"]

MAX_WEIGHT = 1e6


@dataclass(frozen=True)
class JointRangeWeighting:
    lower_rad: np.ndarray
    upper_rad: np.ndarray
    gain: float = 1.0
    """rad: scales |dH/dq| (1/rad) into a weight increment; 0 turns the weighting off."""
    _range2_4: np.ndarray = field(init=False, repr=False)

    def __post_init__(self) -> None:
        lo = np.asarray(self.lower_rad, dtype=float)
        hi = np.asarray(self.upper_rad, dtype=float)
        if lo.shape != hi.shape or lo.ndim != 1 or not np.all(hi > lo):
            raise InvalidInputError("joint range", "lower < upper, same shapes",
                                    f"{lo.tolist()}, {hi.tolist()}")
        if not (np.isfinite(self.gain) and self.gain >= 0):
            raise InvalidInputError("gain", "a finite value >= 0", f"{self.gain}")
        object.__setattr__(self, "_range2_4", 0.25 * (hi - lo) ** 2)

    def criterion(self, q_rad: np.ndarray) -> float:
        """H(q) (n at mid-range, inf at a limit)."""
        lo, hi = np.asarray(self.lower_rad), np.asarray(self.upper_rad)
        return float(np.sum(self._range2_4 / np.maximum((hi - q_rad) * (q_rad - lo), 1e-300)))

    def gradient(self, q_rad: np.ndarray) -> np.ndarray:
        """dH/dq (1/rad)."""
        lo, hi = np.asarray(self.lower_rad), np.asarray(self.upper_rad)
        den = np.maximum(((hi - q_rad) * (q_rad - lo)) ** 2, 1e-300)
        return self._range2_4 * (2.0 * q_rad - hi - lo) / den

    def weights(self, q_rad: np.ndarray) -> np.ndarray:
        """w (n,), 1 <= w <= MAX_WEIGHT (module docstring)."""
        if self.gain == 0.0:
            return np.ones_like(q_rad)
        return np.minimum(1.0 + self.gain * np.abs(self.gradient(q_rad)), MAX_WEIGHT)
