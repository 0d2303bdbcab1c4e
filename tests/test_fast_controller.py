"""The compiled controller (stereotrack.fast) against the reference PointingController.

The reference (numpy on Pinocchio) is the specification: on seeded random inputs, for every
task of TASKS and with the objectives, the joint-range loop, the speed limit, joint weights and
damping active, the fast path gives the same status, joints held and joint speeds to 1e-9
(where the reference itself is more sensitive than that to rounding, see ``_compare``, to 1e-9
plus ten times its own sensitivity: at most a few percent of the random samples), the same hold
behaviour where the task is undefined, and the same errors on bad input.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
import pytest
from strategies import direction_at, target_at

from stereotrack import (
    TASKS,
    ControlStatus,
    InvalidInputError,
    JointLimitError,
    PointingController,
    load_robot,
    make_task,
)
from stereotrack.fast import STATUSES, FastPointingController
from stereotrack.fast.layout import S_GAIN, TASK_IDS, supports_fast
from stereotrack.objectives import JointCentring, RollLock, StandOffBand, UserGradient

ROBOT = load_robot("kr16_2")
LO, HI = ROBOT.lower_rad, ROBOT.upper_rad
TOL = 1e-9
SETTINGS = {
    "plain": {},
    "objectives": {"objectives": (JointCentring(LO, HI, 0.5), StandOffBand(0.8, 1.5, 2.0),
                                  RollLock(1.0, 0.3))},
    "limits": {"gain_per_s": 8.0, "joint_margin_rad": 0.3, "speed_limit_fraction": 0.2,
               "joint_weights": [1.0, 2.0, 1.0, 3.0, 1.0, 0.5],
               "objectives": (JointCentring(LO, HI, 2.0, weights=[1, 1, 0, 1, 1, 1]),)},
}


def _inputs(rng: np.random.Generator, count: int, margin: float = 0.0):  # noqa: ANN202
    """q in range (some at the margin's edge), targets all around the camera, velocities."""
    for i in range(count):
        q = rng.uniform(LO + margin, HI - margin)
        if i % 4 == 0:  # a joint right at (or inside) the controller's margin
            j = rng.integers(q.size)
            q[j] = (LO if rng.random() < 0.5 else HI)[j] + rng.uniform(-0.35, 0.35)
            q = np.clip(q, LO, HI)
        y = rng.normal(size=3)
        p = target_at(q, y / np.linalg.norm(y), rng.uniform(0.3, 3.0))
        yield q, p, rng.normal(scale=0.5, size=3)


def _reference_sensitivity(ref, q, p, p_dot):  # noqa: ANN001, ANN202
    """How much the reference's q_dot moves when q and p change by a relative 1e-15."""
    a = ref.step_unchecked(q, p, p_dot).q_dot_rad_s
    b = ref.step_unchecked(q * (1.0 + 1e-15), p * (1.0 - 1e-15), p_dot).q_dot_rad_s
    return float(np.max(np.abs(a - b)))


class Agreement(NamedTuple):
    statuses: dict
    held: int
    """Inputs where the joint-range loop held a joint."""
    scaled: int
    """Inputs where the speed limit scaled q_dot."""
    relaxed: int
    """Inputs compared to 1e-9 + 10x the reference's own rounding sensitivity, not 1e-9."""
    total: int


def _compare(ref, fast, inputs) -> Agreement:  # noqa: ANN001
    """Assert agreement on every input: statuses equal, speeds to 1e-9 (or, where the reference
    itself moves by more than that under 1e-15 relative changes of q and p, to 1e-9 plus ten
    times that)."""
    statuses, held, scaled, relaxed, total = {}, 0, 0, 0, 0
    for q, p, p_dot in inputs:
        a = ref.step_unchecked(q, p, p_dot)
        b = fast.step_unchecked(q, p, p_dot)
        total += 1
        assert a.status == b.status, (q, p)
        statuses[a.status] = statuses.get(a.status, 0) + 1
        tol = TOL
        diff = float(np.max(np.abs(a.q_dot_rad_s - b.q_dot_rad_s)))
        if diff > TOL:
            tol = TOL + 10.0 * _reference_sensitivity(ref, q, p, p_dot)
            relaxed += 1
        assert diff <= tol, (diff, tol, q, p, p_dot)
        assert a.joints_at_limit == b.joints_at_limit
        assert b.speed_scale == pytest.approx(a.speed_scale, rel=1e-9)
        np.testing.assert_allclose(b.q_next_rad, a.q_next_rad, rtol=0, atol=tol)
        np.testing.assert_allclose(b.error, a.error, rtol=1e-9, atol=1e-12)
        assert b.distance_m == pytest.approx(a.distance_m, rel=1e-12)
        assert b.angle_error_rad == pytest.approx(a.angle_error_rad, abs=1e-12)
        held += a.joints_at_limit > 0
        scaled += a.speed_scale < 1.0
    return Agreement(statuses, held, scaled, relaxed, total)


def test_every_task_of_the_registry_is_compiled():
    assert set(TASK_IDS) == set(TASKS)
    for name in TASKS:
        assert FastPointingController(ROBOT, make_task(name)).compiled, name


@pytest.mark.parametrize("name", sorted(TASKS))
@pytest.mark.parametrize("setting", sorted(SETTINGS))
def test_same_joint_speeds_as_the_reference(name, setting):
    ref = PointingController(ROBOT, make_task(name), **SETTINGS[setting])
    fast = FastPointingController.from_reference(ref)
    rng = np.random.default_rng(sorted(TASKS).index(name) * 10 + sorted(SETTINGS).index(setting))
    agreement = _compare(ref, fast, _inputs(rng, 300))
    assert agreement.statuses.get(ControlStatus.OK, 0) > 100
    assert agreement.relaxed <= 0.05 * agreement.total
    if setting == "limits":  # the joint-range loop and the speed limit really ran
        assert agreement.held > 10
        assert agreement.scaled > 10


@pytest.mark.parametrize(("name", "near_90_deg", "damping"), [
    ("orthographic", True, {}),  # Jt loses rank at 90 deg: damped, then the SVD branch
    ("direction", False, {"damping_threshold": 5.0, "damping_max": 0.5}),  # SVD, damped
    ("stereographic", False, {"damping_threshold": 5.0, "damping_max": 0.5}),  # 2x2, damped
])
def test_damped_pseudoinverse_branches(name, near_90_deg, damping):
    ref = PointingController(ROBOT, make_task(name), objectives=(JointCentring(LO, HI),),
                             **damping)
    fast = FastPointingController.from_reference(ref)
    rng = np.random.default_rng(7)

    def targets():  # noqa: ANN202
        for _ in range(200):
            q = rng.uniform(LO + 0.2, HI - 0.2)
            if near_90_deg:
                theta = math.pi / 2 + rng.choice([-1.0, 1.0]) * 10.0 ** rng.uniform(-9.0, -1.0)
            else:
                theta = rng.uniform(0.0, 0.9 * math.pi)
            p = target_at(q, direction_at(theta, rng.uniform(0.0, 2 * math.pi)), 1.5)
            yield q, p, rng.normal(scale=0.3, size=3)

    agreement = _compare(ref, fast, targets())
    assert agreement.statuses.get(ControlStatus.DAMPED, 0) > 20


def _camera(q):  # noqa: ANN001, ANN202
    x, R = ROBOT.camera_pose(q)
    return x, R


@pytest.mark.parametrize("name", sorted(TASKS))
def test_target_at_the_camera_holds_still(name):
    fast = FastPointingController(ROBOT, make_task(name))
    q = np.radians([10.0, -80.0, 90.0, 5.0, 40.0, 3.0])
    x, _ = _camera(q)
    for p in (x, x + 1e-7, np.array([np.nan, 0.0, 0.0])):
        step = fast.step_unchecked(q, p, None)
        assert step.status is ControlStatus.TARGET_AT_CAMERA
        assert np.all(step.q_dot_rad_s == 0.0)
        np.testing.assert_array_equal(step.q_next_rad, q)
        assert step.error.size == 0
        assert math.isnan(step.angle_error_rad)
        assert (step.speed_scale, step.joints_at_limit) == (1.0, 0)


@pytest.mark.parametrize(("name", "where"), [
    ("stereographic", "behind"),
    ("perspective", "camera_plane"),
    ("pan_tilt", "above"),
    ("stereographic_world", "below"),
])
def test_undefined_task_holds_still_like_the_reference(name, where):
    ref = PointingController(ROBOT, make_task(name))
    fast = FastPointingController.from_reference(ref)
    q = np.radians([10.0, -80.0, 90.0, 5.0, 40.0, 3.0])
    x, _ = _camera(q)
    p = {"behind": target_at(q, np.array([0.0, 0.0, -1.0]), 1.2),
         "camera_plane": target_at(q, direction_at(math.pi / 2, 0.4), 1.2),
         "above": x + np.array([0.0, 0.0, 1.2]),
         "below": x - np.array([0.0, 0.0, 1.2])}[where]
    a, b = ref.step_unchecked(q, p, None), fast.step_unchecked(q, p, None)
    assert a.status is b.status is ControlStatus.TASK_UNDEFINED
    assert np.all(b.q_dot_rad_s == 0.0)
    assert b.error.size == 0
    assert b.angle_error_rad == pytest.approx(a.angle_error_rad, abs=1e-12)
    assert b.distance_m == pytest.approx(a.distance_m, rel=1e-12)


BAD_INPUTS = [
    (np.zeros(5), [2.0, 0.0, 1.0], None),
    ([0.0, -1.0, 1.0, 0.0, np.nan, 0.0], [2.0, 0.0, 1.0], None),
    ([0.0, 1.0, 1.0, 0.0, 0.5, 0.0], [2.0, 0.0, 1.0], None),  # A2 above its range
    ([0.0, -1.0, 1.0, 0.0, 0.5, 0.0], [2.0, 0.0], None),
    ([0.0, -1.0, 1.0, 0.0, 0.5, 0.0], [2.0, np.inf, 1.0], None),
    ([0.0, -1.0, 1.0, 0.0, 0.5, 0.0], [2.0, 0.0, 1.0], [0.0, 0.0, 0.0, 1.0]),
    ([0.0, -1.0, 1.0, 0.0, 0.5, 0.0], [2.0, 0.0, 1.0], [0.0, np.nan, 0.0]),
    ("not joints", [2.0, 0.0, 1.0], None),
]


@pytest.mark.parametrize(("q", "p", "p_dot"), BAD_INPUTS)
def test_bad_input_raises_what_the_reference_raises(q, p, p_dot):
    ref = PointingController(ROBOT, make_task("stereographic"))
    fast = FastPointingController.from_reference(ref)
    with pytest.raises(Exception) as expected:  # noqa: PT011 (compared below)
        ref.step(q, p, p_dot)
    with pytest.raises(type(expected.value)) as got:
        fast.step(q, p, p_dot)
    assert str(got.value) == str(expected.value)
    assert isinstance(got.value, InvalidInputError | JointLimitError | ValueError)


def test_step_into_writes_the_same_speeds_and_outputs():
    fast = FastPointingController(ROBOT, make_task("stereographic"),
                                  objectives=(JointCentring(LO, HI),))
    rng = np.random.default_rng(11)
    out = np.empty(ROBOT.n_joints)
    for q, p, p_dot in _inputs(rng, 50, margin=0.1):
        step = fast.step_unchecked(q, p, p_dot)
        code = fast.step_into(q, p, p_dot, out)
        assert isinstance(code, int) and STATUSES[code] is step.status
        np.testing.assert_array_equal(out, step.q_dot_rad_s)
        code = fast.step_into(q, p, None, out)
        np.testing.assert_array_equal(out, fast.step_unchecked(q, p, None).q_dot_rad_s)


def test_validated_step_equals_the_unchecked_one():
    fast = FastPointingController(ROBOT, make_task("perspective"))
    q = [0.1, -1.2, 1.4, 0.2, 0.7, -0.3]
    x, R = _camera(np.array(q))
    p = x + 1.5 * R[:, 2] + 0.1 * R[:, 1]
    a = fast.step(q, list(p), (0.1, 0.0, 0.2))
    b = fast.step_unchecked(np.array(q), p, np.array([0.1, 0.0, 0.2]))
    np.testing.assert_array_equal(a.q_dot_rad_s, b.q_dot_rad_s)


class _PushA1:
    """A secondary velocity task: move A1 at 0.1 rad/s."""

    def evaluate(self, q_rad, los):  # noqa: ANN001, ANN201
        return np.eye(1, q_rad.size), np.array([0.1])


@pytest.mark.parametrize("extra", [
    {"objectives": (UserGradient(lambda q, los: 0.1 * q),)},
    {"secondary": (_PushA1(),)},
])
def test_what_is_not_compiled_runs_on_the_reference(extra):
    ref = PointingController(ROBOT, make_task("stereographic"), **extra)
    assert not supports_fast(ref)
    fast = FastPointingController.from_reference(ref)
    assert not fast.compiled
    out = np.empty(ROBOT.n_joints)
    for q, p, p_dot in _inputs(np.random.default_rng(5), 20, margin=0.1):
        a = ref.step_unchecked(q, p, p_dot)
        np.testing.assert_array_equal(fast.step_unchecked(q, p, p_dot).q_dot_rad_s,
                                      a.q_dot_rad_s)
        assert STATUSES[fast.step_into(q, p, p_dot, out)] is a.status
        np.testing.assert_array_equal(out, a.q_dot_rad_s)


def test_constructor_takes_the_reference_arguments():
    settings = SETTINGS["limits"]
    fast = FastPointingController(ROBOT, make_task("stereographic"), **settings)
    twin = FastPointingController.from_reference(
        PointingController(ROBOT, make_task("stereographic"), **settings))
    np.testing.assert_array_equal(fast.params, twin.params)
    with pytest.raises(InvalidInputError):
        FastPointingController(ROBOT, make_task("stereographic"), gain_per_s=-1.0)


def test_the_comparison_notices_a_small_difference():
    """The equivalence test can fail: a gain 1e-6 off is caught."""
    ref = PointingController(ROBOT, make_task("stereographic"))
    fast = FastPointingController.from_reference(ref)
    fast.params[S_GAIN] *= 1.0 + 1e-6
    with pytest.raises(AssertionError):
        _compare(ref, fast, _inputs(np.random.default_rng(3), 20, margin=0.1))
