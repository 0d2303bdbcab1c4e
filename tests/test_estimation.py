"""The leader-state estimator: convergence, prediction across the delay, consistency, bad input."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from stereotrack.errors import InvalidInputError, UnknownNameError
from stereotrack.estimation import EstimatorStatus, LeaderEstimator, UpdateStatus
from stereotrack.estimation.models import (
    filter_bandwidth_rad_s,
    process_noise,
    process_psd_for_bandwidth,
    transition,
)

PERIOD_S = 0.012
DELAY_S = 0.036  # three periods
NOISE_M = 5e-4
CENTRE_M = np.array([1.5, 0.0, 1.0])


def _sinusoid(t):
    A, w, ph = np.array([0.25, 0.2, 0.15]), np.array([1.3, 1.7, 2.3]), np.array([0.0, 1.0, 2.0])
    return CENTRE_M + A * np.sin(w * t + ph), A * w * np.cos(w * t + ph)


def _constant_velocity(t):
    v = np.array([0.3, -0.2, 0.1])
    return CENTRE_M + v * t, v


def _track(est, truth, seed, duration_s=12.0, settle_s=3.0):
    """Measurements taken every period arrive DELAY_S later; at each arrival predict to now.

    Returns RMS and max over t > settle_s of: predicted position error, predicted velocity
    error, and the error of using the raw delayed measurement as the current position.
    """
    rng = np.random.default_rng(seed)
    ep, ev, eraw = [], [], []
    for t_now in np.arange(DELAY_S, duration_s, PERIOD_S):
        p_meas, _ = truth(t_now - DELAY_S)
        z = p_meas + rng.normal(0.0, NOISE_M, 3)
        assert est.update_received(t_now, z) is UpdateStatus.ACCEPTED
        e = est.predict(t_now)
        p, v = truth(t_now)
        if t_now > settle_s:
            ep.append(np.linalg.norm(e.p_world_m - p))
            ev.append(np.linalg.norm(e.v_world_m_s - v))
            eraw.append(np.linalg.norm(z - p))
    rms = {k: math.sqrt(np.mean(np.square(a))) for k, a in (("p", ep), ("v", ev), ("raw", eraw))}
    mx = {k: float(np.max(a)) for k, a in (("p", ep), ("v", ev), ("raw", eraw))}
    return rms, mx


# -- models ---------------------------------------------------------------------------------
@given(st.sampled_from([2, 3]), st.floats(1e-4, 0.5), st.floats(1e-4, 0.5), st.floats(0.01, 100))
def test_discretization_is_exact_semigroup(n, h1, h2, q):
    """F(h1 + h2) = F(h2) F(h1); Q(h1 + h2) = F(h2) Q(h1) F(h2)^T + Q(h2)."""
    F1, F2, F12 = (transition(n, h, np.empty((n, n))) for h in (h1, h2, h1 + h2))
    Q1, Q2, Q12 = (process_noise(n, q, h, np.empty((n, n))) for h in (h1, h2, h1 + h2))
    np.testing.assert_allclose(F2 @ F1, F12, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(F2 @ Q1 @ F2.T + Q2, Q12, rtol=1e-9, atol=1e-18)
    assert np.all(np.linalg.eigvalsh(Q12) > -1e-18)


def test_bandwidth_conversion_round_trips():
    q = process_psd_for_bandwidth(3, 26.0, NOISE_M, PERIOD_S)
    assert filter_bandwidth_rad_s(3, q, NOISE_M, PERIOD_S) == pytest.approx(26.0)


# -- convergence and prediction -------------------------------------------------------------
@pytest.mark.parametrize("model", ["ca", "cv"])
def test_constant_velocity_converges(model):
    est = LeaderEstimator(model, measurement_noise_m=NOISE_M, delay_s=DELAY_S)
    rms, mx = _track(est, _constant_velocity, seed=1)
    assert rms["v"] < 0.03 and mx["v"] < 0.08  # m/s, against 0.37 m/s
    assert rms["p"] < 2e-3
    assert rms["raw"] > 8 * rms["p"]  # the delayed measurement lags 13 mm


def test_sinusoid_ca_predicts_across_the_delay():
    est = LeaderEstimator("ca", measurement_noise_m=NOISE_M, delay_s=DELAY_S)
    rms, mx = _track(est, _sinusoid, seed=2)
    assert rms["v"] < 0.03 and mx["v"] < 0.08  # against up to 0.58 m/s
    assert rms["raw"] > 10 * rms["p"] and mx["raw"] > 5 * mx["p"]


def test_ca_beats_cv_on_the_sinusoid_with_a_smooth_tuning():
    results = {}
    for model, kw in (("ca", {"jerk_psd_m2_s5": 0.1}), ("cv", {"accel_psd_m2_s3": 0.1})):
        est = LeaderEstimator(model, measurement_noise_m=NOISE_M, delay_s=DELAY_S, **kw)
        results[model] = _track(est, _sinusoid, seed=3)[0]
    assert results["ca"]["p"] < 0.7 * results["cv"]["p"]
    assert results["ca"]["v"] < 0.7 * results["cv"]["v"]


# -- consistency ----------------------------------------------------------------------------
def _chi2_band(dof, runs, z=2.58):
    """Wilson-Hilferty 99% band of the mean of `runs` chi^2(dof) values."""
    k = dof * runs
    lo, hi = (k * (1 - 2 / (9 * k) + s * z * math.sqrt(2 / (9 * k))) ** 3 / runs for s in (-1, 1))
    return lo, hi


@pytest.mark.parametrize("model", ["ca", "cv"])
def test_nees_of_prediction_is_consistent_on_model_generated_motion(model):
    """Truth drawn from the filter's own model (the exact discretization), irregular sampling:
    the NEES of the state predicted across the delay averages to its dimension."""
    n = 3 if model == "ca" else 2
    q, v0, a0 = (10.0, 0.5, 1.0) if model == "ca" else (0.5, 0.5, 0.0)
    runs, steps, lag = 40, 120, 3
    kw = {"jerk_psd_m2_s5": q} if model == "ca" else {"accel_psd_m2_s3": q}
    nees = np.zeros((runs, steps - lag))
    F, Q = np.empty((n, n)), np.empty((n, n))
    for r in range(runs):
        rng = np.random.default_rng(100 + r)
        est = LeaderEstimator(model, measurement_noise_m=NOISE_M, initial_velocity_std_m_s=v0,
                              initial_accel_std_m_s2=max(a0, 1e-9), **kw)
        dt = rng.uniform(0.5, 1.5, steps) * PERIOD_S
        t = np.cumsum(dt)
        x = np.zeros((steps, n, 3))
        x[0, 0] = CENTRE_M
        x[0, 1] = rng.normal(0, v0, 3)
        if n == 3:
            x[0, 2] = rng.normal(0, a0, 3)
        for k in range(1, steps):
            transition(n, dt[k], F)
            L = np.linalg.cholesky(process_noise(n, q, dt[k], Q) + 1e-30 * np.eye(n))
            x[k] = F @ x[k - 1] + L @ rng.normal(size=(n, 3))
        z = x[:, 0] + rng.normal(0, NOISE_M, (steps, 3))
        for k in range(steps):
            est.update(t[k], z[k])
            if k + lag < steps:  # the state at t[k + lag] from the data up to t[k]
                e = est.predict(t[k + lag])
                state = np.vstack([e.p_world_m, e.v_world_m_s, e.a_world_m_s2][:n])
                err = state - x[k + lag]
                Pinv = np.linalg.inv(e.axis_covariance)
                nees[r, k] = float(np.einsum("ia,ij,ja->", err, Pinv, err))
    mean_per_step = nees.mean(axis=0)
    lo, hi = _chi2_band(3 * n, runs)
    inside = np.mean((mean_per_step > lo) & (mean_per_step < hi))
    assert inside > 0.9
    assert 0.85 * 3 * n < nees.mean() < 1.15 * 3 * n


# -- bad input and states -------------------------------------------------------------------
def test_no_data_then_initializing_then_tracking_and_stale():
    est = LeaderEstimator("ca", delay_s=DELAY_S, max_horizon_s=0.2)
    assert est.status is EstimatorStatus.NO_DATA and est.predict(1.0) is None
    est.update(0.0, CENTRE_M)
    assert est.status is EstimatorStatus.INITIALIZING
    assert est.predict(0.01).status is EstimatorStatus.INITIALIZING
    est.update(0.012, CENTRE_M)
    est.update(0.024, CENTRE_M)
    assert est.status is EstimatorStatus.TRACKING
    e = est.predict(0.03)
    assert e.status is EstimatorStatus.TRACKING and e.horizon_s == pytest.approx(0.006)
    assert est.predict(0.5).status is EstimatorStatus.STALE
    est.reset()
    assert est.status is EstimatorStatus.NO_DATA and est.n_accepted == 0


def test_nonfinite_measurement_is_skipped_and_counted_not_absorbed():
    est = LeaderEstimator("ca")
    for k in range(10):
        est.update(k * PERIOD_S, CENTRE_M + [0.01 * k, 0, 0])
    before = est.predict(0.2)
    for bad in ([np.nan, 0, 0], [0, np.inf, 0]):
        assert est.update(0.15, np.array(bad, float)) is UpdateStatus.SKIPPED_NONFINITE
    assert est.update(math.nan, CENTRE_M) is UpdateStatus.SKIPPED_NONFINITE
    after = est.predict(0.2)
    assert est.n_skipped_nonfinite == 3 and est.n_accepted == 10
    np.testing.assert_array_equal(before.p_world_m, after.p_world_m)
    np.testing.assert_array_equal(before.axis_covariance, after.axis_covariance)
    assert np.all(np.isfinite(after.v_world_m_s))


def test_out_of_order_and_duplicate_time_stamps_are_rejected():
    est = LeaderEstimator("cv")
    est.update(1.0, CENTRE_M)
    est.update(1.1, CENTRE_M)
    before = est.predict(1.2)
    assert est.update(1.05, CENTRE_M + 1.0) is UpdateStatus.REJECTED_OUT_OF_ORDER
    assert est.update(1.1, CENTRE_M + 1.0) is UpdateStatus.REJECTED_OUT_OF_ORDER
    assert est.n_rejected_out_of_order == 2 and est.last_measurement_time_s == 1.1
    np.testing.assert_array_equal(est.predict(1.2).p_world_m, before.p_world_m)


def test_programming_errors_raise():
    est = LeaderEstimator("ca")
    with pytest.raises(InvalidInputError):
        est.update(0.0, np.zeros(2))
    est.update(1.0, CENTRE_M)
    with pytest.raises(InvalidInputError):
        est.predict(0.5)  # before the last measurement
    with pytest.raises(InvalidInputError):
        est.predict(math.nan)
    with pytest.raises(UnknownNameError):
        LeaderEstimator("singer")
    with pytest.raises(InvalidInputError):
        LeaderEstimator("ca", accel_psd_m2_s3=1.0)
    with pytest.raises(InvalidInputError):
        LeaderEstimator("cv", jerk_psd_m2_s5=1.0)
    for kw in ({"measurement_noise_m": 0.0}, {"delay_s": -0.01}, {"jerk_psd_m2_s5": math.nan}):
        with pytest.raises(InvalidInputError):
            LeaderEstimator("ca", **kw)


def test_covariance_stays_symmetric_positive_definite_over_a_long_run():
    est = LeaderEstimator("ca", jerk_psd_m2_s5=1e-3)
    rng = np.random.default_rng(5)
    for k in range(5000):
        est.update(k * 0.004, CENTRE_M + rng.normal(0, NOISE_M, 3))
    P = est.predict(5000 * 0.004).axis_covariance
    np.testing.assert_allclose(P, P.T, rtol=0, atol=1e-18)
    assert np.all(np.linalg.eigvalsh(P) > 0)
    assert 0 < est.last_nis < 30
