"""The simulator's leader estimate (constant jerk, DEFAULT_SNAP_PSD_M2_S7) on the motions its
tuning must not lose: a static target, noise, a constant-acceleration motion; and its figure on
the tracking scenario."""

from __future__ import annotations

import numpy as np
import pytest

from stereotrack.estimation import EstimatorStatus, LeaderEstimator
from stereotrack.sim import SimConfig, simulate, summarize

PERIOD_S = 0.012
DELAY_S = 0.036
NOISE_M = 5e-4


def _run(truth, seed: int, duration_s: float, noise_m: float = NOISE_M):
    """Measurements every period, arriving DELAY_S late; the prediction to the arrival time.
    Returns the arrival times and the position / velocity errors (N, 3)."""
    rng = np.random.default_rng(seed)
    est = LeaderEstimator("cj", measurement_noise_m=noise_m, delay_s=DELAY_S)
    t_now = np.arange(DELAY_S, duration_s, PERIOD_S)
    ep, ev = np.empty((t_now.size, 3)), np.empty((t_now.size, 3))
    for k, t in enumerate(t_now):
        p_then, _ = truth(t - DELAY_S)
        est.update_received(t, p_then + rng.normal(0.0, noise_m, 3))
        e = est.predict(t)
        p, v = truth(t)
        ep[k], ev[k] = e.p_world_m - p, e.v_world_m_s - v
    assert e.status is EstimatorStatus.TRACKING
    return t_now, ep, ev


def _static(t):
    return np.array([2.0, 0.3, 1.2]), np.zeros(3)


def test_static_target_converges_and_stays_put() -> None:
    """Noise-free: the estimate is the target to 1e-9 m and at rest."""
    t, ep, ev = _run(_static, 0, 3.0, noise_m=1e-12)
    assert np.abs(ep[-1]).max() < 1e-9 and np.abs(ev[-1]).max() < 1e-6


def test_error_under_noise_is_bounded_on_a_static_target() -> None:
    """0.5 mm noise per coordinate, predicted 36 ms ahead: after 2 s the position's RMS error
    is below 2 mm and its speed's below 55 mm/s (measured 1.83 mm and 48 mm/s; 2.19 mm and
    64 mm/s with the former tuning of 3000: extrapolating across the delay makes the estimate
    noisier than the raw 0.87 mm), no sample past 5 mm."""
    t, ep, ev = _run(_static, 1, 12.0)
    late = t > 2.0
    rms_p = np.sqrt(np.mean(np.sum(ep[late] ** 2, axis=1)))
    rms_v = np.sqrt(np.mean(np.sum(ev[late] ** 2, axis=1)))
    assert rms_p < 2.0e-3, rms_p
    assert rms_v < 0.055, rms_v
    assert np.linalg.norm(ep[late], axis=1).max() < 5e-3


def test_constant_acceleration_motion_is_followed_without_lag() -> None:
    """p = p0 + v0 t + a t^2 / 2 (a constant acceleration of 0.6 m/s^2, the speed reaching
    2 m/s): the model has a state for it, so no lag is left after settling; the error stays
    within the noise's share (as on the static target: 1.78 mm, 47 mm/s measured)."""
    p0, v0, a = np.array([1.5, 0.0, 1.0]), np.array([0.1, -0.2, 0.0]), np.array([0.4, 0.3, -0.3])

    def truth(t):
        return p0 + v0 * t + 0.5 * a * t * t, v0 + a * t

    t, ep, ev = _run(truth, 2, 6.0)
    late = t > 2.0
    assert np.linalg.norm(np.mean(ep[late], axis=0)) < 2e-4  # no bias (lag)
    assert np.sqrt(np.mean(np.sum(ep[late] ** 2, axis=1))) < 2.0e-3
    assert np.sqrt(np.mean(np.sum(ev[late] ** 2, axis=1))) < 0.055
    assert np.linalg.norm(truth(t[-1])[1]) > 2.0  # the motion is not trivial


@pytest.mark.parametrize("seed", [1])
def test_tracking_scenario_figure(seed: int) -> None:
    """The tracking scenario (the report's settings, 8 s): the Kalman estimate's maximum error
    after settling below 0.15 deg (0.12 measured; 0.19 with the former tuning of 3000)."""
    s = summarize(simulate(SimConfig(scenario="tracking", estimator="kalman", delay_s=DELAY_S,
                                     noise_m=NOISE_M, duration_s=8.0, seed=seed)))
    assert s.max_error_deg_after_settle < 0.15
