"""The simulator's parts: leader motions, leader arm, measurement, runs and summaries."""

from __future__ import annotations

import math

import numpy as np
import pytest

import stereotrack as st
from stereotrack.sim import (
    CsvMotion,
    MeasurementModel,
    OperatorMotion,
    ScriptedMotion,
    SimConfig,
    StaticMotion,
    paper_cell,
    simulate,
    summarize,
)
from stereotrack.sim.leader_arm import track_reference
from stereotrack.sim.record import write_csv
from stereotrack.sim.summary import first_time_below, summarize_errors

T = np.arange(0, 2001) * 0.01


def test_static_motion_is_constant() -> None:
    r, v = StaticMotion(np.array([1.0, 2.0, 3.0])).sample(T)
    assert np.all(r == [1.0, 2.0, 3.0]) and np.all(v == 0.0)


@pytest.mark.parametrize(
    "motion",
    [ScriptedMotion(np.array([2.0, 0.0, 1.4])), OperatorMotion(np.array([2.0, 0.0, 1.4]), seed=3)],
    ids=["scripted", "operator"],
)
def test_motion_velocity_is_the_derivative_of_position(motion) -> None:
    r, v = motion.sample(T)
    fd = np.gradient(r, T, axis=0)
    assert np.max(np.abs(fd[5:-5] - v[5:-5])) < 0.02 * max(np.abs(v).max(), 1e-9) + 1e-3


def test_operator_motion_is_bounded_seeded_and_smooth() -> None:
    m = OperatorMotion(np.array([2.0, 0.0, 1.4]), seed=5, max_speed_m_s=0.4)
    r, v = m.sample(T)
    r2, _ = OperatorMotion(np.array([2.0, 0.0, 1.4]), seed=5, max_speed_m_s=0.4).sample(T)
    r3, _ = OperatorMotion(np.array([2.0, 0.0, 1.4]), seed=6, max_speed_m_s=0.4).sample(T)
    speed = np.linalg.norm(v, axis=1)
    assert speed.max() <= 0.4 + 1e-12
    assert speed.max() > 0.2  # it does move
    assert np.array_equal(r, r2) and not np.array_equal(r, r3)
    assert np.all(np.abs(r - [2.0, 0.0, 1.4]) < np.array(m.box_half_m) + 0.1)
    accel = np.linalg.norm(np.diff(v, axis=0), axis=1) / 0.01
    assert accel.max() < 10.0  # m/s^2: smooth, no jumps


def test_csv_motion_interpolates_and_rejects_bad_files(tmp_path) -> None:
    good = tmp_path / "p.csv"
    good.write_text("t_s,x_m,y_m,z_m\n0,0,0,0\n1,1,0,0\n2,1,2,0\n")
    r, v = CsvMotion(good).sample(np.array([0.0, 0.5, 1.5, 3.0]))
    assert r[1] == pytest.approx([0.5, 0, 0]) and r[2] == pytest.approx([1, 1, 0])
    assert v[1] == pytest.approx([1, 0, 0]) and v[2] == pytest.approx([0, 2, 0])
    assert r[3] == pytest.approx([1, 2, 0]) and v[3] == pytest.approx([0, 0, 0])
    bad = tmp_path / "bad.csv"
    bad.write_text("0,0,0,0\n0,1,0,0\n")
    with pytest.raises(st.InvalidInputError):
        CsvMotion(bad).sample(T)
    nan = tmp_path / "nan.csv"
    nan.write_text("0,0,0,0\n1,nan,0,0\n")
    with pytest.raises(st.InvalidInputError):
        CsvMotion(nan).sample(T)


def test_leader_arm_tracks_its_reference_within_limits() -> None:
    cell = paper_cell()
    leader = cell.leader
    q0 = np.radians([0.0, -90.0, 90.0, 0.0, 90.0, 0.0])
    r0 = leader.camera_pose(q0)[0]
    t = np.arange(0, 1001) * 0.012
    r, v = OperatorMotion(r0, seed=1, max_speed_m_s=0.5).sample(t)
    run = track_reference(leader, q0, t, r, v)
    assert np.max(np.linalg.norm(run.p_world_m - r, axis=1)) < 0.01
    assert np.all(run.q_rad >= leader.lower_rad - 1e-12)
    assert np.all(run.q_rad <= leader.upper_rad + 1e-12)
    steps = np.abs(np.diff(run.q_rad, axis=0)) / 0.012
    assert np.all(steps <= leader.speed_limit_rad_s * (1 + 1e-9))


def test_measurement_delay_and_noise() -> None:
    t = np.arange(0, 101) * 0.01
    p = np.column_stack([t, 2 * t, np.zeros_like(t)])
    meas = MeasurementModel(delay_s=0.03).measure(t, p)
    assert meas.p_world_m[50] == pytest.approx(p[47])
    assert meas.t_measured_s[50] == pytest.approx(0.47)
    assert meas.p_world_m[0] == pytest.approx(p[0])  # held before the first sample
    noisy = MeasurementModel(noise_m=0.001, seed=1).measure(t, p).p_world_m
    assert 0.0007 < np.std(noisy - p) < 0.0013
    with pytest.raises(st.InvalidInputError):
        MeasurementModel(delay_s=-1.0)


