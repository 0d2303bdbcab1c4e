"""The compiled follower loop (run_follower_fast) against the simulator's Python loop.

``stereotrack.sim.follower.run_follower`` steps the reference PointingController in Python;
the compiled loop must give the same joint trajectory, speeds, task errors and statuses over a
few hundred cycles, with and without the target's velocity, through held cycles, and with the
joint-range loop and the speed limit active.
"""

from __future__ import annotations

import numpy as np
import pytest

from stereotrack import (
    InvalidInputError,
    JointLimitError,
    PointingController,
    load_robot,
    make_task,
)
from stereotrack.fast import FastPointingController
from stereotrack.fast.follower import run_follower_fast
from stereotrack.objectives import JointCentring, StandOffBand, UserGradient
from stereotrack.sim.follower import run_follower

ROBOT = load_robot("kr16_2")
Q0 = np.radians([10.0, -80.0, 90.0, 5.0, 40.0, 3.0])
K = 300


def _trajectory(period_s: float) -> tuple[np.ndarray, np.ndarray]:
    t = np.arange(K) * period_s
    w = np.array([0.9, 0.6, 1.3])
    a = np.array([0.6, 0.9, 0.4])
    p = np.array([1.6, 0.2, 1.1]) + a * np.sin(w * t[:, None])
    return p, a * w * np.cos(w * t[:, None])


def _angles(ref: PointingController, q: np.ndarray, p: np.ndarray) -> np.ndarray:
    return np.array([ref.step_unchecked(q[k], p[k], None).angle_error_rad for k in range(K)])


@pytest.mark.parametrize("with_velocity", [True, False])
@pytest.mark.parametrize("name", ["stereographic", "pan_tilt", "direction"])
def test_same_run_as_the_python_loop(name, with_velocity):
    ref = PointingController(ROBOT, make_task(name), gain_per_s=6.0, period_s=0.012,
                             speed_limit_fraction=0.3, joint_margin_rad=0.2,
                             objectives=(JointCentring(ROBOT.lower_rad, ROBOT.upper_rad),
                                         StandOffBand(0.5, 1.2)))
    p, p_dot = _trajectory(ref.period_s)
    p[100:103] = np.nan  # lost measurements: held cycles
    v = p_dot if with_velocity else None
    expected = run_follower(ref, Q0, p, v)
    got = run_follower_fast(FastPointingController.from_reference(ref), Q0, p, v)
    np.testing.assert_array_equal(got.status, expected.status)
    np.testing.assert_allclose(got.q_rad, expected.q_rad, rtol=0, atol=1e-9)
    np.testing.assert_allclose(got.q_dot_rad_s, expected.q_dot_rad_s, rtol=0, atol=1e-9)
    np.testing.assert_allclose(got.error, expected.error, rtol=0, atol=1e-9)
    np.testing.assert_allclose(got.angle_error_rad, _angles(ref, got.q_rad, p), atol=1e-12)
    assert np.all(got.status[100:103] == 2)  # TARGET_AT_CAMERA
    assert np.all(got.q_dot_rad_s[100:103] == 0.0)


def test_a_reference_controller_is_compiled_and_progress_is_reported():
    ref = PointingController(ROBOT, make_task("stereographic"))
    p, p_dot = _trajectory(ref.period_s)
    calls = []
    got = run_follower_fast(ref, Q0, p, p_dot, progress=lambda k, n: calls.append((k, n)))
    expected = run_follower(ref, Q0, p, p_dot)
    np.testing.assert_allclose(got.q_rad, expected.q_rad, rtol=0, atol=1e-9)
    assert len(calls) >= 10 and calls[0] == (0, K) and all(n == K for _, n in calls)


def test_uncompiled_settings_run_the_same_loop_in_python():
    ref = PointingController(ROBOT, make_task("stereographic"),
                             objectives=(UserGradient(lambda q, los: 0.2 * q),))
    p, p_dot = _trajectory(ref.period_s)
    got = run_follower_fast(ref, Q0, p[:50], p_dot[:50])
    expected = run_follower(ref, Q0, p[:50], p_dot[:50])
    np.testing.assert_array_equal(got.q_rad, expected.q_rad)
    np.testing.assert_array_equal(got.status, expected.status)


def test_bad_arrays_are_refused():
    fast = FastPointingController(ROBOT, make_task("stereographic"))
    p, p_dot = _trajectory(fast.period_s)
    with pytest.raises(InvalidInputError, match="p_world_m"):
        run_follower_fast(fast, Q0, p[:, :2])
    with pytest.raises(InvalidInputError, match="p_dot_world_m_s"):
        run_follower_fast(fast, Q0, p, p_dot[:-1])
    with pytest.raises(JointLimitError):
        run_follower_fast(fast, Q0 + np.array([0.0, 5.0, 0.0, 0.0, 0.0, 0.0]), p)
