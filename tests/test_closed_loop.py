"""Closed-loop claims of the paper, checked by simulation (issue 2's behavioural tests)."""

from __future__ import annotations

import math

import numpy as np
import pytest

import stereotrack as st
from stereotrack.sim import SimConfig, angle_errors_rad, make_controller, run_follower
from stereotrack.sim.trials import random_trials


@pytest.fixture(scope="module")
def robot() -> st.Robot:
    return st.load_robot("kr16_2")


def _target_at_angle(robot: st.Robot, q: np.ndarray, theta: float, phi: float, d: float):
    x, R = robot.camera_pose(q)
    direction = np.array([math.sin(theta) * math.cos(phi), math.sin(theta) * math.sin(phi),
                          math.cos(theta)])
    return x + d * (R @ direction)


def test_static_target_error_decays_exponentially(robot: st.Robot) -> None:
    """Static target, no saturation: |Psi(t)| = |Psi(0)| exp(-Kp t) (eq 8 premultiplied by Jt)."""
    kp, period = 2.0, 0.001
    cfg = SimConfig(task="stereographic", gain_per_s=kp, period_s=period,
                    joint_centring_gain_per_s=0.5, stand_off_m=(0.5, 4.0))
    ctrl = make_controller(robot, cfg)
    q0 = np.radians([10.0, -80.0, 100.0, 20.0, 30.0, 40.0])
    p = _target_at_angle(robot, q0, math.radians(40.0), 0.7, 1.6)
    K = 2500
    run = run_follower(ctrl, q0, np.tile(p, (K, 1)))
    ratio = np.max(np.abs(run.q_dot_rad_s) / robot.speed_limit_rad_s)
    assert ratio < 1.0, "the test needs a run without speed saturation"
    norm = np.linalg.norm(run.error, axis=1)
    t = np.arange(K) * period
    expected = norm[0] * np.exp(-kp * t)
    for k in (500, 1000, 1500, 2400):
        assert norm[k] == pytest.approx(expected[k], rel=0.01)


def test_exponential_decay_breaks_without_the_right_gain(robot: st.Robot) -> None:
    """The decay rate is Kp: a run with another gain does not match exp(-2 t) (the check bites)."""
    ctrl = make_controller(robot, SimConfig(gain_per_s=3.0, period_s=0.001))
    q0 = np.radians([10.0, -80.0, 100.0, 20.0, 30.0, 40.0])
    p = _target_at_angle(robot, q0, math.radians(40.0), 0.7, 1.6)
    run = run_follower(ctrl, q0, np.tile(p, (1000, 1)))
    norm = np.linalg.norm(run.error, axis=1)
    assert norm[999] < 0.9 * norm[0] * math.exp(-2.0 * 0.999)


def _final_errors_deg(robot: st.Robot, task: str, q0, targets, steps: int) -> np.ndarray:
    ctrl = make_controller(robot, SimConfig(task=task, gain_per_s=4.0, period_s=0.012))
    out = np.empty(len(q0))
    for i in range(len(q0)):
        run = run_follower(ctrl, q0[i], np.tile(targets[i], (steps, 1)))
        out[i] = math.degrees(angle_errors_rad(robot, run.q_rad[-1:], targets[i][None])[0])
    return out


N_STARTS = 80
"""A small version of the report's Monte Carlo section (10000 trials; 200 at size "small"); this
seed's 80 include three starts more than 175 deg off, 43 beyond 95 and 30 below 85 deg."""


@pytest.fixture(scope="module")
def starts(robot: st.Robot):
    """Starts in the inner 80% of every joint range; targets 0..179 deg off, 1..2.5 m away."""
    return random_trials(robot, N_STARTS, seed=2026)


def test_stereographic_converges_from_every_start(robot: st.Robot, starts) -> None:
    q0, targets, initial_deg = starts
    assert initial_deg.max() > 175.0
    final = _final_errors_deg(robot, "stereographic", q0, targets, steps=700)
    assert np.all(final < 0.5), f"not converged: {np.flatnonzero(final >= 0.5)}"


@pytest.mark.parametrize("task", ["orthographic", "perspective"])
def test_orthographic_and_perspective_settle_wrong_from_behind(
    robot: st.Robot, starts, task: str
) -> None:
    """Beyond 90 degrees they settle 180 degrees wrong; below 90 they converge (Section III)."""
    q0, targets, initial_deg = starts
    behind = initial_deg > 95.0
    front = initial_deg < 85.0
    final = _final_errors_deg(robot, task, q0, targets, steps=700)
    assert np.all(final[behind] > 179.0)
    assert np.all(final[front] < 0.5)
