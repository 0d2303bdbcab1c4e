"""Tests of stereotrack.tasks: every parametrization's error, Jacobian and target Jacobian."""

from __future__ import annotations

import math

import numpy as np
import pytest
from fd import assert_jacobian_close, fd_jacobian_p, fd_jacobian_q, step_for
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from strategies import (
    camera_at_origin,
    cases,
    direction_at,
    joint_configs,
    log_uniform,
    near_antipode_cases,
    near_camera_cases,
    near_camera_plane_cases,
    vertical_view_configs,
    world_target_at,
    wrist_singular_configs,
)

from stereotrack import (
    TASKS,
    PointingController,
    TaskUndefinedError,
    UnknownNameError,
    load_robot,
    make_task,
)
from stereotrack.line_of_sight import line_of_sight
from stereotrack.tasks import pointing_angle_rad

ROBOT = load_robot("kr16_2")
ALL = sorted(TASKS)
CAMERA_FRAME = [
    "stereographic",
    "stereographic_factored",
    "perspective",
    "orthographic",
    "direction",
]
WORLD_FRAME = ["stereographic_world", "pan_tilt"]
TWO_ROW = [name for name in ALL if TASKS[name].dim == 2]


@pytest.fixture(scope="module")
def robot():
    return ROBOT


def _los(q, p, robot=ROBOT):
    return line_of_sight(robot.camera_state(q), p)


def _singular_scale(name, los, psi, jac):
    """Roughly the angle from ``los`` to where the task ``name`` is undefined or kinked."""
    y = los.y
    e3, u = los.R_world_camera[:, 2], los.u_world
    if name == "stereographic":
        return math.sqrt(max(1.0 + y[2], 0.0))
    if name == "stereographic_factored":
        return 1.0  # Psi~ and y3 are smooth; only the identity below divides by 1 + y3
    if name == "perspective":
        return abs(y[2])
    if name == "pan_tilt":  # the poles, and the azimuth's wrap at +-pi (in joint space)
        wrap = (math.pi - abs(psi[0])) / max(1.0, float(np.abs(jac[0]).max()))
        return min(math.hypot(e3[0], e3[1]), math.hypot(u[0], u[1]), wrap)
    if name == "stereographic_world":
        return math.sqrt(max(min(1.0 + e3[2], 1.0 + u[2]), 0.0))
    return 1.0


def _check_task_fd(name, q, p, rtol=1e-5, min_scale=1e-5):
    """The task's Jacobian and target Jacobian against central differences of its error.

    The factored task's ``jacobian`` is (1 + y3) dPsi/dq, not dPsi~/dq: with Psi~ = (1 + y3) Psi,
    dPsi~/dq = Jt~ + Psi dy3/dq, which is what is checked.
    """
    task = make_task(name)
    try:
        los = _los(q, p)
        terms = task.evaluate(los)
    except TaskUndefinedError:
        assume(False)
    scale = _singular_scale(name, los, terms.error, terms.jacobian)
    assume(scale > min_scale)
    d = los.distance_m
    h_q = step_for(min(1.0, d / 2.0) * scale)
    h_p = step_for(min(1.0, d) * scale)

    def err_q(qq):
        return task.evaluate(_los(qq, p)).error

    def err_p(pp):
        return task.evaluate(_los(q, pp)).error

    try:
        J_fd = fd_jacobian_q(err_q, q, h_q)
        P_fd = fd_jacobian_p(err_p, p, h_p)
    except TaskUndefinedError:
        assume(False)
    J, P = terms.jacobian, terms.target_jacobian
    if name == "stereographic_factored":
        assume(1.0 + los.y[2] > 1e-8)  # (at the projection point: test_stereographic.py)
        psi = terms.error / (1.0 + los.y[2])
        J = J + np.outer(psi, fd_jacobian_q(lambda qq: _los(qq, p).y[2:], q, h_q))
        P = P + np.outer(psi, fd_jacobian_p(lambda pp: _los(q, pp).y[2:], p, h_p))
    assert terms.error.shape == (task.dim,)
    assert terms.jacobian.shape == (task.dim, ROBOT.n_joints)
    assert terms.target_jacobian.shape == (task.dim, 3)
    assert_jacobian_close(J, J_fd, rtol=rtol, label=f"{name} dPsi/dq")
    assert_jacobian_close(P, P_fd, rtol=rtol, label=f"{name} dPsi/dp")


# -- registry --------------------------------------------------------------------------------------


