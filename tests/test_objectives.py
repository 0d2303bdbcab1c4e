"""Tests of stereotrack.objectives: each gradient against finite differences of its cost."""

from __future__ import annotations

import math

import numpy as np
import pytest
from fd import assert_jacobian_close, fd_jacobian_q
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from strategies import cases, joint_configs, log_uniform, vertical_view_configs

from stereotrack import InvalidInputError, load_robot
from stereotrack.line_of_sight import line_of_sight
from stereotrack.objectives import (
    JointCentring,
    NullSpaceObjective,
    RollLock,
    StandOffBand,
    UserGradient,
    camera_roll_rad,
)

ROBOT = load_robot("kr16_2")
FAST = settings(max_examples=40, deadline=None)


@pytest.fixture(scope="module")
def robot():
    return ROBOT


def _los(q, p):
    return line_of_sight(ROBOT.camera_state(q), p)


def _grad_fd(cost, q, h=1e-4):
    return fd_jacobian_q(lambda qq: np.array([cost(qq)]), q, h)[0]


# -- joint centring --------------------------------------------------------------------------------


@FAST
@given(joint_configs(0.0), st.floats(0.0, 5.0), st.booleans())
def test_joint_centring_gradient(q, gain, weighted):
    weights = np.linspace(0.0, 2.0, 6) if weighted else None
    obj = JointCentring(ROBOT.lower_rad, ROBOT.upper_rad, gain_per_s=gain, weights=weights)
    g = obj.gradient(q, _los(q, np.array([3.0, 0.0, 1.0])))
    assert_jacobian_close(g[None], _grad_fd(obj.cost, q)[None], rtol=1e-8, atol=1e-10)
    mid = 0.5 * (ROBOT.lower_rad + ROBOT.upper_rad)
    np.testing.assert_allclose(obj.gradient(mid, None), 0.0, atol=1e-15)
    assert obj.cost(mid) == pytest.approx(0.0, abs=1e-20)
    if weighted:
        assert g[0] == 0.0  # weight 0 leaves a joint out


def test_joint_centring_edge_speed():
    """F = -dU/dq moves a joint at its range edge back at gain / h rad/s."""
    obj = JointCentring(ROBOT.lower_rad, ROBOT.upper_rad, gain_per_s=0.5)
    h = 0.5 * (ROBOT.upper_rad - ROBOT.lower_rad)
    np.testing.assert_allclose(obj.gradient(ROBOT.upper_rad, None), 0.5 / h, rtol=1e-12)


@pytest.mark.parametrize(
    "kwargs",
    [
        dict(lower_rad=np.zeros(2), upper_rad=np.zeros(2)),
        dict(lower_rad=np.zeros(2), upper_rad=np.ones(3)),
        dict(lower_rad=np.zeros(2), upper_rad=np.ones(2), gain_per_s=-1.0),
        dict(lower_rad=np.zeros(2), upper_rad=np.ones(2), gain_per_s=math.nan),
    ],
)
def test_joint_centring_bad_input(kwargs):
    with pytest.raises(InvalidInputError):
        JointCentring(**kwargs)


# -- stand-off band --------------------------------------------------------------------------------


def _stand_off_cost(obj, p):
    def cost(q):
        x, _ = ROBOT.camera_pose(q)
        e = obj.distance_error_m(float(np.linalg.norm(p - x)))
        return 0.5 * obj.gain_per_s * e * e

    return cost


@FAST
@given(cases(distance_m=(0.05, 8.0)), st.floats(0.1, 5.0))
def test_stand_off_gradient(case, gain):
    obj = StandOffBand(min_m=0.5, max_m=3.0, gain_per_s=gain)
    assume(abs(case.distance_m - 0.5) > 1e-3 and abs(case.distance_m - 3.0) > 1e-3)
    los = _los(case.q_rad, case.p_world_m)
    g = obj.gradient(case.q_rad, los)
    g_fd = _grad_fd(_stand_off_cost(obj, case.p_world_m), case.q_rad)
    assert_jacobian_close(g[None], g_fd[None], rtol=1e-7, atol=1e-10)
    if 0.5 <= case.distance_m <= 3.0:
        np.testing.assert_array_equal(g, 0.0)


@FAST
@given(cases(distance_m=(0.5, 3.0)))
def test_stand_off_zero_inside_band(case):
    obj = StandOffBand(min_m=0.5 - 1e-9, max_m=3.0 + 1e-9)
    np.testing.assert_array_equal(obj.gradient(case.q_rad, _los(case.q_rad, case.p_world_m)), 0.0)
    assert obj.distance_error_m(case.distance_m) == 0.0


def test_stand_off_pushes_the_right_way(robot):
    """Too close: the unprojected F = -grad moves the camera away; too far: toward."""
    q = np.radians([10, -80, 100, 20, 30, 40])
    x, R = robot.camera_pose(q)
    obj = StandOffBand(min_m=0.5, max_m=3.0)
    for d, sign in ((0.2, 1.0), (5.0, -1.0)):
        p = x + d * R[:, 2]
        los = _los(q, p)
        F = -obj.gradient(q, los)
        dd_dt = -los.u_world @ (los.J_world[:3] @ F)  # d|p - x|/dt
        assert sign * dd_dt > 0


