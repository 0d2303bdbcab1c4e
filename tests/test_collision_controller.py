"""The safe controller: the null-space repulsion leaves the task alone, the priority switch keeps
the bounds, degenerate geometry gives a clear and safe behaviour."""

from __future__ import annotations

import logging
import math

import numpy as np
import pytest

from stereotrack import load_robot
from stereotrack.collision import (
    AvoidanceMode,
    AvoidanceSettings,
    CellBox,
    CellDescription,
    CellDistances,
    CollisionModel,
    SafePointingController,
    damper_bound_m_s,
)
from stereotrack.controller import ControlStatus, PointingController
from stereotrack.errors import InvalidInputError
from stereotrack.line_of_sight import line_of_sight
from stereotrack.sim import SimConfig, align, make_controller, paper_cell, simulate
from stereotrack.sim.scenarios import CROSSING_LEADER_BASE_M
from stereotrack.tasks import make_task

Q_HOME = np.radians([0.0, -90.0, 90.0, 0.0, 0.0, 0.0])
TARGET = np.array([2.5, 0.8, 0.6])
"""Off the view axis (error about 40 degrees): the task has work to do."""
NEAR_TARGET = np.array([2.5, -0.1, 1.2])
"""About 6 degrees off the view axis: the task needs little motion (room to spare)."""


def _cell(*boxes: CellBox) -> CellDescription:
    return CellDescription("test", 0.0, (), tuple(boxes))


def _box_near_camera(gap_m: float, robot, q) -> CellBox:  # noqa: ANN001
    """A 0.2 m cube under the camera, its top ``gap_m`` below the camera capsule.

    At the home pose the camera capsule (radius 0.05, 0.16 long) stands vertical 0.05 m in
    front of the flange, so its lowest point is 0.13 m below the flange centre.
    """
    x, _ = robot.camera_pose(q)
    return CellBox("cube", (0.2, 0.2, 0.2), (x[0] + 0.05, x[1], x[2] - 0.13 - gap_m - 0.1),
                   (0.0, 0.0, 0.0), "boxes")


def _controllers(cell: CellDescription, **kw):  # noqa: ANN202
    robot = load_robot("kr16_2")
    pointing = make_controller(robot, SimConfig())
    safe = SafePointingController(pointing, CollisionModel(robot, None, cell), **kw)
    return robot, pointing, safe


def _min_distance(safe: SafePointingController, q: np.ndarray) -> float:
    d = CellDistances(safe.collision)
    d.update(safe.collision.joint_vector(q, None))
    return d.minimum()[1]


@pytest.mark.parametrize("compiled", [False, True])
def test_free_space_is_the_wrapped_controller_bit_for_bit(compiled):
    """The reference path runs the wrapped controller; the compiled one its compiled twin."""
    from stereotrack.fast import FastPointingController

    robot, pointing, safe = _controllers(_cell(), range_weighting_gain=0.0, compiled=compiled)
    assert safe.compiled is compiled
    inner = FastPointingController.from_reference(pointing) if compiled else pointing
    q = Q_HOME.copy()
    for _ in range(50):
        a = inner.step_unchecked(q, TARGET, None)
        b = safe.step_unchecked(q, TARGET, None)
        assert safe.last.mode is AvoidanceMode.FREE
        for field in a._fields:
            va, vb = getattr(a, field), getattr(b, field)
            assert np.array_equal(va, vb), field
        q = a.q_next_rad


def test_own_solve_reproduces_the_wrapped_controller_without_repulsion():
    """A pair inside the influence distance, no repulsion, no weighting, no bound binding."""
    robot = load_robot("kr16_2")
    cube = _box_near_camera(0.25, robot, Q_HOME)
    settings = AvoidanceSettings(repulsion_speed_m_s=0.0)
    _, pointing, safe = _controllers(_cell(cube), settings=settings, range_weighting_gain=0.0)
    a = pointing.step_unchecked(Q_HOME, TARGET, None)
    b = safe.step_unchecked(Q_HOME, TARGET, None)
    assert safe.last.mode is AvoidanceMode.NULL_SPACE
    assert safe.last.active_pairs >= 1
    np.testing.assert_allclose(b.q_dot_rad_s, a.q_dot_rad_s, rtol=0, atol=1e-12)