def test_registry():
    assert set(TASKS) == {
        "stereographic",
        "stereographic_factored",
        "stereographic_world",
        "perspective",
        "pan_tilt",
        "orthographic",
        "direction",
    }
    for name, cls in TASKS.items():
        task = make_task(name)
        assert isinstance(task, cls) and task.name == name
        assert task.dim in (2, 3) and task.equation and task.summary
    with pytest.raises(UnknownNameError) as info:
        make_task("isometric")
    assert "stereographic" in info.value.known


# -- zero error at the target ----------------------------------------------------------------------


@pytest.mark.parametrize("name", ALL)
@settings(max_examples=25, deadline=None)
@given(case=cases(angle_rad=(0.0, 0.0), distance_m=(1e-3, 10.0)))
def test_error_zero_when_aligned(name, case):
    los = _los(case.q_rad, case.p_world_m)
    try:
        terms = make_task(name).evaluate(los)
    except TaskUndefinedError:
        assume(False)
    # rounding in p (1e-16 m) makes y off by 1e-16 / d, amplified by the projection's scale
    # near its singular points
    scale = min(1.0, _singular_scale(name, los, terms.error, terms.jacobian))
    tol = 1e-13 / (max(scale, 1e-3) ** 2 * min(1.0, case.distance_m))
    np.testing.assert_allclose(terms.error, 0.0, atol=tol)
    assert pointing_angle_rad(los) < 1e-12


@pytest.mark.parametrize("name", ALL)
@settings(max_examples=25, deadline=None)
@given(case=cases(angle_rad=(1e-3, math.pi - 1e-3)))
def test_error_nonzero_when_not_aligned(name, case):
    los = _los(case.q_rad, case.p_world_m)
    try:
        terms = make_task(name).evaluate(los)
    except TaskUndefinedError:
        assume(False)
    assert np.linalg.norm(terms.error) > 1e-9  # (pan/tilt: second order near the poles)
    assert pointing_angle_rad(los) == pytest.approx(math.acos(case.y[2]), abs=1e-9)


# -- Jacobians vs finite differences ---------------------------------------------------------------


@pytest.mark.parametrize("name", ALL)
@settings(max_examples=60, deadline=None)
@given(case=cases(angle_rad=(0.0, math.pi - 0.05)))
def test_jacobians_match_finite_differences(name, case):
    _check_task_fd(name, case.q_rad, case.p_world_m)


@pytest.mark.parametrize("name", ALL)
@settings(max_examples=15, deadline=None)
@given(case=st.one_of(near_camera_cases(1e-3), cases(wrist_singular_configs())))
def test_jacobians_target_close_and_wrist_singular(name, case):
    _check_task_fd(name, case.q_rad, case.p_world_m)


@pytest.mark.parametrize(
    ("name", "c_range"),
    [
        ("stereographic", (2e-8, 1e-4)),
        ("stereographic_factored", (1e-8, 1e-4)),
        ("perspective", (1e-12, 1e-4)),
        ("orthographic", (1e-12, 1e-4)),
        ("direction", (1e-12, 1e-4)),
    ],
)
@settings(max_examples=15, deadline=None)
@given(data=st.data())
def test_jacobians_near_antipode(name, c_range, data):
    """y3 = -1 + c: the stereographic projection point; the others are smooth there."""
    case = data.draw(near_antipode_cases(c_range))
    _check_task_fd(name, case.q_rad, case.p_world_m)


@settings(max_examples=20, deadline=None)
@given(case=near_camera_plane_cases((1e-4, 1e-2)))
def test_perspective_jacobians_near_camera_plane(case):
    _check_task_fd("perspective", case.q_rad, case.p_world_m)


@pytest.mark.parametrize("name", WORLD_FRAME)
@pytest.mark.parametrize("direction", ["down", "up"])
@settings(max_examples=15, deadline=None)
@given(data=st.data())
def test_world_task_jacobians_camera_nearly_vertical(name, direction, data):
    q = data.draw(vertical_view_configs(direction, (1e-3, 0.1)))
    case = data.draw(cases(st.just(q), angle_rad=(0.0, 2.5)))
    _check_task_fd(name, case.q_rad, case.p_world_m)


@pytest.mark.parametrize("name", ALL)
@settings(max_examples=10, deadline=None)
@given(q=vertical_view_configs("up"), data=st.data())
def test_jacobians_camera_exactly_up(name, q, data):
    """Looking straight up: only pan/tilt is undefined (its azimuth)."""
    case = data.draw(cases(st.just(q), angle_rad=(0.05, 2.5)))
    if name == "pan_tilt":
        with pytest.raises(TaskUndefinedError):
            make_task(name).evaluate(_los(case.q_rad, case.p_world_m))
    else:
        _check_task_fd(name, case.q_rad, case.p_world_m)


