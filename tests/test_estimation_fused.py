"""The fused target estimator: delayed and out-of-order measurements, a biased base, the
marker lost and found, bad input."""

from __future__ import annotations

import math

import numpy as np
import pytest

from stereotrack.errors import InvalidInputError
from stereotrack.estimation.fused_estimator import (
    FusedStatus,
    FusedTargetEstimator,
    FusionSettings,
    UpdateResult,
)
from stereotrack.estimation.fusion_model import joints_rows, motion_matrices, skew

PERIOD_S = 0.012
CAMERA_PERIOD_S = 0.036
PIVOT_M = np.array([3.8, 0.0, 2.6])
VISION_COV_M2 = np.diag([1e-3, 1e-3, 4e-3]) ** 2


def _truth(t: float) -> tuple[np.ndarray, np.ndarray]:
    """A smooth figure at up to ~0.4 m/s about (2.9, 0, 1.4)."""
    w = np.array([1.1, 1.7, 1.3])
    a = np.array([0.15, 0.25, 0.1])
    return (np.array([2.9, 0.0, 1.4]) + a * np.sin(w * t), a * w * np.cos(w * t))


def _believed(p_true: np.ndarray, dx_m: float, dyaw_deg: float) -> np.ndarray:
    """The point the joints give on a base believed at (pivot) while the true base is moved
    by dx_m along x and turned dyaw_deg about z (about the pivot)."""
    c, s = math.cos(math.radians(dyaw_deg)), math.sin(math.radians(dyaw_deg))
    Rz = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    # true = Rz (believed - pivot) + pivot + dx  =>  believed = Rz^T (true - pivot - dx) + pivot
    return Rz.T @ (p_true - PIVOT_M - np.array([dx_m, 0.0, 0.0])) + PIVOT_M


def _run(est: FusedTargetEstimator, duration_s: float, *, joints: bool = True,
         vision: bool = True, base_error=(0.0, 0.0), vision_latency_s=(0.03, 0.11),
         covered=(math.inf, math.inf), seed: int = 0):
    """Drive the estimator as a cell would: joints every period (12 ms late), images every
    camera period arriving after a random latency (so some overtake others); returns the
    control times, the position errors (N, 3) and the statuses."""
    rng = np.random.default_rng(seed)
    pending: list[tuple[float, float, np.ndarray]] = []
    times, errors, statuses, ages = [], [], [], []
    for k in range(int(duration_s / PERIOD_S)):
        t = k * PERIOD_S
        if joints and t >= 0.012:
            p_then, _ = _truth(t - 0.012)
            est.update_joints(t - 0.012, _believed(p_then, *base_error)
                              + rng.normal(0.0, 5e-4, 3))
        if vision and k % round(CAMERA_PERIOD_S / PERIOD_S) == 0 and not (
                covered[0] <= t < covered[1]):
            p_cap, _ = _truth(t)
            z = p_cap + rng.multivariate_normal(np.zeros(3), VISION_COV_M2)
            pending.append((t + rng.uniform(*vision_latency_s), t, z))
        for item in sorted(p for p in pending if p[0] <= t):
            pending.remove(item)
            est.update_vision(item[1], item[2], VISION_COV_M2)
        e = est.predict(t)
        if e is None:
            continue
        times.append(t)
        errors.append(e.p_world_m - _truth(t)[0])
        statuses.append(e.status)
        ages.append(e.vision_age_s)
    return np.array(times), np.array(errors), statuses, np.array(ages)


def test_motion_matrices_match_the_cj_model_per_axis() -> None:
    F, Q = motion_matrices(0.02, 1000.0, 1e-9, 2e-9)
    assert F[0, 3] == pytest.approx(0.02) and F[0, 9] == pytest.approx(0.02 ** 3 / 6)
    assert Q[0, 0] == pytest.approx(1000.0 * 0.02 ** 7 / 252)
    assert Q[15, 15] == pytest.approx(2e-9 * 0.02)
    assert np.all(np.linalg.eigvalsh(Q) > -1e-18)


def test_joints_rows_are_the_derivative_of_eq_1() -> None:
    """z = p - dt + [r]_x dth: finite differences of p_b(x) = the inverse of eq 1."""
    rng = np.random.default_rng(3)
    z = PIVOT_M + rng.normal(size=3)
    H = joints_rows(z, PIVOT_M)
    dth = 1e-6 * rng.normal(size=3)
    dt = 1e-6 * rng.normal(size=3)
    p = z + dt + np.cross(dth, z - PIVOT_M)  # eq 1 with p_b = z
    x = np.zeros(18)
    x[0:3], x[12:15], x[15:18] = p, dt, dth
    assert H @ x == pytest.approx(z, abs=1e-11)
    assert skew(z) @ dth == pytest.approx(np.cross(z, dth))


def test_in_order_and_out_of_order_give_the_same_estimate() -> None:
    """The same measurements, once in time order and once shuffled within the window: the
    same posterior (re-filtering), to rounding."""
    rng = np.random.default_rng(1)
    items = []
    for k in range(60):
        t = k * PERIOD_S
        items.append(("joints", t, _truth(t)[0] + rng.normal(0, 5e-4, 3)))
        if k % 3 == 0:
            items.append(("vision", t, _truth(t)[0] + rng.normal(0, 1e-3, 3)))
    ordered, shuffled = FusedTargetEstimator(), FusedTargetEstimator()
    for kind, t, z in items:
        _feed(ordered, kind, t, z)
    order = np.argsort([t + rng.uniform(0, 0.1) for _, t, _ in items], kind="stable")
    for i in order:
        _feed(shuffled, *items[i])
    a, b = ordered.predict(0.8), shuffled.predict(0.8)
    assert b.p_world_m == pytest.approx(a.p_world_m, abs=1e-9)
    assert b.v_world_m_s == pytest.approx(a.v_world_m_s, abs=1e-7)
    assert shuffled.n_refiltered > 0


