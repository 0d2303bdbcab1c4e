"""The compiled collision-avoiding cycle against the reference SafePointingController."""

from __future__ import annotations

import numpy as np
import pytest

from stereotrack import load_robot
from stereotrack.collision import (
    AvoidanceMode,
    CellBox,
    CellDescription,
    CollisionModel,
    SafePointingController,
    cell_collision_model,
)
from stereotrack.controller import ControlStatus
from stereotrack.fast.sim_loop import run_safe_follower_fast
from stereotrack.sim import SimConfig, make_controller, paper_cell, simulate
from stereotrack.sim.follower import run_follower
from stereotrack.sim.scenarios import CROSSING_LEADER_BASE_M
from stereotrack.sim.simulator import angle_errors_rad

TOL = 1e-9


def _assert_same(ref: SafePointingController, fast: SafePointingController, a, b) -> None:  # noqa: ANN001
    np.testing.assert_allclose(b.q_dot_rad_s, a.q_dot_rad_s, rtol=0, atol=TOL)
    np.testing.assert_allclose(b.error, a.error, rtol=0, atol=TOL)
    assert b.status is a.status
    assert b.joints_at_limit == a.joints_at_limit
    assert b.speed_scale == pytest.approx(a.speed_scale, abs=TOL)
    assert b.distance_m == pytest.approx(a.distance_m, abs=TOL)
    assert np.isnan(a.angle_error_rad) == np.isnan(b.angle_error_rad)
    if not np.isnan(a.angle_error_rad):
        assert b.angle_error_rad == pytest.approx(a.angle_error_rad, abs=TOL)
    ra, rb = ref.last, fast.last
    assert (rb.mode, rb.closest_pair, rb.active_pairs, rb.enforced_bounds, rb.in_contact) == (
        ra.mode, ra.closest_pair, ra.active_pairs, ra.enforced_bounds, ra.in_contact)
    assert rb.min_distance_m == pytest.approx(ra.min_distance_m, abs=TOL)
    assert rb.bound_violation_m_s == pytest.approx(ra.bound_violation_m_s, abs=TOL)


@pytest.fixture(scope="module")
def crossing():
    config = SimConfig(scenario="crossing", avoid=True)
    run = simulate(config)
    cell = paper_cell(leader_base_m=CROSSING_LEADER_BASE_M)
    return config, run, cell, cell_collision_model(cell.follower, cell.leader)


def test_every_cycle_of_a_crossing_run_equals_the_reference(crossing):
    config, run, cell, model = crossing
    pointing = make_controller(cell.follower, config)
    ref = SafePointingController(pointing, model, compiled=False)
    fast = SafePointingController(pointing, model)
    assert fast.compiled and not ref.compiled
    modes = set()
    for k in range(run.q_dot_rad_s.shape[0]):
        q, p, ql = run.q_rad[k], run.p_world_m[k], run.q_leader_rad[k]
        ref.observe_leader(ql)
        fast.observe_leader(ql)
        _assert_same(ref, fast, ref.step_unchecked(q, p, None), fast.step_unchecked(q, p, None))
        modes.add(ref.last.mode)
    assert {AvoidanceMode.NULL_SPACE, AvoidanceMode.AVOIDANCE_PRIMARY} <= modes


def test_compiled_loop_is_the_python_loop_with_the_reference(crossing):
    config, run, cell, model = crossing
    K = 700  # the first 8.4 s: the leader reaches the follower, the priority switches (~7.1 s)
    q_leader = run.q_leader_rad[:K]
    rows = iter(q_leader)
    ref = SafePointingController(make_controller(cell.follower, config), model,
                                 leader_source=rows.__next__, compiled=False)
    slow = run_follower(ref, run.q_rad[0], run.p_world_m[:K])
    fast = run_safe_follower_fast(SafePointingController(make_controller(cell.follower, config),
                                                         model),
                                  run.q_rad[0], run.p_world_m[:K], None, q_leader)
    np.testing.assert_allclose(fast.q_rad, slow.q_rad, rtol=0, atol=1e-9)
    np.testing.assert_array_equal(fast.status, slow.status)
    assert (fast.mode == 2).any()  # the priority switch happened within these cycles
    np.testing.assert_allclose(fast.q_rad, run.q_rad[:K + 1], rtol=0, atol=1e-9)
    # the angles the loop takes from the cycle's own camera pose: the reference's
    p_true = run.p_world_m[:K + 1]
    timed = run_safe_follower_fast(SafePointingController(make_controller(cell.follower, config),
                                                          model),
                                   run.q_rad[0], run.p_world_m[:K], None, q_leader,
                                   p_true_world_m=p_true)
    np.testing.assert_array_equal(timed.q_rad, fast.q_rad)
    np.testing.assert_allclose(timed.angle_error_rad, angle_errors_rad(cell.follower,
                                                                       timed.q_rad, p_true),
                               rtol=0, atol=1e-12)


def _box(robot, q, gap_m: float) -> CellBox:  # noqa: ANN001
    x, _ = robot.camera_pose(q)
    return CellBox("cube", (0.2, 0.2, 0.2), (x[0] + 0.05, x[1], x[2] - 0.13 - gap_m - 0.1),
                   (0.0, 0.0, 0.0), "boxes")


@pytest.mark.parametrize("gap_m", [0.25, 0.15, 0.05, 0.0, -0.03])
def test_near_a_box_in_contact_and_without_a_line_of_sight(gap_m):
    """Null space, priority switch, contact (negative gap) and the held statuses with pairs."""
    robot = load_robot("kr16_2")
    q_home = np.radians([0.0, -90.0, 90.0, 0.0, 0.0, 0.0])
    cell = CellDescription("test", 0.0, (), (_box(robot, q_home, gap_m),))
    model = CollisionModel(robot, None, cell)
    pointing = make_controller(robot, SimConfig())
    ref = SafePointingController(pointing, model, compiled=False)
    fast = SafePointingController(pointing, model)
    rng = np.random.default_rng(int(100 * (gap_m + 1)))
    statuses = set()
    for target in range(5):
        for _ in range(8):
            q = q_home + rng.normal(scale=0.02, size=6)
            x, R = robot.camera_pose(q)
            p = [np.array([2.5, 0.8, 0.6]), np.array([2.5, -0.1, 1.2]),
                 np.array([0.5, 2.0, 0.3]),
                 x.copy(),                # at the camera: no line of sight
                 x - 1.5 * R[:, 2],       # straight behind: stereographic undefined
                 ][target]
            a, b = ref.step_unchecked(q, p, None), fast.step_unchecked(q, p, None)
            _assert_same(ref, fast, a, b)
            statuses.add(a.status)
    assert {ControlStatus.TARGET_AT_CAMERA, ControlStatus.TASK_UNDEFINED} <= statuses
