"""A scripted input device: piecewise-constant velocity commands, for tests and demos.

``ScriptedInput(((1.0, (0.2, 0, 0)), (0.5, (0, 0, 0))))`` commands 0.2 m/s along +x for the
first second, then nothing for half a second; after the last segment the command is zero (or
the script starts over with ``loop=True``). Times are measured from the run's start, as the
live runner passes them.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from stereotrack.errors import InvalidInputError

__all__ = ["ScriptedInput"]


class ScriptedInput:
    """Velocity segments (duration_s, (vx, vy, vz) in m/s, world frame)."""

    def __init__(self, segments: Sequence[tuple[float, Sequence[float]]], loop: bool = False
                 ) -> None:
        if not segments:
            raise InvalidInputError("segments", "at least one (duration_s, velocity)", "none")
        durations, velocities = [], []
        for k, (duration, v) in enumerate(segments):
            vel = np.asarray(v, dtype=float)
            if not (np.isfinite(duration) and duration > 0):
                raise InvalidInputError(f"segments[{k}] duration", "a duration > 0 s",
                                        f"{duration}")
            if vel.shape != (3,) or not np.all(np.isfinite(vel)):
                raise InvalidInputError(f"segments[{k}] velocity", "3 finite values in m/s",
                                        f"{vel.tolist()}")
            durations.append(float(duration))
            velocities.append(vel)
        self._ends_s = np.cumsum(durations)
        self._velocities = np.array(velocities)
        self.loop = loop

    @property
    def duration_s(self) -> float:
        return float(self._ends_s[-1])

    def velocity_world_m_s(self, t_s: float) -> np.ndarray:
        if t_s < 0:
            return np.zeros(3)
        if self.loop:
            t_s = t_s % self.duration_s
        k = int(np.searchsorted(self._ends_s, t_s, side="right"))
        return self._velocities[k].copy() if k < len(self._ends_s) else np.zeros(3)

    def close(self) -> None:
        return None
