"""A target source that estimates the target's velocity from measured positions alone: the
leader estimator (:class:`stereotrack.estimation.LeaderEstimator`, the simulator's constant-jerk
Kalman filter) over another source's positions, predicted to the control time.

    position_at(t) = (p_hat(t), v_hat(t))      (the prediction from every sample up to t)

Each fresh sample of the wrapped source (its position, with the time it was taken: the time
the source says it was fresh) is one measurement; the prediction gives the feedforward P of
eq 8 for a leader whose motion the server does not know (a monitored leader, or the "measured
only" comparison of ``stereotrack cell check``). Until the filter has a prediction, the wrapped
source's own state is returned.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from stereotrack.rsi.pc.targets import TargetSource, TargetState

__all__ = ["EstimatedTarget"]


class EstimatedTarget:
    """Args: inner: the measured source; measurement_noise_m: the filter's noise (its
    quantisation for a robot's AIPos); model: the filter's motion model."""

    def __init__(self, inner: TargetSource, measurement_noise_m: float = 1e-4,
                 model: str = "cj") -> None:
        from stereotrack.estimation import LeaderEstimator

        self.inner = inner
        self.estimator = LeaderEstimator(model, measurement_noise_m=measurement_noise_m)
        self._t_last: float | None = None
        self.measured: TargetState | None = None
        """The wrapped source's state at the last :meth:`position_at` (for a recording)."""

    def poll(self, t_s: float) -> None:
        self.inner.poll(t_s)

    def position_at(self, t_s: float) -> TargetState | None:
        state = self.inner.position_at(t_s)
        self.measured = state
        if state is None:
            return None
        age = self.inner.age_s(t_s)
        t_measured = t_s - age if math.isfinite(age) else t_s
        if self._t_last is None or t_measured > self._t_last:
            self.estimator.update(t_measured, np.asarray(state.p_m, dtype=float))
            self._t_last = t_measured
        e = self.estimator.predict(max(t_s, self._t_last))
        if e is None:
            return TargetState(state.p_m, None)
        return TargetState(e.p_world_m, e.v_world_m_s)

    def age_s(self, t_s: float) -> float:
        return self.inner.age_s(t_s)

    @property
    def samples(self) -> Any:
        """The wrapped source's samples (a leader's: for a viewer), or None."""
        return getattr(self.inner, "samples", None)

    @property
    def endpoint(self) -> Any:
        """The wrapped source's socket (a leader's), or None."""
        return getattr(self.inner, "endpoint", None)

    def filenos(self) -> tuple[int, ...]:
        return self.inner.filenos()

    def summary(self) -> dict[str, Any]:
        return {**self.inner.summary(), "estimator": self.estimator.model.name}

    def close(self) -> None:
        self.inner.close()
