"""What the follower knows of the target: delayed, noisy position measurements.

    p_meas(t_k) = p(t_k - delay_s) + n_k,     n_k ~ N(0, noise_m^2 I3), seeded

with p interpolated linearly between samples and held at its first value before t_0. The
measurement's time stamp t_k - delay_s is returned too (an estimator predicts across it).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from stereotrack.errors import InvalidInputError

__all__ = ["MeasurementModel", "Measurements"]


class Measurements(NamedTuple):
    p_world_m: np.ndarray
    """(K, 3) measured positions available at t_k."""
    t_measured_s: np.ndarray
    """(K,) the time each measured position refers to (t_k - delay)."""


@dataclass(frozen=True)
class MeasurementModel:
    delay_s: float = 0.0
    noise_m: float = 0.0
    seed: int = 0

    def __post_init__(self) -> None:
        for name in ("delay_s", "noise_m"):
            v = getattr(self, name)
            if not (np.isfinite(v) and v >= 0):
                raise InvalidInputError(name, "a finite value >= 0", f"{v}")

    def measure(self, t_s: np.ndarray, p_world_m: np.ndarray) -> Measurements:
        meas = Measurements(np.empty((t_s.size, 3)), t_s - self.delay_s)
        self.measure_rows(t_s, p_world_m, self.noise(t_s.size), meas, 0, t_s.size)
        return meas

    def noise(self, n_samples: int) -> np.ndarray | None:
        """The run's noise n_k, (n_samples, 3) (None without noise): one seeded draw."""
        if self.noise_m > 0:
            return np.random.default_rng(self.seed).normal(scale=self.noise_m,
                                                           size=(n_samples, 3))
        return None

    def measure_rows(self, t_s: np.ndarray, p_world_m: np.ndarray, noise: np.ndarray | None,
                     out: Measurements, k0: int, k1: int) -> None:
        """Rows k0 .. k1 - 1 of :meth:`measure` into ``out`` (its ``t_measured_s`` already
        t_s - delay_s), from p's rows before k1 alone (the measurement is causal): the same
        numbers as the whole run's."""
        t_meas = out.t_measured_s[k0:k1]
        for i in range(3):
            out.p_world_m[k0:k1, i] = np.interp(t_meas, t_s[:k1], p_world_m[:k1, i])
        if noise is not None:
            out.p_world_m[k0:k1] += noise[k0:k1]
