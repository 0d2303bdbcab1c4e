"""Tests of stereotrack.controller: eq 8 with strict priority, weights, limits, hold, bad input."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st
from strategies import cases, joint_configs, log_uniform, vertical_view_configs

from stereotrack import (
    ControlStatus,
    InvalidInputError,
    JointLimitError,
    PointingController,
    StereotrackError,
    TaskUndefinedError,
    load_robot,
    make_task,
)
from stereotrack.line_of_sight import line_of_sight
from stereotrack.objectives import JointCentring, RollLock, StandOffBand

ROBOT = load_robot("kr16_2")
TWO_ROW = [
    "stereographic",
    "stereographic_factored",
    "stereographic_world",
    "perspective",
    "pan_tilt",
    "orthographic",
]
vectors3 = st.lists(st.floats(-1.0, 1.0), min_size=3, max_size=3).map(np.array)


@pytest.fixture(scope="module")
def robot():
    return ROBOT


def _terms(task, q, p):
    return task.evaluate(line_of_sight(ROBOT.camera_state(q), p))


def _objectives(which):
    return {
        "none": [],
        "centring": [JointCentring(ROBOT.lower_rad, ROBOT.upper_rad, gain_per_s=1.0)],
        "all": [
            JointCentring(ROBOT.lower_rad, ROBOT.upper_rad, gain_per_s=1.0),
            StandOffBand(min_m=0.8, max_m=1.2, gain_per_s=1.0),
            RollLock(gain_per_s=1.0),
        ],
    }[which]


# -- eq 8: the task is tracked exactly, objectives do not disturb it -------------------------------


@pytest.mark.parametrize("name", TWO_ROW)
@settings(max_examples=25, deadline=None)
@given(
    case=cases(joint_configs(0.3, min_abs_a5_rad=0.2), angle_rad=(0.0, 1.5)),
    p_dot=st.none() | vectors3,
    which=st.sampled_from(["none", "centring", "all"]),
)
def test_task_rate_is_exact_without_limits(name, case, p_dot, which):
    """Jt q_dot = -Kp Psi - P exactly while no limit is active, whatever the objectives."""
    task = make_task(name)
    ctrl = PointingController(
        ROBOT, task, gain_per_s=0.7, objectives=_objectives(which), damping_threshold=0.0
    )
    try:
        terms = _terms(task, case.q_rad, case.p_world_m)
    except TaskUndefinedError:
        assume(False)
    step = ctrl.step(case.q_rad, case.p_world_m, p_dot)
    assume(step.speed_scale == 1.0 and step.joints_at_limit == 0)
    assert step.status == ControlStatus.OK
    r = -0.7 * terms.error
    if p_dot is not None:
        r = r - terms.target_jacobian @ p_dot
    np.testing.assert_allclose(terms.jacobian @ step.q_dot_rad_s, r, rtol=0, atol=1e-9)
    np.testing.assert_array_equal(step.error, terms.error)
    np.testing.assert_allclose(
        step.q_next_rad, case.q_rad + step.q_dot_rad_s * ctrl.period_s, atol=1e-15
    )


@settings(max_examples=40, deadline=None)
@given(case=cases(joint_configs(0.3, min_abs_a5_rad=0.2), angle_rad=(0.0, 1.5)))
def test_objectives_move_only_the_null_space(case):
    task = make_task("stereographic")
    plain = PointingController(ROBOT, task, gain_per_s=0.7).step(case.q_rad, case.p_world_m)
    full = PointingController(ROBOT, task, gain_per_s=0.7, objectives=_objectives("all")).step(
        case.q_rad, case.p_world_m
    )
    assume(plain.speed_scale == full.speed_scale == 1.0)
    assume(plain.joints_at_limit == full.joints_at_limit == 0)
    assume(plain.status == full.status == ControlStatus.OK)
    Jt = _terms(task, case.q_rad, case.p_world_m).jacobian
    dq = full.q_dot_rad_s - plain.q_dot_rad_s
    np.testing.assert_allclose(Jt @ dq, 0.0, atol=1e-9)
    # plain is the minimum-norm solution: the objectives' motion is orthogonal to it
    assert abs(dq @ plain.q_dot_rad_s) <= 1e-9 * max(1.0, np.linalg.norm(dq))


@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.filter_too_much])
@given(case=cases(joint_configs(0.02), angle_rad=(0.0, 2.0)), data=st.data())
def test_strict_priority_with_joints_held(case, data):
    """With joints held at their range boundary the task keeps its rate (when the remaining
    joints can achieve it), objectives included."""
    task = make_task("stereographic")
    ctrl = PointingController(
        ROBOT, task, gain_per_s=0.7, objectives=_objectives("centring"), damping_threshold=0.0
    )
    q = case.q_rad.copy()
    chosen = data.draw(st.lists(st.integers(0, 5), min_size=1, max_size=3, unique=True))
    try:
        # put the chosen joints on the boundary they are driven toward (a few tries, since
        # moving them changes the kinematics)
        for _ in range(3):
            step = ctrl.step(q, case.p_world_m)
            if step.joints_at_limit > 0:
                break
            for i in chosen:
                q[i] = ROBOT.upper_rad[i] if step.q_dot_rad_s[i] > 0 else ROBOT.lower_rad[i]
        terms = _terms(task, q, case.p_world_m)
    except TaskUndefinedError:
        assume(False)
    step = ctrl.step(q, case.p_world_m)
    assume(step.joints_at_limit > 0 and step.speed_scale == 1.0)
    # the remaining joints must span the task: check the reduced Jacobian's rank
    moving = np.abs(step.q_dot_rad_s) > 0  # held joints at the boundary may still move to it
    s = np.linalg.svd(terms.jacobian[:, moving], compute_uv=False)
    assume(s.size >= 2 and s[-1] > 1e-3 * s[0])
    np.testing.assert_allclose(
        terms.jacobian @ step.q_dot_rad_s, -0.7 * terms.error, rtol=0, atol=1e-9
    )


# -- weights ---------------------------------------------------------------------------------------


@settings(max_examples=30, deadline=None)
@given(
    case=cases(joint_configs(0.3, min_abs_a5_rad=0.3), angle_rad=(0.05, 1.2)),
    joint=st.integers(0, 5),
)
def test_heavy_weight_keeps_joint_still(case, joint):
    task = make_task("stereographic")
    w = np.ones(6)
    w[joint] = 1e6
    free = PointingController(ROBOT, task, gain_per_s=0.5).step(case.q_rad, case.p_world_m)
    heavy = PointingController(ROBOT, task, gain_per_s=0.5, joint_weights=w).step(
        case.q_rad, case.p_world_m
    )
    assume(free.status == heavy.status == ControlStatus.OK)
    assume(free.speed_scale == heavy.speed_scale == 1.0)
    assume(free.joints_at_limit == heavy.joints_at_limit == 0)
    # the others must be able to do the task alone (else the heavy joint has to move)
    Jt = _terms(task, case.q_rad, case.p_world_m).jacobian
    others = np.delete(Jt, joint, axis=1)
    s = np.linalg.svd(others, compute_uv=False)
    assume(s[-1] > 0.05 * s[0])
    assert abs(heavy.q_dot_rad_s[joint]) <= 1e-4 * np.abs(heavy.q_dot_rad_s).max()
    assert abs(heavy.q_dot_rad_s[joint]) <= 1e-3 * abs(free.q_dot_rad_s[joint]) + 1e-12
    np.testing.assert_allclose(Jt @ heavy.q_dot_rad_s, Jt @ free.q_dot_rad_s, atol=1e-9)


# -- speed limit -----------------------------------------------------------------------------------


@settings(max_examples=30, deadline=None)
@given(case=cases(joint_configs(0.6), angle_rad=(0.3, 2.5)), fraction=st.floats(0.05, 1.0))
def test_speed_scaling_keeps_direction(case, fraction):
    task = make_task("stereographic")
    slow = PointingController(
        ROBOT, task, gain_per_s=0.01, period_s=0.004, damping_threshold=0.0
    ).step(case.q_rad, case.p_world_m)
    fast = PointingController(
        ROBOT,
        task,
        gain_per_s=50.0,
        period_s=0.004,
        damping_threshold=0.0,
        speed_limit_fraction=fraction,
    ).step(case.q_rad, case.p_world_m)
    assume(slow.joints_at_limit == fast.joints_at_limit == 0 and slow.speed_scale == 1.0)
    limit = ROBOT.speed_limit_rad_s * fraction
    assume(fast.speed_scale < 1.0)
    assert np.all(np.abs(fast.q_dot_rad_s) <= limit * (1.0 + 1e-12))
    assert np.max(np.abs(fast.q_dot_rad_s) / limit) == pytest.approx(1.0, rel=1e-12)
    # same direction as the unscaled law (which is linear in the gain here)
    a, b = slow.q_dot_rad_s, fast.q_dot_rad_s
    assert a @ b / (np.linalg.norm(a) * np.linalg.norm(b)) == pytest.approx(1.0, abs=1e-12)
    np.testing.assert_allclose(b, a * (50.0 / 0.01) * fast.speed_scale, atol=1e-9 * np.abs(b).max())


@settings(max_examples=40, deadline=None)
@given(
    case=cases(joint_configs(0.0), distance_m=(0.01, 5.0)),
    gain=log_uniform(0.1, 1e3),
    fraction=st.floats(0.05, 1.0),
    p_dot=st.none() | vectors3,
    which=st.sampled_from(["none", "all"]),
    name=st.sampled_from(TWO_ROW + ["direction"]),
)
def test_speed_limits_never_exceeded(case, gain, fraction, p_dot, which, name):
    ctrl = PointingController(
        ROBOT,
        make_task(name),
        gain_per_s=gain,
        objectives=_objectives(which),
        speed_limit_fraction=fraction,
    )
    step = ctrl.step(case.q_rad, case.p_world_m, p_dot)
    assert np.all(np.isfinite(step.q_dot_rad_s))
    assert np.all(np.abs(step.q_dot_rad_s) <= ctrl.speed_limit_rad_s * (1.0 + 1e-12))
    assert 0.0 < step.speed_scale <= 1.0


# -- joint range -----------------------------------------------------------------------------------


@st.composite
def _near_limits(draw):
    """Configurations with every joint within 1e-3 rad of a limit (or exactly on it), or a mix."""
    q = np.empty(6)
    for i in range(6):
        lo, hi = float(ROBOT.lower_rad[i]), float(ROBOT.upper_rad[i])
        where = draw(st.sampled_from(["lower", "upper", "free"]))
        off = draw(st.sampled_from([0.0, 1e-9]) | st.floats(0.0, 1e-3))
        q[i] = (
            lo + off
            if where == "lower"
            else hi - off
            if where == "upper"
            else draw(st.floats(lo, hi))
        )
    return q


@settings(max_examples=30, deadline=None)
@given(
    q0=_near_limits(),
    targets=st.lists(vectors3, min_size=1, max_size=3),
    gain=log_uniform(0.5, 50.0),
    margin=st.sampled_from([0.0, 0.01, 0.1]),
    which=st.sampled_from(["none", "centring", "all"]),
    name=st.sampled_from(["stereographic", "stereographic_factored", "direction"]),
)
def test_joint_range_never_left(q0, targets, gain, margin, which, name):
    ctrl = PointingController(
        ROBOT,
        make_task(name),
        gain_per_s=gain,
        joint_margin_rad=margin,
        objectives=_objectives(which),
    )
    lo, hi = ROBOT.lower_rad, ROBOT.upper_rad
    lo_m, hi_m = lo + margin, hi - margin
    q = q0.copy()
    x0, _ = ROBOT.camera_pose(q0)
    for k in range(30):
        p = x0 + 2.0 * targets[k % len(targets)] + np.array([0.0, 0.0, 0.5])
        step = ctrl.step(q, p)  # validated: raises JointLimitError if q ever left the range
        q_next = step.q_next_rad
        assert np.all(q_next >= lo - 1e-12) and np.all(q_next <= hi + 1e-12)
        # inside the margin band: stays; outside it: never moves further out
        inside = (q >= lo_m) & (q <= hi_m)
        assert np.all(q_next[inside] >= lo_m[inside] - 1e-12)
        assert np.all(q_next[inside] <= hi_m[inside] + 1e-12)
        below, above = q < lo_m, q > hi_m
        assert np.all(q_next[below] >= q[below] - 1e-12)
        assert np.all(q_next[above] <= q[above] + 1e-12)
        q = np.clip(q_next, lo, hi)  # drop the 1e-14 rounding, as a robot would


def test_joint_held_reports_count(robot):
    q = np.radians([10, -80, 100, 20, 30, 40])
    q[0] = robot.upper_rad[0]
    x, R = robot.camera_pose(q)
    ctrl = PointingController(robot, make_task("stereographic"), gain_per_s=5.0)
    # a target to the side that A1 would turn toward, past its limit
    for sign in (1.0, -1.0):
        step = ctrl.step(q, x + R @ np.array([sign * 1.0, 0.0, 0.3]))
        assert step.q_next_rad[0] <= robot.upper_rad[0] + 1e-12
    steps = [ctrl.step(q, x + R @ np.array([s * 1.0, t, 0.3])) for s in (1, -1) for t in (1, -1)]
    assert any(s.joints_at_limit >= 1 for s in steps)


# -- hold behaviour --------------------------------------------------------------------------------


@pytest.mark.parametrize("name", ["stereographic", "stereographic_factored", "direction"])
def test_hold_target_at_camera(robot, name):
    q = np.radians([10, -80, 100, 20, 30, 40])
    x, _ = robot.camera_pose(q)
    ctrl = PointingController(robot, make_task(name), objectives=_objectives("all"))
    for p in (x, x + 1e-9):
        step = ctrl.step(q, p, np.ones(3))
        assert step.status == ControlStatus.TARGET_AT_CAMERA
        np.testing.assert_array_equal(step.q_dot_rad_s, 0.0)
        np.testing.assert_array_equal(step.q_next_rad, q)
        assert step.error.size == 0 and math.isnan(step.angle_error_rad)
        assert step.distance_m < 1e-6 and step.speed_scale == 1.0


@pytest.mark.parametrize(
    "name", ["stereographic", "perspective", "pan_tilt", "stereographic_world"]
)
def test_hold_where_task_undefined(robot, name):
    q_down = np.radians([0, -90, 90, 0, 90, 0])  # KRL start pose: camera straight down
    x, R = robot.camera_pose(q_down)
    p = {
        "stereographic": x - 1.0 * R[:, 2],  # straight behind
        "perspective": x + 1.0 * R[:, 0],  # in the camera plane
        "pan_tilt": x + np.array([0.5, 0.5, -1.0]),  # camera vertical
        "stereographic_world": x + np.array([0.5, 0.5, -1.0]),  # camera looking down
    }[name]
    with pytest.raises(TaskUndefinedError):
        _terms(make_task(name), q_down, p)
    ctrl = PointingController(robot, make_task(name), objectives=_objectives("all"))
    step = ctrl.step(q_down, p, np.ones(3))
    assert step.status == ControlStatus.TASK_UNDEFINED
    np.testing.assert_array_equal(step.q_dot_rad_s, 0.0)
    np.testing.assert_array_equal(step.q_next_rad, q_down)
    assert step.error.size == 0 and math.isfinite(step.angle_error_rad)


@settings(max_examples=20, deadline=None)
@given(q=vertical_view_configs("down"), data=st.data())
def test_never_nan_at_degenerate_points(q, data):
    """Straight down, straight behind, in the camera plane: hold or finite, never NaN."""
    x, R = ROBOT.camera_pose(q)
    y = data.draw(
        st.sampled_from([np.array([0, 0, -1.0]), np.array([1.0, 0, 0]), np.array([0, 0, 1.0])])
    )
    for name in TWO_ROW + ["direction"]:
        step = PointingController(ROBOT, make_task(name), objectives=_objectives("all")).step(
            q, x + 1.3 * (R @ y)
        )
        assert np.all(np.isfinite(step.q_dot_rad_s)) and np.all(np.isfinite(step.q_next_rad))


# -- damping ---------------------------------------------------------------------------------------


def test_damped_status_near_singular_task(robot):
    """Where sigma_min(Jt) < threshold the step says so (wrist singular, special setting)."""
    q = np.radians([10, -80, 100, 20, 30, 40])
    x, R = robot.camera_pose(q)
    p = x + 2.0 * R[:, 2]
    task = make_task("stereographic")
    s = np.linalg.svd(_terms(task, q, p).jacobian, compute_uv=False)
    ctrl = PointingController(robot, task, damping_threshold=2.0 * s[-1], damping_max=1.0)
    assert ctrl.step(q, p).status == ControlStatus.DAMPED
    ctrl = PointingController(robot, task, damping_threshold=0.5 * s[-1], damping_max=1.0)
    assert ctrl.step(q, p).status == ControlStatus.OK


# -- bad input -------------------------------------------------------------------------------------


def test_step_bad_input(robot):
    ctrl = PointingController(robot, make_task("stereographic"))
    q = np.radians([10, -80, 100, 20, 30, 40])
    p = np.array([2.0, 0.0, 1.0])
    bad_q = [np.zeros(5), np.zeros((6, 1)), np.array([0, 0, math.nan, 0, 0, 0])]
    for bq in bad_q:
        with pytest.raises(InvalidInputError):
            ctrl.step(bq, p)
    out = q.copy()
    out[1] = robot.upper_rad[1] + 0.01
    with pytest.raises(JointLimitError):
        ctrl.step(out, p)
    for bp in (np.zeros(2), [math.inf, 0, 0], np.zeros((3, 1))):
        with pytest.raises(InvalidInputError):
            ctrl.step(q, bp)
        with pytest.raises(InvalidInputError):
            ctrl.step(q, p, bp)
    with pytest.raises(StereotrackError):
        ctrl.step(q, [math.nan, 0.0, 0.0])


@pytest.mark.parametrize(
    "kwargs",
    [
        dict(gain_per_s=0.0),
        dict(gain_per_s=math.nan),
        dict(period_s=-0.004),
        dict(period_s=math.inf),
        dict(speed_limit_fraction=0.0),
        dict(speed_limit_fraction=1.5),
        dict(joint_margin_rad=-0.1),
        dict(joint_margin_rad=10.0),
        dict(damping_max=-1.0),
        dict(damping_threshold=math.nan),
        dict(joint_weights=np.ones(5)),
        dict(joint_weights=[1, 1, 1, 0, 1, 1]),
        dict(joint_weights=[1, 1, 1, math.nan, 1, 1]),
    ],
)
def test_constructor_bad_input(robot, kwargs):
    with pytest.raises(InvalidInputError):
        PointingController(robot, make_task("stereographic"), **kwargs)


def test_step_and_step_unchecked_agree(robot):
    ctrl = PointingController(robot, make_task("stereographic"), objectives=_objectives("all"))
    q = np.radians([10, -80, 100, 20, 30, 40])
    p, p_dot = np.array([2.0, 0.5, 1.0]), np.array([0.1, -0.2, 0.05])
    a = ctrl.step(list(q), list(p), list(p_dot))
    b = ctrl.step_unchecked(q, p, p_dot)
    for x, y in zip(a, b, strict=True):
        if isinstance(x, np.ndarray):
            np.testing.assert_array_equal(x, y)
        elif isinstance(x, float) and math.isnan(x):
            assert math.isnan(y)
        else:
            assert x == y
