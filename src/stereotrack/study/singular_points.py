"""Proposition 1's singular view points of the follower, carried to a placement.

At a configuration q_s with rank J = 5 whose left null vector nu = [nu1; nu2] is a pure force
(nu1 . nu2 = 0), the stereographic task Jacobian Jt(q_s, p) loses rank at the one target

    p_s = x(q_s) + (nu1 x nu2) / |nu1|^2                                    (paper, eq 26)

(:mod:`stereotrack.analysis.singularity`). The configurations do not depend on where the robot
stands, so they are searched once per study, in the robot's base frame
(:func:`stereotrack.analysis.find_singular_configurations`, seeded): :func:`base_view_points`.
A placement moves them with its base, p_world = R_world_base p_base + t_world_base, and
:func:`count_inside` counts those inside the workspace box: targets the leader can bring where
the pointing task is singular for some pose of the follower.
"""

from __future__ import annotations

import numpy as np

from stereotrack.analysis import find_singular_configurations
from stereotrack.robot import Robot

__all__ = ["base_view_points", "count_inside"]


def base_view_points(robot: Robot, seed: int, n_samples: int = 8) -> np.ndarray:
    """(M, 3) the singular view points p_s found, in the robot's base frame."""
    at_origin = robot.placed(np.eye(4))
    found = find_singular_configurations(at_origin, n_samples=n_samples, seed=seed)
    return np.array([f.view_point_m for f in found]).reshape(-1, 3)


def count_inside(p_base_m: np.ndarray, T_world_base: np.ndarray, lo_m: np.ndarray,
                 hi_m: np.ndarray) -> int:
    """How many of the base-frame points lie in the world box [lo, hi] at this placement."""
    p = p_base_m @ T_world_base[:3, :3].T + T_world_base[:3, 3]
    return int(np.count_nonzero(np.all((p >= lo_m) & (p <= hi_m), axis=1)))