@pytest.mark.parametrize("name", WORLD_FRAME)
@pytest.mark.parametrize("sign", [-1.0, 1.0], ids=["below", "above"])
@settings(max_examples=15, deadline=None)
@given(
    q=joint_configs(),
    tilt=log_uniform(1e-3, 0.1),
    az=st.floats(-math.pi, math.pi),
    d=log_uniform(0.3, 3.0),
)
def test_world_task_jacobians_target_nearly_vertical(name, sign, q, tilt, az, d):
    u = sign * np.array(
        [math.sin(tilt) * math.cos(az), math.sin(tilt) * math.sin(az), math.cos(tilt)]
    )
    _check_task_fd(name, q, world_target_at(q, u, d))


# -- rank ------------------------------------------------------------------------------------------


def _regular_case():
    """Configurations away from the camera Jacobian's singularities, targets off the camera
    plane and off the projection point (orthographic's Jt folds at y3 = 0, see the report)."""
    return cases(joint_configs(0.1, min_abs_a5_rad=0.3), angle_rad=(0.0, 1.2))


@pytest.mark.parametrize("name", ALL)
@settings(max_examples=25, deadline=None)
@given(case=_regular_case())
def test_task_jacobian_has_rank_two(name, case):
    J = ROBOT.camera_state(case.q_rad).J_world
    sJ = np.linalg.svd(J, compute_uv=False)
    assume(sJ[-1] > 0.02 * sJ[0])
    if name == "pan_tilt":  # its own singularity: the line of sight vertical (the pan's
        # derivative grows as 1 / sin of the angle from it; 0.42 deg gave s1 / s0 = 8e-5)
        x, _ = ROBOT.camera_pose(case.q_rad)
        u = (case.p_world_m - x) / np.linalg.norm(case.p_world_m - x)
        assume(abs(u[2]) < math.cos(math.radians(5.0)))
    try:
        terms = make_task(name).evaluate(_los(case.q_rad, case.p_world_m))
    except TaskUndefinedError:
        assume(False)
    s = np.linalg.svd(terms.jacobian, compute_uv=False)
    assert s[1] > 1e-4 * s[0], s
    if terms.jacobian.shape[0] == 3:  # eq 9: three rows, rank 2 (|y| = 1)
        assert s[2] < 1e-12 * s[0], s


@settings(max_examples=20, deadline=None)
@given(case=cases(wrist_singular_configs(), angle_rad=(0.0, 2.5)))
def test_stereographic_rank_two_at_wrist_singularity(case):
    """rank J = 5 does not make Jt singular except for one special target (Proposition 1)."""
    terms = make_task("stereographic").evaluate(_los(case.q_rad, case.p_world_m))
    s = np.linalg.svd(terms.jacobian, compute_uv=False)
    assert s[1] > 1e-6 * s[0], s


@settings(max_examples=20, deadline=None)
@given(case=cases(joint_configs(0.1, min_abs_a5_rad=0.3), angle_rad=(math.pi / 2, math.pi / 2)))
def test_orthographic_folds_in_camera_plane(case):
    """y3 = 0: the orthographic projection folds, Jt has rank 1 (the others keep rank 2)."""
    los = _los(case.q_rad, case.p_world_m)
    s = np.linalg.svd(make_task("orthographic").evaluate(los).jacobian, compute_uv=False)
    assert s[1] < 1e-9 * s[0]
    s = np.linalg.svd(make_task("stereographic").evaluate(los).jacobian, compute_uv=False)
    assert s[1] > 1e-4 * s[0]


@settings(max_examples=20, deadline=None)
@given(q=joint_configs(0.1, min_abs_a5_rad=0.3))
def test_direction_straight_behind_is_an_equilibrium(q):
    """y = -e3: Jt keeps rank 2, but -Kp Psi0 = -2 Kp e3 is normal to the sphere: J+ r = 0."""
    los = line_of_sight(camera_at_origin(q), np.array([0.0, 0.0, -1.5]))
    terms = make_task("direction").evaluate(los)
    s = np.linalg.svd(terms.jacobian, compute_uv=False)
    assert s[1] > 1e-4 * s[0] and s[2] < 1e-12 * s[0]
    np.testing.assert_allclose(
        np.linalg.pinv(terms.jacobian, rcond=1e-9) @ terms.error, 0.0, atol=1e-12
    )
    # and through the controller, with the real camera frame
    x, R = ROBOT.camera_pose(q)
    step = PointingController(ROBOT, make_task("direction")).step(q, x - 1.5 * R[:, 2])
    assert np.abs(step.q_dot_rad_s).max() < 1e-9


# -- undefined regions -----------------------------------------------------------------------------


