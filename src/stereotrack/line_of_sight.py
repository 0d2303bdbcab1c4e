"""The line of sight from the camera to the target, in camera coordinates, and its derivatives.

With the camera centre x, the camera axes R = [e1 e2 e3] (world), the target p (world) and
z = p - x, the unit line of sight in camera coordinates is (paper, eq 10)

    y = R^T z / |z|.

Its derivatives (Appendix I, eq 33-37), with J = [Jv; Jw] the camera Jacobian in world
coordinates and S(.) the skew-symmetric matrix of eq 18:

    dy/dt = -(1/|z|) S(y)^2 R^T z_dot + S(y) R^T w,     z_dot = p_dot - Jv q_dot,  w = Jw q_dot

    dy/dq = (1/|z|) S(y)^2 R^T Jv + S(y) R^T Jw         (3 x n)
    dy/dp = -(1/|z|) S(y)^2 R^T                         (3 x 3)

Degenerate case: y is undefined when the target is at the camera centre (|z| = 0). Below
``MIN_DISTANCE_M`` :func:`line_of_sight` raises :class:`~stereotrack.errors.TargetAtCameraError`.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from stereotrack.errors import TargetAtCameraError
from stereotrack.robot import CameraState

__all__ = ["MIN_DISTANCE_M", "LineOfSight", "line_of_sight", "skew"]

MIN_DISTANCE_M = 1e-6
"""Smallest camera-target distance for which the line of sight is computed."""


class LineOfSight(NamedTuple):
    """Everything a task needs at one configuration and target (world coordinates)."""

    x_world_m: np.ndarray
    """Camera centre, (3,)."""
    R_world_camera: np.ndarray
    """Camera axes e1 e2 e3 as columns, (3, 3)."""
    J_world: np.ndarray
    """Camera Jacobian [Jv; Jw], (6, n)."""
    p_world_m: np.ndarray
    """Target, (3,)."""
    distance_m: float
    """|p - x|."""
    u_world: np.ndarray
    """Unit line of sight (p - x)/|p - x| in world coordinates, (3,)."""
    y: np.ndarray
    """Unit line of sight in camera coordinates, R^T u, (3,)."""
    dy_dq: np.ndarray
    """(3, n), eq 37."""
    dy_dp: np.ndarray
    """(3, 3), eq 37."""


def skew(v: np.ndarray) -> np.ndarray:
    """S(v) of eq 18: S(v) w = v x w."""
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


def line_of_sight(camera: CameraState, p_world_m: np.ndarray) -> LineOfSight:
    """Line of sight y and its derivatives (eq 37) for a camera state and a target.

    Raises TargetAtCameraError when |p - x| < MIN_DISTANCE_M.
    """
    x, R, J = camera
    z = p_world_m - x
    d = float(np.sqrt(z @ z))
    if not d >= MIN_DISTANCE_M:  # also catches NaN
        raise TargetAtCameraError(d, MIN_DISTANCE_M)
    u = z / d
    y = R.T @ u
    S = skew(y)
    S2_RT = (S @ S) @ R.T
    dy_dq = (S2_RT @ J[:3]) / d + S @ (R.T @ J[3:])
    dy_dp = -S2_RT / d
    return LineOfSight(x, R, J, p_world_m, d, u, y, dy_dq, dy_dp)