def test_summary_statistics() -> None:
    t = np.arange(0, 11) * 1.0
    e = np.array([10, 5, 2, 0.9, 0.5, 0.05, 0.05, 0.05, 0.05, 0.05, 0.05])
    assert first_time_below(t, e, 1.0) == 3.0
    assert first_time_below(t, e, 0.1) == 5.0
    assert first_time_below(t, e, 0.01) is None
    mx, rms = summarize_errors(t, e, None)
    assert mx == 0.9 and rms == pytest.approx(math.sqrt(np.mean(e[3:] ** 2)))
    assert summarize_errors(t, e + 5, None) == (None, None)


def test_simulate_records_consistent_arrays(tmp_path) -> None:
    res = simulate(SimConfig(scenario="tracking", duration_s=1.2, delay_s=0.024, noise_m=1e-4))
    K = res.q_dot_rad_s.shape[0]
    assert K == 100
    assert res.q_rad.shape == (K + 1, 6) and res.p_world_m.shape == (K + 1, 3)
    assert res.q_leader_rad is not None and res.q_leader_rad.shape == (K + 1, 6)
    assert np.all(np.isfinite(res.angle_error_rad))
    # the joint increments are the commanded speeds times the period
    assert np.allclose(np.diff(res.q_rad, axis=0), res.q_dot_rad_s * 0.012, atol=1e-12)
    s = summarize(res)
    assert s.initial_error_deg < 1e-4  # tracking starts aligned
    path = write_csv(res, tmp_path / "run.csv")
    lines = path.read_text().splitlines()
    assert len(lines) == K + 1
    assert lines[0].split(",")[0] == "t_s" and lines[1].endswith(",ok")


def test_approach_converges_and_tracking_error_grows_with_delay() -> None:
    s = summarize(simulate(SimConfig(scenario="approach")))
    assert s.initial_error_deg > 140.0 and s.final_error_deg < 0.1
    assert s.max_joint_speed_ratio <= 1.0
    fast = summarize(simulate(SimConfig(scenario="tracking", duration_s=6.0)))
    late = summarize(simulate(SimConfig(scenario="tracking", duration_s=6.0, delay_s=0.12)))
    oracle = summarize(simulate(SimConfig(scenario="tracking", duration_s=6.0,
                                          estimator="exact")))
    assert late.max_error_deg_after_settle > fast.max_error_deg_after_settle
    # with the exact target velocity in P (eq 19) the tracking error nearly vanishes
    assert oracle.max_error_deg_after_settle < 0.05 * fast.max_error_deg_after_settle


def test_static_target_at_camera_is_refused() -> None:
    robot = st.load_robot("kr16_2")
    q0 = (0.0, -90.0, 90.0, 0.0, 0.0, 0.0)
    x, _ = robot.camera_pose(np.radians(q0))
    with pytest.raises(st.TargetAtCameraError):
        simulate(SimConfig(scenario="static", q0_deg=q0, target_m=tuple(x)))


@pytest.mark.parametrize(
    "kwargs",
    [{"task": "nope"}, {"scenario": "nope"}, {"estimator": "nope"}, {"gain_per_s": math.nan},
     {"period_s": -1.0}, {"duration_s": 0.0}],
)
def test_bad_configuration_is_refused(kwargs) -> None:
    with pytest.raises(st.StereotrackError):
        SimConfig(**kwargs)


def test_compiled_leader_arm_matches_the_python_loop() -> None:
    cell = paper_cell()
    leader = cell.leader
    q0 = np.radians([0.0, -90.0, 90.0, 0.0, 90.0, 0.0])
    t = np.arange(0, 801) * 0.004
    r, v = OperatorMotion(leader.camera_pose(q0)[0], seed=4, max_speed_m_s=0.5).sample(t)
    ref = track_reference(leader, q0, t, r, v, compiled=False)
    fast = track_reference(leader, q0, t, r, v, compiled=True)
    for a, b in zip(ref, fast, strict=True):
        assert np.max(np.abs(a - b)) < 1e-9


def test_compiled_operator_motion_matches_its_python_loop() -> None:
    m = OperatorMotion(np.array([2.0, 0.0, 1.4]), seed=9)
    for a, b in zip(m._sample(T, compiled=True), m._sample(T, compiled=False), strict=True):
        assert np.max(np.abs(a - b)) < 1e-12


def test_the_leaders_start_and_box_are_settings_of_a_tracking_run():
    from stereotrack.errors import InvalidInputError

    small = simulate(SimConfig(scenario="tracking", duration_s=3.0, leader_box_half_m=(0.05,) * 3,
                               leader_q0_deg=(10.0, -90.0, 90.0, 0.0, 90.0, 0.0)))
    p = small.p_world_m
    assert np.all(np.abs(p - p[0]) < 0.1)  # r0 +- 0.05 m (the filter overshoots a little)
    default = simulate(SimConfig(scenario="tracking", duration_s=3.0))
    assert not np.allclose(default.p_world_m[0], p[0])  # another start: A1 at 10 deg
    with pytest.raises(InvalidInputError, match="leader_box_half_m"):
        SimConfig(scenario="tracking", leader_box_half_m=(0.1, 0.0, 0.1))
