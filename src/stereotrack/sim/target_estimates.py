"""The simulator's target estimates: what the controller is given for the leader's point.

``none`` (the paper: the delayed measurement and P = 0), ``exact`` (an oracle: the true p and
p_dot, for reference runs) and ``kalman`` (:class:`~stereotrack.estimation.LeaderEstimator`, a
constant-jerk Kalman filter predicting across the delay; its velocity goes into P, eq 19). Each
maps (t_s, measurements, p_true, v_true, config) to (p, p_dot or None) for the whole run.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from stereotrack.sim.measurement import Measurements

__all__ = ["ESTIMATORS", "KALMAN_MODEL", "STREAMED_ESTIMATORS", "Estimator", "TargetArrays"]

TargetArrays = tuple[np.ndarray, np.ndarray | None]
Estimator = Callable[
    [np.ndarray, Measurements, np.ndarray, np.ndarray, Any], TargetArrays
]


def _estimate_none(t_s, meas, p_true, v_true, config) -> TargetArrays:  # noqa: ANN001
    return meas.p_world_m, None


def _estimate_exact(t_s, meas, p_true, v_true, config) -> TargetArrays:  # noqa: ANN001
    return p_true, v_true


KALMAN_MODEL = "cj"
"""Motion model of the simulator's leader estimator: constant jerk (white snap), which matches a
leader whose motion is jerk-limited (:class:`~stereotrack.sim.leader_motion.OperatorMotion`).
On the tracking scenario's seeds 0-3 (36 ms delay, 0.5 mm noise) it gives maximum angle errors
0.12-0.16 deg, 25-33 times lower than P = 0 (the constant-acceleration model: 18-23 times);
the exact target motion gives 0.011-0.015 deg (see DEFAULT_SNAP_PSD_M2_S7 for why a filter on
positions alone stays this far from it)."""


def _estimate_kalman(t_s, meas, p_true, v_true, config) -> TargetArrays:  # noqa: ANN001
    """The leader estimator fed with each measurement, predicted to the control time t_k."""
    from stereotrack.estimation import LeaderEstimator

    est = LeaderEstimator(KALMAN_MODEL, measurement_noise_m=max(config.noise_m, 1e-4),
                          delay_s=config.delay_s)
    p_hat = np.array(meas.p_world_m, copy=True)
    v_hat = np.zeros_like(p_hat)
    for k in range(t_s.size):
        est.update(float(meas.t_measured_s[k]), meas.p_world_m[k])
        e = est.predict(float(t_s[k]))
        if e is not None:
            p_hat[k], v_hat[k] = e.p_world_m, e.v_world_m_s
    return p_hat, v_hat


STREAMED_ESTIMATORS = frozenset({"none", "exact"})
"""The estimates that hand the measurement or the truth through as they are (the same arrays):
the simulator fills those in while the follower runs (:mod:`stereotrack.sim.pipeline`)."""

ESTIMATORS: dict[str, Estimator] = {
    "none": _estimate_none,
    "exact": _estimate_exact,
    "kalman": _estimate_kalman,
}
"""Target estimators by name: (t_s, measurements, p_true, v_true, config) -> (p, p_dot or None)."""
