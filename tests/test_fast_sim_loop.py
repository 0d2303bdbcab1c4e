"""The simulator's compiled angle errors and clearance against the Python reference."""

from __future__ import annotations

import numpy as np

from stereotrack.collision import cell_collision_model, clearance_m
from stereotrack.fast.sim_loop import angle_errors_fast
from stereotrack.sim import SimConfig, paper_cell, simulate
from stereotrack.sim.simulator import angle_errors_rad


def test_angle_errors_equal_the_reference_including_the_undefined_row():
    result = simulate(SimConfig(scenario="tracking", period_s=0.012, duration_s=3.0))
    robot = paper_cell().follower
    P = result.p_world_m.copy()
    P[7] = robot.camera_pose(result.q_rad[7])[0]  # at the camera: nan
    ref = angle_errors_rad(robot, result.q_rad, P)
    fast = angle_errors_fast(robot, result.q_rad, P)
    assert np.isnan(ref[7]) and np.isnan(fast[7])
    np.testing.assert_allclose(fast, ref, rtol=0, atol=1e-12)
    np.testing.assert_allclose(result.angle_error_rad, angle_errors_rad(robot, result.q_rad,
                                                                        result.p_world_m),
                               rtol=0, atol=1e-12)


def test_simulated_clearance_equals_coal_at_its_samples():
    result = simulate(SimConfig(scenario="tracking", period_s=0.004, duration_s=2.0))
    cell = paper_cell()
    rows = np.flatnonzero(np.isfinite(result.clearance_m))
    assert rows.size > 50 and rows[-1] == result.t_s.size - 1
    ref = clearance_m(cell_collision_model(cell.follower, cell.leader), result.q_rad[rows],
                      result.q_leader_rad[rows])
    np.testing.assert_allclose(result.clearance_m[rows], ref, rtol=0, atol=1e-9)
