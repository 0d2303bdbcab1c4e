"""Tests of the stereographic tasks: eq 14-21 (E, Jt = E N J) and the factored form (eq 28-32)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from strategies import (
    camera_at_origin,
    cases,
    direction_at,
    joint_configs,
    log_uniform,
    near_antipode_cases,
)

from stereotrack import (
    ControlStatus,
    PointingController,
    TaskUndefinedError,
    load_robot,
    make_task,
)
from stereotrack.line_of_sight import line_of_sight, skew
from stereotrack.objectives import JointCentring
from stereotrack.tasks.stereographic_factored import factored_tangent_matrix

ROBOT = load_robot("kr16_2")


@pytest.fixture(scope="module")
def robot():
    return ROBOT


def _los(q, p):
    return line_of_sight(ROBOT.camera_state(q), p)


def _dpsi_dy_stereographic(y):
    """eq 16, written out independently of the package."""
    c = 1.0 + y[2]
    return 2.0 * np.array([[1 / c, 0, -y[0] / c**2], [0, 1 / c, -y[1] / c**2]])


# -- rank up to the projection point ---------------------------------------------------------------


@settings(max_examples=20, deadline=None)
@given(case=near_antipode_cases((1e-12, 1e-2), configs=joint_configs(0.1, min_abs_a5_rad=0.3)))
def test_factored_rank_two_up_to_projection_point(case):
    J = ROBOT.camera_state(case.q_rad).J_world
    sJ = np.linalg.svd(J, compute_uv=False)
    assume(sJ[-1] > 0.02 * sJ[0])
    terms = make_task("stereographic_factored").evaluate(_los(case.q_rad, case.p_world_m))
    s = np.linalg.svd(terms.jacobian, compute_uv=False)
    assert s[1] > 1e-3 * s[0], s


# -- eq 20, 21: E has rank 2 -----------------------------------------------------------------------


@settings(max_examples=40, deadline=None)
@given(
    theta=st.floats(0.0, math.pi - 1e-3),
    phi=st.floats(-math.pi, math.pi),
    d=log_uniform(1e-3, 100.0),
)
def test_E_eq_20_21(theta, phi, d):
    y = direction_at(theta, phi)
    S = skew(y)
    E = _dpsi_dy_stereographic(y) @ np.hstack([S @ S / d, S])  # eq 20
    v1, v2 = factored_tangent_matrix(y) / 2.0  # eq 31 / eq 41
    # {v1, v2, y} orthonormal, right handed (eq 42)
    B = np.array([v1, v2, y])
    np.testing.assert_allclose(B @ B.T, np.eye(3), atol=1e-9)
    np.testing.assert_allclose(np.cross(v1, v2), y, atol=1e-9)
    # eq 21
    E21 = 2.0 / (1.0 + y[2]) * np.array([np.r_[v1 / d, v2], np.r_[v2 / d, -v1]])
    np.testing.assert_allclose(E, E21, atol=1e-9 * np.abs(E21).max())
    s = np.linalg.svd(E, compute_uv=False)
    assert s[1] > 1e-12 * s[0]
    assert s[1] == pytest.approx(s[0], rel=1e-9)  # the rows are orthogonal, of equal norm


@settings(max_examples=25, deadline=None)
@given(case=cases(angle_rad=(0.0, math.pi - 0.01)))
def test_jacobian_is_E_N_J_eq_17(case):
    los = _los(case.q_rad, case.p_world_m)
    terms = make_task("stereographic").evaluate(los)
    S = skew(los.y)
    E = _dpsi_dy_stereographic(los.y) @ np.hstack([S @ S / los.distance_m, S])
    RT = los.R_world_camera.T
    N = np.block([[RT, np.zeros((3, 3))], [np.zeros((3, 3)), RT]])
    np.testing.assert_allclose(
        terms.jacobian, E @ N @ los.J_world, atol=1e-10 * np.abs(terms.jacobian).max()
    )
    # eq 19: P = -dPsi/dy S(y)^2 R^T p_dot / |p - x|
    P19 = -_dpsi_dy_stereographic(los.y) @ S @ S @ RT / los.distance_m
    np.testing.assert_allclose(terms.target_jacobian, P19, atol=1e-10 * np.abs(P19).max())


# -- the factored stereographic task (eq 28-32) ----------------------------------------------------


@settings(max_examples=40, deadline=None)
@given(
    case=st.one_of(
        cases(angle_rad=(0.0, math.pi - 1e-3)),
        near_antipode_cases((2e-8, 1e-4)),
        cases(distance_m=(1e-3, 1e-3), angle_rad=(0.0, math.pi - 1e-3)),
    )
)
def test_factored_is_one_plus_y3_times_plain(case):
    los = _los(case.q_rad, case.p_world_m)
    plain = make_task("stereographic").evaluate(los)
    fact = make_task("stereographic_factored").evaluate(los)
    c = 1.0 + los.y[2]
    for a, b in (
        (fact.error, c * plain.error),
        (fact.jacobian, c * plain.jacobian),
        (fact.target_jacobian, c * plain.target_jacobian),
    ):
        np.testing.assert_allclose(a, b, rtol=0, atol=1e-7 * max(1.0, np.abs(b).max()))


@settings(max_examples=30, deadline=None)
@given(
    case=cases(angle_rad=(0.0, 3.0)),
    p_dot=st.lists(st.floats(-1, 1), min_size=3, max_size=3),
    with_objective=st.booleans(),
)
def test_factored_gives_same_q_dot_as_plain(case, p_dot, with_objective):
    objectives = [JointCentring(ROBOT.lower_rad, ROBOT.upper_rad)] if with_objective else []
    steps = []
    for name in ("stereographic", "stereographic_factored"):
        ctrl = PointingController(ROBOT, make_task(name), gain_per_s=1.5, objectives=objectives)
        steps.append(ctrl.step(case.q_rad, case.p_world_m, np.array(p_dot)))
    plain, fact = steps
    assume(plain.status == ControlStatus.OK and fact.status == ControlStatus.OK)
    np.testing.assert_allclose(
        fact.q_dot_rad_s, plain.q_dot_rad_s, atol=1e-9 * max(1.0, np.abs(plain.q_dot_rad_s).max())
    )
    assert fact.speed_scale == pytest.approx(plain.speed_scale, rel=1e-9)
    assert fact.joints_at_limit == plain.joints_at_limit


@settings(max_examples=20, deadline=None)
@given(q=joint_configs(), phi=st.floats(-math.pi, math.pi), d=log_uniform(1e-3, 10.0))
def test_factored_finite_at_and_near_projection_point(q, phi, d):
    task = make_task("stereographic_factored")
    eps = math.acos(1.0 - 1e-12)  # 1 + y3 = 1e-12
    y_near = direction_at(math.pi - eps, phi)
    near = task.evaluate(line_of_sight(camera_at_origin(q), d * y_near))
    exact = task.evaluate(line_of_sight(camera_at_origin(q), np.array([0.0, 0.0, -d])))
    for terms in (near, exact):
        for a in terms:
            assert np.all(np.isfinite(a))
        assert (
            np.abs(terms.jacobian).max()
            < 10.0 * (1.0 + 1.0 / d) * np.abs(ROBOT.camera_state(q).J_world).max()
        )
    np.testing.assert_allclose(exact.error, 0.0, atol=0)
    np.testing.assert_allclose(near.error, 2.0 * y_near[:2], atol=1e-15)
    # the plain task is undefined at both
    for p in (d * y_near, np.array([0.0, 0.0, -d])):
        with pytest.raises(TaskUndefinedError):
            make_task("stereographic").evaluate(line_of_sight(camera_at_origin(q), p))


@settings(max_examples=40, deadline=None)
@given(phi=st.floats(-math.pi, math.pi), eps=log_uniform(1e-9, 1e-6))
def test_factored_limit_eq_32(phi, eps):
    """At the projection point E~ tends to a limit that depends on the approach angle (eq 32)."""
    y = direction_at(math.pi - eps, phi)
    A = factored_tangent_matrix(y)
    c2, s2 = math.cos(2 * phi), math.sin(2 * phi)
    np.testing.assert_allclose(A, 2.0 * np.array([[c2, s2, y[0]], [s2, -c2, y[1]]]), atol=1e-8)
    B = np.array([A[1], -A[0]])
    np.testing.assert_allclose(B[:, :2], 2.0 * np.array([[s2, -c2], [-c2, -s2]]), atol=1e-8)
    # exactly at the point: the theta = 0 limit
    np.testing.assert_allclose(
        factored_tangent_matrix(np.array([0.0, 0.0, -1.0])),
        2.0 * np.array([[1.0, 0.0, 0.0], [0.0, -1.0, 0.0]]),
        atol=0,
    )


def test_factored_controller_at_projection_point(robot):
    """Straight behind: Psi~ = 0, so the factored law commands (almost) nothing, finitely."""
    q = np.radians([10, -80, 100, 20, 30, 40])
    x, R = robot.camera_pose(q)
    p = x - 1.5 * R[:, 2]
    step = PointingController(robot, make_task("stereographic_factored")).step(q, p)
    assert np.all(np.isfinite(step.q_dot_rad_s))
    assert np.abs(step.q_dot_rad_s).max() < 1e-9
    assert step.angle_error_rad == pytest.approx(math.pi, abs=1e-9)
    plain = PointingController(robot, make_task("stereographic")).step(q, p)
    assert plain.status == ControlStatus.TASK_UNDEFINED


def test_stereographic_undefined_at_projection_point(robot):
    q = np.radians([10, -80, 100, 20, 30, 40])
    for p in (np.array([0.0, 0.0, -1.0]), direction_at(math.pi - 1e-5, 0.3)):
        with pytest.raises(TaskUndefinedError) as info:
            make_task("stereographic").evaluate(line_of_sight(camera_at_origin(q), p))
        assert info.value.task == "stereographic"
    x, R = robot.camera_pose(q)
    with pytest.raises(TaskUndefinedError):
        make_task("stereographic").evaluate(_los(q, x - 2.0 * R[:, 2]))


@settings(max_examples=20, deadline=None)
@given(case=near_antipode_cases((1e-14, 5e-9)))
def test_stereographic_undefined_near_projection_point(case):
    with pytest.raises(TaskUndefinedError):
        make_task("stereographic").evaluate(_los(case.q_rad, case.p_world_m))
