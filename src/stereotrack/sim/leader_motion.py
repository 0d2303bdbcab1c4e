"""Reference motions for the leader's end effector: r(t) and r_dot(t) sampled at the control rate.

All positions are world coordinates in metres, times in seconds. A motion is sampled once for
the whole run (``sample(t_s) -> (r (K,3), r_dot (K,3))``): the leader does not react to the
follower, so its trajectory can be computed ahead of the follower's closed loop.

* :class:`StaticMotion`: r(t) = r0.
* :class:`ScriptedMotion`: a smooth Lissajous figure about r0, amplitudes in m, frequencies in Hz,
  with a smooth start (a raised-cosine ramp over ``ramp_s``).
* :class:`CsvMotion`: timed positions from a CSV file (columns t_s, x_m, y_m, z_m), interpolated
  linearly, velocity from the interpolant; held at the ends.
* :class:`OperatorMotion`: a seeded, operator-like motion: a gamepad's velocity set-points, held
  for random durations, smoothed the way a jogging robot smooths them (a critically damped
  third-order filter, (s + wn)^3, on the velocity: continuous acceleration and jerk, as a robot's
  jerk-limited motion planner gives), kept inside a box about r0 and below ``max_speed_m_s``.
"""

from __future__ import annotations

import csv
from dataclasses import dataclass
from pathlib import Path
from typing import Protocol

import numpy as np

from stereotrack.errors import InvalidInputError
from stereotrack.validation import finite_vector

__all__ = ["CsvMotion", "LeaderMotion", "OperatorMotion", "ScriptedMotion", "StaticMotion"]


class LeaderMotion(Protocol):
    def sample(self, t_s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """r (K, 3) and r_dot (K, 3) at the times t_s (K,)."""
        ...


@dataclass(frozen=True)
class StaticMotion:
    r0_world_m: np.ndarray

    def sample(self, t_s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        r0 = finite_vector("r0_world_m", self.r0_world_m, 3)
        return np.tile(r0, (t_s.size, 1)), np.zeros((t_s.size, 3))


@dataclass(frozen=True)
class ScriptedMotion:
    r0_world_m: np.ndarray
    amplitude_m: tuple[float, float, float] = (0.25, 0.35, 0.15)
    frequency_hz: tuple[float, float, float] = (0.13, 0.09, 0.17)
    ramp_s: float = 1.0

    def sample(self, t_s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        r0 = finite_vector("r0_world_m", self.r0_world_m, 3)
        a = np.asarray(self.amplitude_m, dtype=float)
        w = 2.0 * np.pi * np.asarray(self.frequency_hz, dtype=float)
        t = t_s[:, None]
        s = np.sin(w * t)
        ds = w * np.cos(w * t)
        # raised-cosine ramp g(t) from 0 to 1 over ramp_s: r = r0 + g a sin(w t)
        if self.ramp_s > 0:
            x = np.clip(t / self.ramp_s, 0.0, 1.0)
            g = 0.5 - 0.5 * np.cos(np.pi * x)
            dg = np.where(x < 1.0, 0.5 * np.pi / self.ramp_s * np.sin(np.pi * x), 0.0)
        else:
            g, dg = np.ones_like(t), np.zeros_like(t)
        return r0 + g * a * s, a * (dg * s + g * ds)


@dataclass(frozen=True)
class CsvMotion:
    path: Path

    def sample(self, t_s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        rows = []
        with open(self.path, newline="") as f:
            for row in csv.reader(f):
                if not row or row[0].strip().startswith("#"):
                    continue
                try:
                    rows.append([float(v) for v in row[:4]])
                except ValueError:
                    if rows:  # a header is allowed only on the first line
                        raise InvalidInputError(str(self.path), "numeric rows t_s,x_m,y_m,z_m",
                                                f"{row}") from None
        data = np.asarray(rows, dtype=float)
        if data.ndim != 2 or data.shape[0] < 2 or data.shape[1] != 4:
            raise InvalidInputError(str(self.path), "at least 2 rows of t_s,x_m,y_m,z_m",
                                    f"shape {data.shape}")
        if not np.all(np.isfinite(data)) or not np.all(np.diff(data[:, 0]) > 0):
            raise InvalidInputError(str(self.path), "finite values, increasing times",
                                    "non-finite values or times not increasing")
        t, P = data[:, 0], data[:, 1:]
        r = np.column_stack([np.interp(t_s, t, P[:, i]) for i in range(3)])
        seg_v = np.diff(P, axis=0) / np.diff(t)[:, None]
        idx = np.clip(np.searchsorted(t, t_s, side="right") - 1, 0, len(t) - 2)
        inside = (t_s >= t[0]) & (t_s < t[-1])
        r_dot = np.where(inside[:, None], seg_v[idx], 0.0)
        return r, r_dot


@dataclass(frozen=True)
class OperatorMotion:
    r0_world_m: np.ndarray
    seed: int = 0
    max_speed_m_s: float = 0.5
    box_half_m: tuple[float, float, float] = (0.3, 0.5, 0.3)
    hold_s: tuple[float, float] = (0.4, 1.5)
    """Range of the time a velocity set-point is held, s."""
    bandwidth_hz: float = 1.0
    """Natural frequency of the smoothing filter."""

    def sample(self, t_s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return self._sample(t_s, compiled=True)

    def _sample(self, t_s: np.ndarray, compiled: bool) -> tuple[np.ndarray, np.ndarray]:
        from stereotrack.fast.operator_motion import operator_kernel

        r0 = finite_vector("r0_world_m", self.r0_world_m, 3)
        if not (self.max_speed_m_s > 0 and np.isfinite(self.max_speed_m_s)):
            raise InvalidInputError("max_speed_m_s", "a finite speed > 0", f"{self.max_speed_m_s}")
        lo, hi = self.hold_s
        if not (0 < lo <= hi):
            raise InvalidInputError("hold_s", "0 < min <= max", f"{self.hold_s}")
        rng = np.random.default_rng(self.seed)
        span = float(t_s[-1] - t_s[0]) if t_s.size else 0.0
        M = int(span / lo) + 2  # enough set-points for the whole run
        direction = rng.normal(size=(M, 3))
        direction /= np.linalg.norm(direction, axis=1)[:, None]
        setpoints = direction * (self.max_speed_m_s * rng.uniform(0.3, 1.0, M))[:, None]
        holds = rng.uniform(lo, hi, M)
        r = np.empty((t_s.size, 3))
        v = np.empty((t_s.size, 3))
        fn = operator_kernel if compiled else operator_kernel.py_func
        fn(np.ascontiguousarray(t_s, dtype=float), r0, np.asarray(self.box_half_m, dtype=float),
           setpoints, holds, 2.0 * np.pi * self.bandwidth_hz, float(self.max_speed_m_s), r, v)
        return r, v
