"""Proposition 1's view points carried to a placement and counted in the workspace."""

from __future__ import annotations

import numpy as np

from stereotrack.robot import load_robot
from stereotrack.study.placements import Placement
from stereotrack.study.singular_points import base_view_points, count_inside


def test_the_points_found_lie_about_the_robot_in_its_base_frame():
    robot = load_robot("kr16_2")
    points = base_view_points(robot, seed=0, n_samples=2)
    assert points.shape[0] > 0 and points.shape[1] == 3
    assert np.all(np.linalg.norm(points, axis=1) < 5.0)  # about the robot, in its base frame


def test_a_placement_moves_the_points_with_its_base():
    p_base = np.array([[1.0, 0.0, 1.0], [0.0, 1.0, 1.0]])
    T = Placement(1, 2.0, 0.0, 90.0, 0.5).T_world_base()
    # yaw 90: (1, 0, 1) -> (2, 1, 1.5), (0, 1, 1) -> (1, 0, 1.5)
    assert count_inside(p_base, T, np.array([1.5, 0.5, 1.0]), np.array([2.5, 1.5, 2.0])) == 1
    assert count_inside(p_base, T, np.array([0.5, -0.5, 1.0]), np.array([2.5, 1.5, 2.0])) == 2
    assert count_inside(p_base, np.eye(4), np.array([5.0, 5.0, 5.0]), np.array([6.0] * 3)) == 0
