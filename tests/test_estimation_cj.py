"""The constant-jerk (white-snap) motion model and its use in the simulator's estimator."""

from __future__ import annotations

import numpy as np
import pytest

from stereotrack.estimation import LeaderEstimator
from stereotrack.estimation.models import process_noise, transition
from stereotrack.sim import SimConfig, simulate, summarize


def test_general_formulas_reduce_to_the_closed_forms() -> None:
    h, q = 0.012, 2.0
    F = transition(3, h, np.zeros((3, 3)))
    assert F == pytest.approx(np.array([[1, h, h * h / 2], [0, 1, h], [0, 0, 1]]))
    Q = process_noise(3, q, h, np.zeros((3, 3)))
    expected = q * np.array([[h**5 / 20, h**4 / 8, h**3 / 6], [h**4 / 8, h**3 / 3, h**2 / 2],
                             [h**3 / 6, h**2 / 2, h]])
    assert Q == pytest.approx(expected, rel=1e-12)
    F4 = transition(4, h, np.zeros((4, 4)))
    assert F4[0, 3] == pytest.approx(h**3 / 6) and F4[1, 3] == pytest.approx(h * h / 2)
    Q4 = process_noise(4, q, h, np.zeros((4, 4)))
    assert Q4[0, 0] == pytest.approx(q * h**7 / 252) and Q4[3, 3] == pytest.approx(q * h)
    assert np.all(np.linalg.eigvalsh(Q4) > -1e-30)  # a covariance


def test_cj_tracks_a_constant_jerk_motion_without_lag() -> None:
    rng = np.random.default_rng(0)
    t = np.arange(400) * 0.012
    jerk = np.array([0.5, -0.3, 0.2])
    p = np.outer(t**3 / 6, jerk) + np.array([1.0, 0.0, 1.0])
    v = np.outer(t**2 / 2, jerk)
    est = LeaderEstimator("cj", measurement_noise_m=5e-4)
    for k in range(t.size):
        est.update(t[k], p[k] + rng.normal(scale=5e-4, size=3))
    e = est.predict(t[-1] + 0.036)
    t_end = t[-1] + 0.036
    assert e.p_world_m == pytest.approx(jerk * t_end**3 / 6 + [1.0, 0.0, 1.0], abs=2e-3)
    assert e.v_world_m_s == pytest.approx(jerk * t_end**2 / 2, rel=0.02)
    assert np.linalg.norm(v[-1]) > 0.5  # the motion is not trivial


def test_wrong_psd_keyword_is_refused() -> None:
    from stereotrack.errors import InvalidInputError

    with pytest.raises(InvalidInputError):
        LeaderEstimator("cj", jerk_psd_m2_s5=1.0)


def test_estimator_cuts_the_tracking_error_twentyfold() -> None:
    """Issue 3's target on a short version of the default tracking scenario."""
    kw = dict(scenario="tracking", delay_s=0.036, noise_m=0.0005, duration_s=8.0)
    paper = summarize(simulate(SimConfig(estimator="none", **kw)))
    kalman = summarize(simulate(SimConfig(estimator="kalman", **kw)))
    assert paper.max_error_deg_after_settle > 20 * kalman.max_error_deg_after_settle
    assert paper.rms_error_deg_after_settle > 20 * kalman.rms_error_deg_after_settle
