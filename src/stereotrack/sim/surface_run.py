"""A tool kept normal to a curved surface while the null space holds the stand-off and sweeps
along the surface (paper, eq 25). For the report's "other tasks" section.

The controller is eq 8 with :class:`~stereotrack.tasks.surface_normal.SurfaceNormalTask` as
the task and the secondary tasks :class:`~stereotrack.surface_motion.SurfaceStandOff` and
:class:`~stereotrack.surface_motion.SurfaceSweep` in its null space (strict priority). The
target point handed to the controller is the surface's centre (or axis point): the task does
not use it.

Recorded per cycle: the alignment error acos(e3 . d) in degrees (d the direction toward the
surface along its normal), the stand-off error s(x) - stand_off_m in metres, and the distance
travelled along the surface.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from stereotrack.controller import PointingController
from stereotrack.objectives import JointCentring
from stereotrack.robot import Robot
from stereotrack.surface_motion import SurfaceStandOff, SurfaceSweep
from stereotrack.surfaces import Cylinder, Sphere, Surface
from stereotrack.tasks.surface_normal import SurfaceNormalTask

__all__ = ["SurfaceRun", "default_surfaces", "run_surface_task"]


class SurfaceRun(NamedTuple):
    t_s: np.ndarray
    alignment_error_deg: np.ndarray
    distance_error_m: np.ndarray
    path_length_m: np.ndarray
    q_rad: np.ndarray


def default_surfaces() -> dict[str, tuple[Surface, tuple[float, ...]]]:
    """A sphere (r 0.35 m) and a vertical cylinder (r 0.3 m) beside the KR 16-2, with start
    joints (deg) about 10 degrees off the normal and 5 cm off the 0.25 m stand-off."""
    q0 = (0.0, -60.0, 60.0, 90.0, 50.0, 0.0)
    return {
        "sphere": (Sphere(np.array([1.6758, -0.7033, 1.2293]), 0.35), q0),
        "cylinder": (Cylinder(np.array([1.6508, -0.66, 0.0]), np.array([0.0, 0.0, 1.0]), 0.3), q0),
    }


def run_surface_task(
    robot: Robot,
    surface: Surface,
    q0_deg: tuple[float, ...],
    *,
    stand_off_m: float = 0.25,
    sweep_speed_m_s: float = 0.05,
    gain_per_s: float = 4.0,
    period_s: float = 0.012,
    duration_s: float = 10.0,
    centring_gain_per_s: float = 0.0,
) -> SurfaceRun:
    """Run the surface-normal task; see the module docstring."""
    ctrl = PointingController(
        robot, SurfaceNormalTask(surface), gain_per_s=gain_per_s, period_s=period_s,
        secondary=[SurfaceStandOff(surface, stand_off_m, 2.0),
                   SurfaceSweep(surface, sweep_speed_m_s)],
        objectives=[JointCentring(robot.lower_rad, robot.upper_rad, centring_gain_per_s)],
    )
    anchor = surface.point_m if isinstance(surface, Cylinder) else surface.centre_m
    K = int(round(duration_s / period_s))
    q = robot.check_joints(np.radians(np.asarray(q0_deg, dtype=float))).copy()
    Q = np.empty((K + 1, robot.n_joints))
    align = np.empty(K + 1)
    dist = np.empty(K + 1)
    path = np.zeros(K + 1)
    x_prev = None
    for k in range(K + 1):
        x, R = robot.camera_pose(q)
        nrm = surface.normal(x)
        cos = float(np.clip(R[:, 2] @ nrm.d_world, -1.0, 1.0))
        align[k] = math.degrees(math.acos(cos))
        dist[k] = nrm.distance_m - stand_off_m
        if x_prev is not None:
            path[k] = path[k - 1] + float(np.linalg.norm(x - x_prev))
        x_prev = x
        Q[k] = q
        if k < K:
            q = ctrl.step_unchecked(q, anchor, None).q_next_rad
    return SurfaceRun(np.arange(K + 1) * period_s, align, dist, path, Q)