@pytest.mark.parametrize("band", [(1.0, 1.0), (2.0, 1.0), (-0.1, 1.0), (0.0, math.inf)])
def test_stand_off_bad_band(band):
    with pytest.raises(InvalidInputError):
        StandOffBand(min_m=band[0], max_m=band[1])


# -- roll lock -------------------------------------------------------------------------------------


def _roll_cost(obj):
    def cost(q):
        _, R = ROBOT.camera_pose(q)
        phi = camera_roll_rad(R, obj.up_world)
        err = math.remainder(phi - obj.roll_ref_rad, 2.0 * math.pi)
        return 0.5 * obj.gain_per_s * err * err

    return cost


@FAST
@given(joint_configs(), st.floats(-math.pi, math.pi), st.floats(0.1, 3.0))
def test_roll_lock_gradient(q, ref, gain):
    obj = RollLock(gain_per_s=gain, roll_ref_rad=ref)
    _, R = ROBOT.camera_pose(q)
    phi = camera_roll_rad(R)
    assume(abs(R[2, 2]) < 0.99)  # roll well defined
    assume(abs(abs(math.remainder(phi - ref, 2 * math.pi)) - math.pi) > 0.05)  # off the wrap
    g = obj.gradient(q, _los(q, np.array([0.0, 0.0, 5.0])))
    assert_jacobian_close(g[None], _grad_fd(_roll_cost(obj), q)[None], rtol=1e-7, atol=1e-10)


@FAST
@given(joint_configs(), st.floats(-math.pi, math.pi))
def test_roll_lock_tilted_up_vector(q, ref):
    up = np.array([0.3, -0.2, 0.9])
    up /= np.linalg.norm(up)
    obj = RollLock(gain_per_s=1.0, roll_ref_rad=ref, up_world=up)
    _, R = ROBOT.camera_pose(q)
    assume(abs(R[:, 2] @ up) < 0.99)
    assume(abs(abs(math.remainder(camera_roll_rad(R, up) - ref, 2 * math.pi)) - math.pi) > 0.05)
    g = obj.gradient(q, _los(q, np.array([0.0, 0.0, 5.0])))
    assert_jacobian_close(g[None], _grad_fd(_roll_cost(obj), q)[None], rtol=1e-7, atol=1e-10)


@pytest.mark.parametrize("direction", ["down", "up"])
@settings(max_examples=20, deadline=None)
@given(data=st.data())
def test_roll_lock_zero_when_view_axis_vertical(direction, data):
    q = data.draw(vertical_view_configs(direction))
    obj = RollLock(gain_per_s=2.0, roll_ref_rad=data.draw(st.floats(-3.0, 3.0)))
    _, R = ROBOT.camera_pose(q)
    assert math.isnan(camera_roll_rad(R))
    np.testing.assert_array_equal(obj.gradient(q, _los(q, np.array([0.0, 0.0, 5.0]))), 0.0)


def test_roll_at_home_and_a6_rolls(robot):
    """At q = 0 tool0 looks along +x with e1 pointing down: world up is image -x, roll -pi/2."""
    _, R = robot.camera_pose(np.zeros(6))
    assert camera_roll_rad(R) == pytest.approx(-math.pi / 2, abs=1e-12)
    q = np.zeros(6)
    for a6 in (0.3, -1.0):
        q[5] = a6
        _, R6 = robot.camera_pose(q)
        # A6 rolls the camera about its view axis: the roll changes by |A6|
        change = abs(math.remainder(camera_roll_rad(R6) - camera_roll_rad(R), 2 * math.pi))
        assert change == pytest.approx(abs(a6), abs=1e-12)


def test_roll_lock_bad_input():
    with pytest.raises(InvalidInputError):
        RollLock(gain_per_s=-1.0)
    with pytest.raises(InvalidInputError):
        RollLock(roll_ref_rad=math.inf)


# -- user gradient ---------------------------------------------------------------------------------


@settings(max_examples=20, deadline=None)
@given(joint_configs(), log_uniform(0.1, 10.0))
def test_user_gradient_passes_through(q, k):
    obj = UserGradient(lambda qq, los: k * qq)
    np.testing.assert_array_equal(obj.gradient(q, None), k * q)


@pytest.mark.parametrize(
    "bad",
    [lambda q, los: np.zeros(5), lambda q, los: q * math.nan, lambda q, los: np.full(6, math.inf)],
)
def test_user_gradient_bad_output(bad):
    with pytest.raises(InvalidInputError):
        UserGradient(bad).gradient(np.zeros(6), None)


def test_objectives_satisfy_protocol():
    for obj in (
        JointCentring(ROBOT.lower_rad, ROBOT.upper_rad),
        StandOffBand(),
        RollLock(),
        UserGradient(lambda q, los: q),
    ):
        assert isinstance(obj, NullSpaceObjective)
