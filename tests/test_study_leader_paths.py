"""The leader's start in the workspace box, the box's reach, and the paths over it."""

from __future__ import annotations

import numpy as np
import pytest

from stereotrack.cell.cell_file import default_cell_file
from stereotrack.errors import WorkspaceUnreachableError
from stereotrack.study.leader_paths import leader_path, leader_start_deg
from stereotrack.study.placements import PlacementRegion
from stereotrack.study.run_config import run_config
from stereotrack.study.settings import StudySettings, path_seed


def test_the_leader_starts_at_the_box_centre_and_its_paths_stay_in_the_box_at_its_speed():
    cell = default_cell_file()
    leader = cell.leader_robot()
    lo, hi = np.array(cell.operator.workspace_min_m), np.array(cell.operator.workspace_max_m)
    q = leader_start_deg(leader, cell.leader.start_deg, lo, hi)
    assert np.linalg.norm(leader.camera_pose(np.radians(q))[0] - 0.5 * (lo + hi)) < 0.01
    settings = StudySettings(PlacementRegion((0.0, 1.0), (0.0, 1.0)), duration_s=8.0,
                             estimator="none", delay_s=0.0, noise_m=0.0)
    config = run_config(settings, cell, path_seed(0, 1), cell.follower.start_deg, q)
    path = leader_path(leader, config)
    assert path.t_s.size == 2001 and path.p_dot_control_world_m_s is None
    np.testing.assert_array_equal(path.p_control_world_m, path.p_world_m)  # none, no delay
    assert np.all(path.p_world_m >= lo - 0.01) and np.all(path.p_world_m <= hi + 0.01)
    speed = np.linalg.norm(np.diff(path.p_world_m, axis=0), axis=1) / config.period_s
    assert speed.max() <= cell.operator.max_speed_m_s * 1.05
    assert np.ptp(path.p_world_m, axis=0).max() > 0.2  # it moves


def test_a_box_beyond_the_leaders_arm_is_refused_with_the_points():
    cell = default_cell_file()
    with pytest.raises(WorkspaceUnreachableError) as exc:
        leader_start_deg(cell.leader_robot(), cell.leader.start_deg, np.array([0.6, -0.8, 0.9]),
                         np.array([3.37, 0.8, 1.938]))
    assert exc.value.points_m and max(exc.value.misses_m) > 0.01
