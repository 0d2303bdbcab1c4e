"""The avoidance terms: the velocity damper's bound, the repulsive velocity, the joint-range
weighting."""

from __future__ import annotations

import math

import numpy as np
import pytest
from fd import assert_jacobian_close, fd_jacobian

from stereotrack import load_robot
from stereotrack.collision import (
    AvoidanceSettings,
    JointRangeWeighting,
    PairDistance,
    damper_bound_m_s,
    repulsion_speed_m_s,
    repulsive_velocity,
)
from stereotrack.collision.joint_range_weighting import MAX_WEIGHT

S = AvoidanceSettings()


def test_damper_bound_shape():
    assert damper_bound_m_s(S.influence_m, S) == -math.inf
    assert damper_bound_m_s(S.influence_m + 1.0, S) == -math.inf
    assert damper_bound_m_s(S.safety_m, S) == 0.0
    half = 0.5 * (S.influence_m + S.safety_m)
    assert damper_bound_m_s(half, S) == pytest.approx(-S.damper_speed_m_s)
    d = np.linspace(S.safety_m, S.influence_m - 1e-3, 50)
    b = [damper_bound_m_s(x, S) for x in d]
    assert all(b1 < b0 for b0, b1 in zip(b, b[1:], strict=False))  # looser farther out
    # inside the safety distance and in contact: the distance must grow, capped
    assert 0.0 < damper_bound_m_s(0.5 * S.safety_m, S) < damper_bound_m_s(0.0, S)
    assert damper_bound_m_s(-1.0, S) == S.separation_speed_m_s


def test_damper_keeps_the_safety_distance_in_discrete_time():
    """d_{k+1} = d_k + T b(d_k) from the influence distance never crosses d_s."""
    d, T = S.influence_m - 1e-9, 0.012
    for _ in range(2000):
        d = d + T * max(damper_bound_m_s(d, S), -5.0)  # a physical speed limit at the start
        assert d > S.safety_m
    assert d == pytest.approx(S.safety_m, abs=1e-3)


def test_repulsion_speed_is_smooth_and_bounded():
    assert repulsion_speed_m_s(S.influence_m, S) == 0.0
    assert repulsion_speed_m_s(S.safety_m, S) == pytest.approx(S.repulsion_speed_m_s)
    assert repulsion_speed_m_s(-0.1, S) == pytest.approx(S.repulsion_speed_m_s)
    eps = 1e-6
    assert repulsion_speed_m_s(S.influence_m - eps, S) < 1e-9


def test_repulsive_velocity_opens_the_distance_at_the_repulsion_speed():
    Jd = np.array([0.3, -1.2, 0.5, 0.0, 0.1, 0.0])
    pair = PairDistance(0, S.safety_m, np.zeros(3), np.zeros(3), np.array([0, 0, 1.0]), Jd, 0.0)
    F = repulsive_velocity([pair], 6, S)
    JJ = float(Jd @ Jd)
    assert Jd @ F == pytest.approx(S.repulsion_speed_m_s * JJ / (JJ + S.jacobian_floor_m**2))
    far = pair._replace(distance_m=S.influence_m + 0.1)
    assert np.all(repulsive_velocity([far], 6, S) == 0.0)


def test_joint_range_weighting_gradient_and_values():
    robot = load_robot("kr16_2")
    w = JointRangeWeighting(robot.lower_rad, robot.upper_rad, gain=1.0)
    mid = 0.5 * (robot.lower_rad + robot.upper_rad)
    np.testing.assert_allclose(w.weights(mid), 1.0)
    assert w.criterion(mid) == pytest.approx(robot.n_joints)
    rng = np.random.default_rng(0)
    for _ in range(5):
        q = mid + rng.uniform(-0.8, 0.8, 6) * 0.5 * (robot.upper_rad - robot.lower_rad)
        assert_jacobian_close(w.gradient(q)[None, :],
                              fd_jacobian(lambda x: np.array([w.criterion(x)]), q, h=1e-5),
                              rtol=1e-6, label="dH/dq")
        assert np.all(w.weights(q) >= 1.0)
    near_limit = robot.upper_rad - 1e-9
    assert np.all(w.weights(near_limit) == MAX_WEIGHT)
    np.testing.assert_array_equal(JointRangeWeighting(robot.lower_rad, robot.upper_rad, 0.0)
                                  .weights(near_limit), 1.0)


def test_settings_are_validated():
    from stereotrack.errors import InvalidInputError

    for bad in ({"safety_m": 0.0}, {"damper_speed_m_s": -1.0}, {"max_pairs": 0},
                {"repulsion_speed_m_s": math.nan}):
        with pytest.raises(InvalidInputError):
            AvoidanceSettings(**bad)
