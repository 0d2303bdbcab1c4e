"""The stall-recovery supervisor: trapped trials converge, normal ones are untouched."""

from __future__ import annotations

import numpy as np
import pytest

from stereotrack.controller import ControlStatus
from stereotrack.errors import InvalidInputError, StereotrackError
from stereotrack.robot import load_robot
from stereotrack.sim import SimConfig, make_controller, run_follower
from stereotrack.sim.simulator import angle_errors_rad
from stereotrack.sim.trials import random_trials
from stereotrack.stall_recovery import RecoveryMode, StallRecovery

TRAPPED = (41, 6372)
"""Trials of random_trials(kr16_2, 10000, seed=2026) the bare controller does not converge on
(stuck at 18.5 and 11.8 deg with A2, A3 and A5 (and A1) at their range limits)."""
NORMAL = (0, 1, 2, 3)
STEPS = 700


@pytest.fixture(scope="module")
def setup():
    robot = load_robot("kr16_2")
    trials = random_trials(robot, 10000, seed=2026)
    controller = make_controller(robot, SimConfig(task="stereographic"))
    return robot, trials, controller


def _final_deg(robot, run, p) -> float:
    return float(np.degrees(angle_errors_rad(robot, run.q_rad[-1:], p[None]))[0])


@pytest.mark.parametrize("i", TRAPPED)
def test_trapped_trial_converges_with_the_supervisor_and_not_without(setup, i) -> None:
    robot, trials, controller = setup
    P = np.tile(trials.p_world_m[i], (STEPS, 1))
    bare = run_follower(controller, trials.q0_rad[i], P)
    assert _final_deg(robot, bare, trials.p_world_m[i]) > 5.0
    sup = StallRecovery(controller)
    run = run_follower(sup, trials.q0_rad[i], P)
    assert _final_deg(robot, run, trials.p_world_m[i]) < 0.5
    assert sup.state.recoveries == 1
    assert sup.state.mode is RecoveryMode.WATCHING
    k = sup.state.stall_cycles[0]
    assert np.array_equal(run.q_rad[: k + 2], bare.q_rad[: k + 2])  # identical up to the stall


def test_commands_stay_in_the_range_and_speed_limits(setup) -> None:
    robot, trials, controller = setup
    i = TRAPPED[0]
    sup = StallRecovery(controller)
    q, p = trials.q0_rad[i].copy(), trials.p_world_m[i]
    modes = set()
    for _ in range(STEPS):
        step = sup.step(q, p)
        modes.add(sup.state.mode)
        assert np.all(np.isfinite(step.q_dot_rad_s)) and np.isfinite(step.angle_error_rad)
        assert np.all(np.abs(step.q_dot_rad_s) <= controller.speed_limit_rad_s * (1 + 1e-12))
        assert np.all(step.q_next_rad >= robot.lower_rad - 1e-12)
        assert np.all(step.q_next_rad <= robot.upper_rad + 1e-12)
        assert np.allclose(step.q_next_rad, q + step.q_dot_rad_s * controller.period_s,
                           rtol=0, atol=1e-15)
        q = np.clip(step.q_next_rad, robot.lower_rad, robot.upper_rad)
    assert modes == {RecoveryMode.WATCHING, RecoveryMode.ESCAPING}
    assert np.degrees(step.angle_error_rad) < 0.5


@pytest.mark.parametrize("i", NORMAL)
def test_normal_trial_is_bit_identical(setup, i) -> None:
    _, trials, controller = setup
    P = np.tile(trials.p_world_m[i], (STEPS, 1))
    bare = run_follower(controller, trials.q0_rad[i], P)
    sup = StallRecovery(controller)
    run = run_follower(sup, trials.q0_rad[i], P)
    assert sup.state.recoveries == 0
    assert np.array_equal(run.q_rad, bare.q_rad)
    assert np.array_equal(run.status, bare.status)


def test_deterministic_and_reset(setup) -> None:
    _, trials, controller = setup
    i = TRAPPED[1]
    P = np.tile(trials.p_world_m[i], (STEPS, 1))
    sup = StallRecovery(controller)
    a = run_follower(sup, trials.q0_rad[i], P)
    state = sup.state
    sup.reset()
    assert sup.state.recoveries == 0 and sup.state.mode is RecoveryMode.WATCHING
    b = run_follower(sup, trials.q0_rad[i], P)
    assert np.array_equal(a.q_rad, b.q_rad)
    assert sup.state == state


def test_no_recovery_when_not_allowed(setup) -> None:
    robot, trials, controller = setup
    i = TRAPPED[0]
    P = np.tile(trials.p_world_m[i], (STEPS, 1))
    run = run_follower(StallRecovery(controller, max_recoveries=0), trials.q0_rad[i], P)
    assert np.array_equal(run.q_rad, run_follower(controller, trials.q0_rad[i], P).q_rad)


def test_holds_still_without_a_line_of_sight_during_a_recovery(setup) -> None:
    robot, trials, controller = setup
    i = TRAPPED[0]
    sup = StallRecovery(controller)
    q, p = trials.q0_rad[i].copy(), trials.p_world_m[i]
    while sup.state.mode is not RecoveryMode.ESCAPING:
        q = sup.step_unchecked(q, p, None).q_next_rad
    x, _ = robot.camera_pose(q)
    step = sup.step(q, x)
    assert step.status is ControlStatus.TARGET_AT_CAMERA
    assert np.array_equal(step.q_dot_rad_s, np.zeros(robot.n_joints))


def test_bad_input_is_rejected_as_by_the_controller(setup) -> None:
    robot, trials, controller = setup
    sup = StallRecovery(controller)
    q, p = trials.q0_rad[0], trials.p_world_m[0]
    far = q.copy()
    far[1] = robot.upper_rad[1] + 0.1
    for args in ((q[:5], p), (q, p[:2]), (np.full(6, np.nan), p), (q, [np.nan, 0, 0]),
                 (q, p, [0.0, np.inf, 0.0]), (far, p)):
        with pytest.raises(StereotrackError) as expected:
            controller.step(*args)
        with pytest.raises(type(expected.value)) as got:
            sup.step(*args)
        assert str(got.value) == str(expected.value)
    for kwargs in ({"window_s": 0.0}, {"stall_error_deg": np.nan}, {"max_recoveries": -1},
                   {"escape_gain_per_s": -1.0}):
        with pytest.raises(InvalidInputError):
            StallRecovery(controller, **kwargs)
