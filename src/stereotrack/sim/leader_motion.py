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

__all__ = ["CsvMotion", "LeaderMotion", "OperatorMotion", "ScriptedMotion", "StaticMotion"]


class LeaderMotion(Protocol):
    def sample(self, t_s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """r (K, 3) and r_dot (K, 3) at the times t_s (K,)."""
        ...


def _point(name: str, v: object) -> np.ndarray:
    a = np.asarray(v, dtype=float)
    if a.shape != (3,) or not np.all(np.isfinite(a)):
        raise InvalidInputError(name, "3 finite coordinates in m", f"{a.tolist()}")
    return a


@dataclass(frozen=True)
class StaticMotion:
    r0_world_m: np.ndarray

    def sample(self, t_s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        r0 = _point("r0_world_m", self.r0_world_m)
        return np.tile(r0, (t_s.size, 1)), np.zeros((t_s.size, 3))


@dataclass(frozen=True)
class ScriptedMotion:
    r0_world_m: np.ndarray
    amplitude_m: tuple[float, float, float] = (0.25, 0.35, 0.15)
    frequency_hz: tuple[float, float, float] = (0.13, 0.09, 0.17)
    ramp_s: float = 1.0

    def sample(self, t_s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        r0 = _point("r0_world_m", self.r0_world_m)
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
        r0 = _point("r0_world_m", self.r0_world_m)
        if not (self.max_speed_m_s > 0 and np.isfinite(self.max_speed_m_s)):
            raise InvalidInputError("max_speed_m_s", "a finite speed > 0", f"{self.max_speed_m_s}")
        rng = np.random.default_rng(self.seed)
        box = np.asarray(self.box_half_m, dtype=float)
        K = t_s.size
        r = np.empty((K, 3))
        v = np.empty((K, 3))
        pos, vel, acc, jerk = r0.copy(), np.zeros(3), np.zeros(3), np.zeros(3)
        setpoint = np.zeros(3)
        next_change = 0.0
        wn = 2.0 * np.pi * self.bandwidth_hz
        for k in range(K):
            t = t_s[k]
            dt = t_s[k] - t_s[k - 1] if k else 0.0
            if t >= next_change:
                direction = rng.normal(size=3)
                direction /= np.linalg.norm(direction)
                setpoint = direction * self.max_speed_m_s * rng.uniform(0.3, 1.0)
                next_change = t + rng.uniform(*self.hold_s)
            # steer back inside the box: reverse the set-point's outward components, looking
            # ahead by the filter's lag (about 3 / wn) so that the leader turns before the wall
            offset = pos + (3.0 / wn) * vel - r0
            out = np.abs(offset) > 0.8 * box
            setpoint = np.where(out & (np.sign(setpoint) == np.sign(offset)), -setpoint, setpoint)
            # critically damped third-order filter on the velocity:
            # v''' = wn^3 (s - v) - 3 wn^2 v' - 3 wn v'', poles at -wn (triple)
            if dt > 0:
                snap = wn**3 * (setpoint - vel) - 3.0 * wn * wn * acc - 3.0 * wn * jerk
                jerk = jerk + dt * snap
                acc = acc + dt * jerk
                vel = vel + dt * acc
                speed = float(np.linalg.norm(vel))
                if speed > self.max_speed_m_s:
                    vel *= self.max_speed_m_s / speed
                pos = pos + dt * vel
            r[k], v[k] = pos, vel
        return r, v