@pytest.mark.parametrize("weighting", [0.0, 1.0])
def test_repulsion_acts_in_the_null_space_only(weighting):
    """With room to spare, the task-space velocity Jt q_dot (the pointing error's rate) is
    unchanged to 1e-9 while the joints move the camera away from the cube."""
    robot = load_robot("kr16_2")
    cube = _box_near_camera(0.2, robot, Q_HOME)
    _, pointing, safe = _controllers(_cell(cube), range_weighting_gain=weighting)
    plain = pointing.step_unchecked(Q_HOME, NEAR_TARGET, None)
    step = safe.step_unchecked(Q_HOME, NEAR_TARGET, None)
    assert safe.last.mode is AvoidanceMode.NULL_SPACE
    los = line_of_sight(robot.camera_state(Q_HOME), NEAR_TARGET)
    assert 0.05 < math.acos(los.y[2]) < 0.15
    terms = make_task("stereographic").evaluate(los)
    Jt = terms.jacobian
    np.testing.assert_allclose(Jt @ step.q_dot_rad_s, Jt @ plain.q_dot_rad_s, rtol=0, atol=1e-9)
    np.testing.assert_allclose(Jt @ step.q_dot_rad_s, -4.0 * terms.error, rtol=0, atol=1e-9)
    np.testing.assert_allclose(step.error, plain.error, rtol=0, atol=1e-15)
    assert np.linalg.norm(step.q_dot_rad_s - plain.q_dot_rad_s) > 1e-3
    d = CellDistances(safe.collision)
    d.update(Q_HOME)
    i = safe.collision.pair_index("follower/camera", "cell/cube")
    Jd = d.pair(i).jacobian_m_rad
    assert Jd @ step.q_dot_rad_s > Jd @ plain.q_dot_rad_s + 1e-3  # opens the gap


def _crossing_state(speed_factor: float):  # noqa: ANN202
    """The crossing run without avoidance, at the first sample the leader is within 0.2 m."""
    run = simulate(SimConfig(scenario="crossing", avoid=False))
    k = int(np.flatnonzero(run.clearance_m < 0.2)[0])
    q_dot_leader = (run.q_leader_rad[k] - run.q_leader_rad[k - 1]) / 0.012 * speed_factor
    return run, k, q_dot_leader


def test_priority_switch_keeps_every_bound_when_the_null_space_cannot():
    run, k, q_dot_leader = _crossing_state(speed_factor=4.0)
    cell = paper_cell(leader_base_m=CROSSING_LEADER_BASE_M)
    from stereotrack.collision import cell_collision_model

    model = cell_collision_model(cell.follower, cell.leader)
    pointing = make_controller(cell.follower, run.config)
    safe = SafePointingController(pointing, model)
    q, ql, p = run.q_rad[k], run.q_leader_rad[k], run.p_world_m[k]
    safe.observe_leader(ql, q_dot_leader)
    step = safe.step_unchecked(q, p, None)
    assert safe.last.mode is AvoidanceMode.AVOIDANCE_PRIMARY
    assert safe.last.enforced_bounds >= 1
    assert safe.last.bound_violation_m_s < 1e-6
    # every bound holds for the command; the plain eq 8 command breaks one
    d = CellDistances(model)
    d.update(model.joint_vector(q, ql))
    plain = pointing.step_unchecked(q, p, None)
    s = safe.settings
    worst_plain = math.inf
    for i in np.flatnonzero(d.distances_m() < s.influence_m):
        pr = d.pair(int(i), q_dot_leader)
        b = damper_bound_m_s(pr.distance_m, s)
        assert pr.jacobian_m_rad @ step.q_dot_rad_s + pr.obstacle_rate_m_s >= b - 1e-6
        worst_plain = min(worst_plain, pr.jacobian_m_rad @ plain.q_dot_rad_s
                          + pr.obstacle_rate_m_s - b)
    assert worst_plain < -1e-3
    assert np.all(np.abs(step.q_dot_rad_s) <= pointing.speed_limit_rad_s * (1 + 1e-9))


