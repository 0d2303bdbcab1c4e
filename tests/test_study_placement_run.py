"""A layout study's run of one placement on one path is ``simulate``'s run, number for number:
the study's follower (built once per placement, reset before each path) against ``simulate``
with the same SimConfig in the same cell, for two placements and two paths each."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from stereotrack.cell.cell_file import default_cell_file
from stereotrack.sim import Cell, simulate
from stereotrack.study.leader_paths import leader_path, leader_start_deg
from stereotrack.study.pedestal import with_pedestal
from stereotrack.study.placement_run import PlacedFollower
from stereotrack.study.placements import Placement, PlacementRegion
from stereotrack.study.run_config import run_config
from stereotrack.study.settings import StudySettings, path_seed


@pytest.fixture(scope="module")
def lab():
    cell = default_cell_file()
    op = cell.operator
    leader = cell.leader_robot()
    q_leader = leader_start_deg(leader, cell.leader.start_deg, np.array(op.workspace_min_m),
                                np.array(op.workspace_max_m))
    return cell, leader, q_leader


@pytest.mark.parametrize("placement", [Placement(0, 0.0, 0.0, 0.0, 0.0),
                                       Placement(1, -0.6, 1.2, -35.0, 0.3)])
def test_a_placement_on_two_paths_is_what_simulate_computes(lab, placement):
    cell, leader, q_leader = lab
    settings = StudySettings(PlacementRegion((-1.0, 1.0), (-1.0, 1.0)), duration_s=1.5)
    configs = [run_config(settings, cell, path_seed(0, j), cell.follower.start_deg, q_leader)
               for j in range(2)]
    collision = with_pedestal(cell.collision, placement)  # the second stands on a pedestal
    placed = PlacedFollower(cell.follower_robot().placed(np.eye(4)), leader, collision,
                            placement.T_world_base(), configs[0])
    start = placed.start_deg(cell.follower.start_deg, leader_path(leader, configs[0]).p_world_m[0])
    for config in configs:
        config = replace(config, q0_deg=start)
        run = placed.run(config, leader_path(leader, config))
        reference = simulate(config, Cell(placed.robot, leader, collision))
        assert reference.compiled
        np.testing.assert_array_equal(run.angle_error_rad, reference.angle_error_rad)
        np.testing.assert_array_equal(run.q_rad, reference.q_rad)
        np.testing.assert_array_equal(run.q_dot_rad_s, reference.q_dot_rad_s)
        np.testing.assert_array_equal(run.clearance_m, reference.clearance_m)
        assert np.degrees(np.nanmax(run.angle_error_rad)) < 1.0  # it tracks: a real check


def test_the_start_looks_at_the_workspace_from_a_turned_base(lab):
    cell, leader, q_leader = lab
    settings = StudySettings(PlacementRegion((-1.0, 1.0), (-1.0, 1.0)), duration_s=1.5)
    config = run_config(settings, cell, path_seed(0, 0), cell.follower.start_deg, q_leader)
    turned = Placement(1, 0.0, 0.0, 150.0, 0.0)  # the base's x axis away from the leader
    placed = PlacedFollower(cell.follower_robot().placed(np.eye(4)), leader, cell.collision,
                            turned.T_world_base(), config)
    p0 = leader_path(leader, config).p_world_m[0]
    start = np.radians(placed.start_deg(cell.follower.start_deg, p0))
    x, R = placed.robot.camera_pose(start)
    z = (p0 - x) / np.linalg.norm(p0 - x)
    assert np.degrees(np.arccos(np.clip(R[:, 2] @ z, -1, 1))) < 1e-3