@settings(max_examples=20, deadline=None)
@given(q=joint_configs(), phi=st.floats(-math.pi, math.pi), y3=st.floats(-5e-10, 5e-10))
def test_perspective_undefined_in_camera_plane(q, phi, y3):
    y = direction_at(math.acos(y3), phi)
    with pytest.raises(TaskUndefinedError):
        make_task("perspective").evaluate(line_of_sight(camera_at_origin(q), y))


@pytest.mark.parametrize("direction", ["down", "up"])
@settings(max_examples=15, deadline=None)
@given(data=st.data())
def test_pan_tilt_undefined_camera_vertical(direction, data):
    q = data.draw(vertical_view_configs(direction))
    case = data.draw(cases(st.just(q), angle_rad=(0.05, 2.5)))
    with pytest.raises(TaskUndefinedError):
        make_task("pan_tilt").evaluate(_los(case.q_rad, case.p_world_m))


@settings(max_examples=15, deadline=None)
@given(data=st.data())
def test_stereographic_world_undefined_camera_down(data):
    q = data.draw(vertical_view_configs("down"))
    case = data.draw(cases(st.just(q), angle_rad=(0.05, 2.5)))
    with pytest.raises(TaskUndefinedError):
        make_task("stereographic_world").evaluate(_los(case.q_rad, case.p_world_m))


@pytest.mark.parametrize(
    ("name", "sign"), [("pan_tilt", 1.0), ("pan_tilt", -1.0), ("stereographic_world", -1.0)]
)
@settings(max_examples=15, deadline=None)
@given(q=joint_configs(), d=log_uniform(1e-3, 10.0))
def test_world_tasks_undefined_target_vertical(name, sign, q, d):
    p = world_target_at(q, [0.0, 0.0, sign], d)
    with pytest.raises(TaskUndefinedError):
        make_task(name).evaluate(_los(q, p))


def _degenerate_cases():
    return st.one_of(
        near_antipode_cases((1e-16, 1e-6)),
        near_camera_plane_cases((1e-16, 1e-6)),
        near_camera_cases(2e-6),
        cases(vertical_view_configs("down", (0.0, 0.0))),
        cases(vertical_view_configs("up", (0.0, 0.0))),
        cases(vertical_view_configs("down", (1e-12, 1e-6))),
        cases(vertical_view_configs("up", (1e-12, 1e-6))),
        cases(wrist_singular_configs()),
        st.builds(
            lambda q, s, d: (q, world_target_at(q, [0, 0, s], d)),
            joint_configs(),
            st.sampled_from([-1.0, 1.0]),
            log_uniform(1e-3, 10),
        ),
    )


@pytest.mark.parametrize("name", ALL)
@settings(max_examples=40, deadline=None)
@given(case=_degenerate_cases())
def test_never_nan_or_inf(name, case):
    """At and around every degenerate point: TaskUndefinedError or finite arrays, nothing else."""
    q, p = case[0], case[1]
    try:
        terms = make_task(name).evaluate(_los(q, p))
    except TaskUndefinedError:
        assert name not in ("stereographic_factored", "orthographic", "direction")
        return
    for a in terms:
        assert np.all(np.isfinite(a)), (name, terms)


# -- perspective and orthographic settle 180 degrees wrong -----------------------------------------


@pytest.mark.parametrize("name", ["perspective", "orthographic"])
def test_zero_error_straight_behind(robot, name):
    q = np.radians([10, -80, 100, 20, 30, 40])
    exact = make_task(name).evaluate(line_of_sight(camera_at_origin(q), np.array([0.0, 0.0, -2.0])))
    np.testing.assert_array_equal(exact.error, 0.0)
    x, R = robot.camera_pose(q)
    los = _los(q, x - 2.0 * R[:, 2])
    np.testing.assert_allclose(make_task(name).evaluate(los).error, 0.0, atol=1e-12)
    assert pointing_angle_rad(los) == pytest.approx(math.pi, abs=1e-9)


def test_pan_tilt_is_near_singular_near_a_vertical_line_of_sight_stereographic_is_not():
    """The case hypothesis found: the line of sight 0.42 deg from vertical. Pan/tilt's Jacobian
    is near rank one there (its representation singularity, Section III), the stereographic
    projection's is not (its only one is 180 deg from the view axis)."""
    q = np.array([0.0, -1.46875, 1.90625, 0.0, -2.015625, 0.0])
    p = np.array([0.9128511, 0.0, 2.19386483])
    ratios = {}
    for name in ("pan_tilt", "stereographic"):
        s = np.linalg.svd(make_task(name).evaluate(_los(q, p)).jacobian, compute_uv=False)
        ratios[name] = s[1] / s[0]
    assert ratios["pan_tilt"] < 1e-4 < 0.1 < ratios["stereographic"], ratios