def test_overlapping_at_start_pushes_apart_with_a_warning(caplog):
    robot = load_robot("kr16_2")
    cube = _box_near_camera(-0.06, robot, Q_HOME)  # 6 cm into the camera
    _, _, safe = _controllers(_cell(cube))
    d0 = _min_distance(safe, Q_HOME)
    assert d0 < -0.05
    q = Q_HOME.copy()
    with caplog.at_level(logging.WARNING, logger="stereotrack.collision.safe_controller"):
        step = safe.step_unchecked(q, TARGET, None)
    assert safe.last.in_contact
    assert safe.last.mode is AvoidanceMode.AVOIDANCE_PRIMARY
    assert "in contact" in caplog.text
    assert np.all(np.isfinite(step.q_dot_rad_s))
    distances = [d0]
    for _ in range(150):
        step = safe.step_unchecked(q, TARGET, None)
        q = step.q_next_rad
        distances.append(_min_distance(safe, q))
    assert all(b >= a - 1e-9 for a, b in zip(distances, distances[1:], strict=False)
               if a < safe.settings.safety_m - 0.01)
    assert distances[-1] >= safe.settings.safety_m - 0.01
    assert not safe.last.in_contact


def test_touching_exactly_moves_apart():
    robot = load_robot("kr16_2")
    cube = _box_near_camera(0.0, robot, Q_HOME)
    _, _, safe = _controllers(_cell(cube))
    d0 = _min_distance(safe, Q_HOME)
    assert abs(d0) < 1e-6
    step = safe.step_unchecked(Q_HOME, TARGET, None)
    assert safe.last.in_contact
    assert _min_distance(safe, step.q_next_rad) > d0 + 1e-4


def test_without_a_line_of_sight_it_still_avoids_and_otherwise_holds():
    robot = load_robot("kr16_2")
    x, _ = robot.camera_pose(Q_HOME)
    # no obstacle near: held still, like the wrapped controller
    _, _, safe = _controllers(_cell(), range_weighting_gain=0.0)
    step = safe.step_unchecked(Q_HOME, x, None)
    assert step.status is ControlStatus.TARGET_AT_CAMERA
    assert np.all(step.q_dot_rad_s == 0.0)
    # an obstacle inside the safety distance: it moves away all the same
    cube = _box_near_camera(0.05, robot, Q_HOME)
    _, _, safe = _controllers(_cell(cube))
    step = safe.step_unchecked(Q_HOME, x, None)
    assert step.status is ControlStatus.TARGET_AT_CAMERA
    assert np.linalg.norm(step.q_dot_rad_s) > 1e-3
    assert _min_distance(safe, step.q_next_rad) > _min_distance(safe, Q_HOME)


def test_leader_source_is_called_once_per_cycle_and_inputs_are_checked():
    cell = paper_cell()
    from stereotrack.collision import cell_collision_model

    model = cell_collision_model(cell.follower, cell.leader)
    calls = []

    def source():  # noqa: ANN202
        calls.append(1)
        return np.radians([0.0, -90.0, 90.0, 0.0, 90.0, 0.0])

    pointing = PointingController(cell.follower, make_task("stereographic"))
    safe = SafePointingController(pointing, model, leader_source=source)
    q = align(pointing, Q_HOME, TARGET)
    for _ in range(3):
        safe.step_unchecked(q, TARGET, None)
    assert len(calls) == 3
    with pytest.raises(InvalidInputError):
        safe.observe_leader(np.zeros(5))
    with pytest.raises(InvalidInputError):
        safe.step(q, [np.nan, 0.0, 0.0])
    with pytest.raises(InvalidInputError):
        AvoidanceSettings(safety_m=0.4, influence_m=0.3)
    # the wrapped controller's attributes, for code written against PointingController
    assert safe.robot is pointing.robot and safe.period_s == pointing.period_s


