"""Tests of stereotrack.line_of_sight: y (eq 10) and its derivatives (eq 37)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from fd import assert_jacobian_close, fd_jacobian_p, fd_jacobian_q, step_for
from hypothesis import given, settings
from hypothesis import strategies as st
from strategies import (
    cases,
    near_antipode_cases,
    near_camera_cases,
    vertical_view_configs,
    wrist_singular_configs,
)

from stereotrack import StereotrackError, TargetAtCameraError, load_robot
from stereotrack.line_of_sight import MIN_DISTANCE_M, line_of_sight, skew

FAST = settings(max_examples=40, deadline=None)

ROBOT = load_robot("kr16_2")


@pytest.fixture(scope="module")
def robot():
    return ROBOT


def _los(q, p):
    return line_of_sight(ROBOT.camera_state(q), p)


def _check_derivatives(case, rtol=1e-5):
    q, p = case.q_rad, case.p_world_m
    los = _los(q, p)
    d = los.distance_m
    # eq 37 changes on the scale of d (target) and d / |lever| (joints, levers <= ~2 m)
    h_q = step_for(min(1.0, d / 2.0))
    h_p = step_for(min(1.0, d))
    dy_dq_fd = fd_jacobian_q(lambda qq: _los(qq, p).y, q, h_q)
    dy_dp_fd = fd_jacobian_p(lambda pp: _los(q, pp).y, p, h_p)
    assert_jacobian_close(los.dy_dq, dy_dq_fd, rtol=rtol, label="dy/dq")
    assert_jacobian_close(los.dy_dp, dy_dp_fd, rtol=rtol, label="dy/dp")


@FAST
@given(cases(distance_m=(0.05, 20.0)))
def test_y_is_the_unit_line_of_sight(case):
    los = _los(case.q_rad, case.p_world_m)
    assert np.linalg.norm(los.y) == pytest.approx(1.0, abs=1e-14)
    np.testing.assert_allclose(los.y, case.y, atol=1e-12)
    x, R = ROBOT.camera_pose(case.q_rad)
    z = case.p_world_m - x
    assert los.distance_m == pytest.approx(np.linalg.norm(z), rel=1e-14)
    np.testing.assert_allclose(los.u_world, z / np.linalg.norm(z), atol=1e-15)
    np.testing.assert_allclose(los.y, R.T @ los.u_world, atol=1e-15)
    # y is orthogonal to its own derivatives (|y| = 1)
    np.testing.assert_allclose(los.y @ los.dy_dq, 0.0, atol=1e-12 / case.distance_m)
    np.testing.assert_allclose(los.y @ los.dy_dp, 0.0, atol=1e-12 / case.distance_m)


@FAST
@given(cases())
def test_derivatives_match_finite_differences(case):
    _check_derivatives(case)


@settings(max_examples=25, deadline=None)
@given(near_camera_cases(1e-3))
def test_derivatives_target_close_to_camera(case):
    _check_derivatives(case)


@settings(max_examples=25, deadline=None)
@given(near_antipode_cases())
def test_derivatives_target_straight_behind(case):
    los = _los(case.q_rad, case.p_world_m)
    assert 1.0 + los.y[2] < 2e-4
    _check_derivatives(case)


@settings(max_examples=20, deadline=None)
@given(
    st.one_of(
        cases(wrist_singular_configs()),
        cases(vertical_view_configs("down")),
        cases(vertical_view_configs("up")),
    )
)
def test_derivatives_singular_and_vertical_configs(case):
    _check_derivatives(case)


@FAST
@given(
    cases(),
    st.lists(st.floats(-2, 2), min_size=6, max_size=6),
    st.lists(st.floats(-2, 2), min_size=3, max_size=3),
)
def test_eq_37_time_derivative(case, q_dot, p_dot):
    """dy/dt = -(1/|z|) S(y)^2 R^T z_dot + S(y) R^T w  equals  dy/dq q_dot + dy/dp p_dot."""
    q_dot, p_dot = np.array(q_dot), np.array(p_dot)
    los = _los(case.q_rad, case.p_world_m)
    J = los.J_world
    R = los.R_world_camera
    S = skew(los.y)
    z_dot = p_dot - J[:3] @ q_dot
    y_dot = -(S @ S @ R.T @ z_dot) / los.distance_m + S @ R.T @ (J[3:] @ q_dot)
    np.testing.assert_allclose(los.dy_dq @ q_dot + los.dy_dp @ p_dot, y_dot, atol=1e-12)
    # and along a short path by finite differences
    h = 1e-6
    y_fd = (
        _los(case.q_rad + h * q_dot, case.p_world_m + h * p_dot).y
        - _los(case.q_rad - h * q_dot, case.p_world_m - h * p_dot).y
    ) / (2 * h)
    np.testing.assert_allclose(y_fd, y_dot, atol=1e-6 * max(1.0, np.abs(y_dot).max()))


def test_skew_is_cross_product():
    v, w = np.array([0.3, -1.2, 2.0]), np.array([-0.7, 0.4, 0.9])
    np.testing.assert_allclose(skew(v) @ w, np.cross(v, w), atol=1e-15)
    np.testing.assert_allclose(skew(v) @ skew(v), np.outer(v, v) - (v @ v) * np.eye(3), atol=1e-14)


@pytest.mark.parametrize("offset_m", [0.0, 1e-9, 0.5 * MIN_DISTANCE_M])
def test_target_at_camera_raises(robot, offset_m):
    q = np.radians([10, -80, 100, 20, 30, 40])
    x, R = robot.camera_pose(q)
    p = x + offset_m * R[:, 0]
    with pytest.raises(TargetAtCameraError) as info:
        line_of_sight(robot.camera_state(q), p)
    assert info.value.distance_m < MIN_DISTANCE_M
    assert info.value.min_distance_m == MIN_DISTANCE_M
    assert isinstance(info.value, StereotrackError)


def test_just_beyond_minimum_distance_is_finite(robot):
    q = np.radians([10, -80, 100, 20, 30, 40])
    x, R = robot.camera_pose(q)
    los = line_of_sight(robot.camera_state(q), x + 2 * MIN_DISTANCE_M * R[:, 2])
    for a in (los.y, los.dy_dq, los.dy_dp):
        assert np.all(np.isfinite(a))
    np.testing.assert_allclose(los.y, [0, 0, 1], atol=1e-9)


def test_non_finite_target_raises(robot):
    q = np.zeros(6)
    with pytest.raises(TargetAtCameraError):
        line_of_sight(robot.camera_state(q), np.array([math.nan, 0.0, 1.0]))