def _feed(est: FusedTargetEstimator, kind: str, t: float, z: np.ndarray) -> None:
    if kind == "joints":
        est.update_joints(t, z)
    else:
        est.update_vision(t, z, np.eye(3) * 1e-6)


def test_delayed_out_of_order_images_alone_track_the_target() -> None:
    """Images alone every 36 ms, 30-110 ms late (some overtaken by the next), predicted to
    the control time: after the first second the error's RMS is below 1 cm (the images'
    1 x 1 x 4 mm noise extrapolated 30-150 ms), none refused."""
    est = FusedTargetEstimator(FusionSettings(snap_psd_m2_s7=30.0))
    t, e, statuses, _ = _run(est, 6.0, joints=False)
    n = np.linalg.norm(e[t > 1.0], axis=1)
    assert np.sqrt(np.mean(n ** 2)) < 0.01
    assert est.n_refiltered > 0
    assert est.n_rejected_too_old == 0 and est.n_rejected_gate == 0


def test_a_biased_base_biases_the_joints_not_the_fusion() -> None:
    """The leader's base 2 cm along x and 2 deg about z off: the joints alone keep a bias of
    centimetres; with the images the base error is estimated and the point is right."""
    bias = (0.02, 2.0)
    joints_only = FusedTargetEstimator(FusionSettings(pivot_world_m=tuple(PIVOT_M)))
    t, e_j, _, _ = _run(joints_only, 8.0, vision=False, base_error=bias)
    fused = FusedTargetEstimator(FusionSettings(pivot_world_m=tuple(PIVOT_M)))
    t, e_f, _, _ = _run(fused, 8.0, base_error=bias)
    late = t > 4.0
    assert np.linalg.norm(e_j[late], axis=1).mean() > 0.02
    assert np.linalg.norm(e_f[late], axis=1).max() < 4e-3
    est = fused.predict(t[-1])
    assert est.base_error_rad[2] == pytest.approx(math.radians(2.0), abs=math.radians(0.3))


def test_marker_covered_one_second_coasts_holds_and_reacquires() -> None:
    """Images alone, the marker covered from 2 s to 3 s: COASTING, then HOLDING, then
    TRACKING again within two camera periods plus the latency after the cover goes."""
    est = FusedTargetEstimator(FusionSettings(snap_psd_m2_s7=30.0))
    t, e, statuses, _ = _run(est, 5.0, joints=False, covered=(2.0, 3.0))
    def status_at(t_s: float) -> FusedStatus:
        return statuses[int(np.argmin(np.abs(t - t_s)))]

    assert status_at(1.9) is FusedStatus.TRACKING
    assert status_at(2.3) is FusedStatus.COASTING
    assert status_at(2.9) is FusedStatus.HOLDING
    tracking = np.array([s is FusedStatus.TRACKING for s in statuses])
    back = t[(t > 3.0) & tracking]
    assert back[0] - 3.0 <= 2 * CAMERA_PERIOD_S + 0.08 + PERIOD_S
    n = np.linalg.norm(e[t > back[0] + 0.5], axis=1)
    assert np.sqrt(np.mean(n ** 2)) < 0.01  # as before the cover (the images' own figure)


def test_marker_covered_with_joints_keeps_tracking() -> None:
    """Joints and images, the marker covered 1 s: the estimate stays on the joints
    (TRACKING), the image's age says the marker is lost."""
    est = FusedTargetEstimator()
    t, e, statuses, ages = _run(est, 5.0, covered=(2.0, 3.0))
    gap = (t > 2.2) & (t < 3.0)
    assert all(s is FusedStatus.TRACKING for s, g in zip(statuses, gap, strict=True) if g)
    assert ages[gap].min() > 0.15
    assert np.linalg.norm(e[gap], axis=1).max() < 5e-3


def test_bad_input() -> None:
    est = FusedTargetEstimator()
    assert est.predict(0.0) is None
    assert est.update_vision(0.0, [np.nan, 0, 0], np.eye(3)) is UpdateResult.SKIPPED_NONFINITE
    assert est.update_joints(math.inf, [1.0, 0, 0]) is UpdateResult.SKIPPED_NONFINITE
    assert est.update_command(0.0, [0.1, 0, 0]) is UpdateResult.WAITING
    assert est.predict(0.0) is None
    assert est.n_skipped_nonfinite == 2
    with pytest.raises(InvalidInputError):
        est.update_joints(0.0, [1.0, 2.0])
    with pytest.raises(InvalidInputError):
        est.update_vision(0.0, [1.0, 2.0, 3.0], np.eye(2))
    with pytest.raises(InvalidInputError):
        FusionSettings(joints_noise_m=-1.0)
    assert est.update_joints(1.0, [1.0, 0, 0]) is UpdateResult.ACCEPTED
    assert est.update_joints(0.1, [1.0, 0, 0]) is UpdateResult.REJECTED_TOO_OLD
    for k in range(1, 30):
        est.update_vision(1.0 + k * PERIOD_S, [1.0, 0, 0], np.eye(3) * 1e-6)
    # a jump of 10 cm in one image: refused by the gate, the estimate stays
    assert est.update_vision(1.3, [1.1, 0, 0], np.eye(3) * 1e-6) is UpdateResult.REJECTED_GATE
    assert est.predict(1.35).p_world_m == pytest.approx([1.0, 0, 0], abs=1e-3)