def test_invalid_leader_samples_stand_in_briefly_then_hold_still(caplog):
    """NaN or wrong-shape leader joints never disable avoidance silently: the last valid ones
    stand in for leader_stale_s, then the follower holds still (OBSTACLE_UNKNOWN)."""
    import logging

    from stereotrack.collision import cell_collision_model
    from stereotrack.collision.safe_controller import AvoidanceMode

    cell = paper_cell()
    model = cell_collision_model(cell.follower, cell.leader)
    q_leader = np.radians([40.0, -60.0, 100.0, 0.0, 30.0, 0.0])  # not the model's rest pose
    samples = iter([q_leader] * 2 + [np.full(6, np.nan)] * 12 + [np.zeros(5)] + [q_leader] * 2)
    pointing = PointingController(cell.follower, make_task("stereographic"))
    T = pointing.period_s
    safe = SafePointingController(pointing, model, leader_source=lambda: next(samples),
                                  leader_stale_s=10 * T)
    q = align(pointing, Q_HOME, TARGET) + np.radians([5.0, 0, 0, 0, 0, 0])
    distances = []
    with caplog.at_level(logging.WARNING):
        statuses = []
        for _ in range(17):
            statuses.append(safe.step_unchecked(q, TARGET, None))
            distances.append(safe.last.min_distance_m)
    moving = [np.linalg.norm(s.q_dot_rad_s) > 1e-6 for s in statuses]
    # the stand-in is the last valid leader (same q, same leader: the same distance)
    assert np.isfinite(distances[1]) and distances[2:12] == [distances[1]] * 10
    # 2 valid, 10 invalid within the stale time (last valid joints), 2 NaN + 1 bad shape: hold
    assert moving[:12] == [True] * 12
    for s in statuses[12:15]:
        assert s.status is ControlStatus.OBSTACLE_UNKNOWN
        assert np.all(s.q_dot_rad_s == 0.0) and np.array_equal(s.q_next_rad, q)
        assert np.isfinite(s.angle_error_rad) and np.isfinite(s.distance_m)
    assert safe.last.mode is not AvoidanceMode.LEADER_UNKNOWN  # valid again: moving again
    assert moving[15:] == [True, True]
    assert safe.invalid_leader_samples == 13
    assert "invalid leader joints" in caplog.text and "valid again" in caplog.text


def test_a_leader_source_that_never_gives_valid_joints_holds_from_the_first_cycle():
    from stereotrack.collision import cell_collision_model

    cell = paper_cell()
    model = cell_collision_model(cell.follower, cell.leader)
    pointing = PointingController(cell.follower, make_task("stereographic"))
    safe = SafePointingController(pointing, model, leader_source=lambda: [np.nan] * 6)
    q = align(pointing, Q_HOME, TARGET) + np.radians([5.0, 0, 0, 0, 0, 0])
    step = safe.step(q, TARGET)
    assert step.status is ControlStatus.OBSTACLE_UNKNOWN and np.all(step.q_dot_rad_s == 0.0)
    with pytest.raises(InvalidInputError):
        SafePointingController(pointing, model, leader_stale_s=float("nan"))


def test_a_leader_source_that_reuses_its_buffer_cannot_spoil_the_stand_in():
    """The source writes NaN into the array it returned before: the stand-in is a copy."""
    from stereotrack.collision import cell_collision_model

    cell = paper_cell()
    model = cell_collision_model(cell.follower, cell.leader)
    buffer = np.radians([40.0, -60.0, 100.0, 0.0, 30.0, 0.0])
    calls = []

    def source():  # noqa: ANN202
        calls.append(1)
        if len(calls) > 1:
            buffer[:] = np.nan
        return buffer

    pointing = PointingController(cell.follower, make_task("stereographic"))
    safe = SafePointingController(pointing, model, leader_source=source)
    q = align(pointing, Q_HOME, TARGET)
    for _ in range(4):
        safe.step_unchecked(q, TARGET, None)
        assert np.all(np.isfinite(safe.distances.distances_m()))
        assert np.isfinite(safe.last.min_distance_m)
