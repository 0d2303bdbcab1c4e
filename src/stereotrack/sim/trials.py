"""Seeded random (start configuration, static target) pairs for convergence statistics.

Start joints are uniform in the inner 80 % of every joint range; the target is placed relative
to the start camera: at an angle theta uniform in [0, ``max_angle_deg``] from the view axis, a
uniform azimuth about it, and a distance uniform in [``min_distance_m``, ``max_distance_m``].
So the initial angle errors are uniform over [0, max_angle_deg] by construction.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from stereotrack.errors import InvalidInputError
from stereotrack.robot import Robot

__all__ = ["Trials", "random_trials"]


class Trials(NamedTuple):
    q0_rad: np.ndarray
    """(N, n) start configurations."""
    p_world_m: np.ndarray
    """(N, 3) static targets."""
    initial_error_deg: np.ndarray
    """(N,) initial angle errors."""


def random_trials(
    robot: Robot,
    n: int,
    seed: int,
    *,
    max_angle_deg: float = 179.0,
    min_distance_m: float = 1.0,
    max_distance_m: float = 2.5,
    inner_fraction: float = 0.8,
) -> Trials:
    """``n`` seeded trials (see the module docstring)."""
    if not (isinstance(n, int) and n >= 1):
        raise InvalidInputError("n", "a number of trials >= 1", f"{n!r}")
    rng = np.random.default_rng(seed)
    span = robot.upper_rad - robot.lower_rad
    margin = 0.5 * (1.0 - inner_fraction) * span
    q0 = rng.uniform(robot.lower_rad + margin, robot.upper_rad - margin, size=(n, robot.n_joints))
    theta = np.radians(rng.uniform(0.0, max_angle_deg, n))
    phi = rng.uniform(0.0, 2.0 * math.pi, n)
    dist = rng.uniform(min_distance_m, max_distance_m, n)
    local = np.column_stack([np.sin(theta) * np.cos(phi), np.sin(theta) * np.sin(phi),
                             np.cos(theta)])
    p = np.empty((n, 3))
    for i in range(n):
        x, R = robot.camera_pose(q0[i])
        p[i] = x + dist[i] * (R @ local[i])
    return Trials(q0, p, np.degrees(theta))
