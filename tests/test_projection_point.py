"""Dynamics near the projection point (Section VII, eq 27-32)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from stereotrack.analysis.projection_point import (
    approach_projection_point,
    eq32_limit,
    finiteness_near_projection_point,
    target_behind_camera,
)
from stereotrack.errors import InvalidInputError
from stereotrack.line_of_sight import line_of_sight
from stereotrack.robot import load_robot

Q_TEST = np.radians([10, -80, 100, 20, 30, 40])
Q_OTHER = np.radians([-40, -110, 60, -70, 80, 120])


@pytest.fixture(scope="module")
def robot():
    return load_robot("kr16_2")


@pytest.fixture(scope="module", params=[Q_TEST, Q_OTHER], ids=["q_test", "q_other"])
def approach(request, robot):
    return approach_projection_point(robot, request.param,
                                     theta_rad=np.linspace(0, 2 * np.pi, 6, endpoint=False),
                                     one_plus_y3=10.0 ** -np.arange(2, 15, 2))


def test_target_construction(robot):
    p = target_behind_camera(robot, Q_TEST, 0.7, 1e-4, 1.5)
    los = line_of_sight(robot.camera_state(Q_TEST), p)
    assert los.distance_m == pytest.approx(1.5)
    assert 1 + los.y[2] == pytest.approx(1e-4, rel=1e-6)
    assert math.atan2(los.y[1], los.y[0]) == pytest.approx(0.7, abs=1e-6)
    with pytest.raises(InvalidInputError):
        target_behind_camera(robot, Q_TEST, 0.0, -1.0, 1.5)


def test_joint_speeds_tend_to_zero_like_sqrt_c(approach):
    c = approach.one_plus_y3
    speed = approach.joint_speed_norm_rad_s
    assert np.all(np.isfinite(speed))
    assert np.all(np.diff(speed, axis=1) < 0)  # decreasing toward the projection point
    ratio = speed / np.sqrt(c)
    assert np.all(ratio[:, -1] < 2 * ratio[:, 0]) and np.all(ratio[:, -1] > 0.5 * ratio[:, 0])
    assert np.all(speed[:, -1] < 1e-5)
    assert np.all(approach.sigma_min_factored_jacobian > 0.05)  # Jt~ keeps rank 2


def test_factored_E_tends_to_the_theta_dependent_limit(approach):
    err = approach.factored_limit_error
    c = approach.one_plus_y3
    assert np.all(err < 4 * np.sqrt(c))  # O(sqrt(c)): the third column holds y1, y2
    assert np.all(err[:, -1] < 1e-5)
    assert approach.limit_spread > 1.0  # different angles, different limits


def test_eq32_limit_matches_paper_at_unit_distance():
    for theta in np.linspace(0, np.pi, 5):
        c2, s2 = math.cos(2 * theta), math.sin(2 * theta)
        printed = np.array([[c2, s2, 0, s2, -c2, 0], [s2, -c2, 0, -c2, -s2, 0]])
        np.testing.assert_allclose(eq32_limit(theta, 1.0), 2.0 * printed, atol=1e-15)
    assert not np.allclose(eq32_limit(0.3, 2.0), eq32_limit(0.3, 1.0))  # the k the paper drops


def test_plain_and_factored_agree_where_both_defined(approach):
    diff = approach.plain_factored_speed_difference_rad_s
    plain = approach.plain_joint_speed_norm_rad_s
    defined = np.isfinite(plain)
    assert defined[:, 0].all() and not defined[:, -1].any()
    assert np.all(diff[defined] <= 1e-6 * approach.joint_speed_norm_rad_s[defined] + 1e-12)


def test_factored_finite_where_plain_is_undefined(robot):
    check = finiteness_near_projection_point(robot, Q_TEST, one_plus_y3=1e-12)
    assert check.one_plus_y3 == pytest.approx(1e-12, rel=1e-3)
    assert check.factored_finite and check.factored_joint_speed_norm_rad_s < 1e-4
    assert check.factored_jacobian_max_abs < 10.0
    assert "undefined" in check.plain_task_error
    assert check.plain_raw_psi_max_abs > 1e5 and check.plain_raw_dpsi_dy_max_abs > 1e15
    at = finiteness_near_projection_point(robot, Q_TEST, one_plus_y3=0.0)
    assert at.factored_finite and at.factored_joint_speed_norm_rad_s < 1e-12
    assert not at.plain_raw_finite and at.plain_task_error
