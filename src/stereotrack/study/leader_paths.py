"""The leader's side of a layout study: its start inside the workspace box, the box's reach,
and the operator-like paths, each exactly as ``simulate`` computes the tracking scenario.

World frame: the cell's, z up; metres, seconds. The workspace is the cell file's box
``[operator] workspace_min_m .. workspace_max_m``.

* :func:`leader_start_deg`: the leader's joints with its tool at the box's centre c, from the
  cell file's ``leader.start_deg`` by the leader's own resolved-rate loop
  (:func:`stereotrack.sim.leader_arm.track_reference`) on the static reference r = c for
  ``REACH_S``; the centres of the box's six faces, drawn in to ``REACH_FRACTION`` of the
  half-sides (where the operator motion turns back), are then each tracked from there the same
  way, and a point the tool stays more than ``REACH_TOLERANCE_M`` from is out of reach
  (:class:`~stereotrack.errors.WorkspaceUnreachableError`).
* :func:`leader_path`: one path: the tracking scenario's operator motion about c (kept in the
  box c +- half its sides, at up to the cell's ``operator.max_speed_m_s``), the leader arm on it,
  the measurement and the target estimate: the arrays ``simulate`` makes for the same
  :class:`~stereotrack.sim.SimConfig` (:func:`stereotrack.study.run_config.run_config`). They do
  not depend on the follower: a worker computes each path once and keeps it for every placement.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from stereotrack.errors import WorkspaceUnreachableError
from stereotrack.robot import Robot
from stereotrack.sim.leader_arm import track_reference
from stereotrack.sim.measurement import MeasurementModel
from stereotrack.sim.scenarios import leader_motion
from stereotrack.sim.target_estimates import ESTIMATORS

__all__ = ["REACH_S", "REACH_TOLERANCE_M", "LeaderPath", "leader_path", "leader_start_deg"]

REACH_S = 4.0
"""How long the leader may take to a point of the box (its loop at 20/s, speed-limited)."""
REACH_TOLERANCE_M = 0.01
REACH_FRACTION = 0.8
"""The operator motion reverses a set-point that points out of 0.8 x the box's half-sides."""
PERIOD_REACH_S = 0.01


class LeaderPath(NamedTuple):
    """One path's arrays (K + 1 samples at t_k = k T)."""

    t_s: np.ndarray
    p_world_m: np.ndarray
    """(K+1, 3) the true target (the leader's tool point)."""
    q_leader_rad: np.ndarray
    """(K+1, nl) the leader's joints."""
    p_control_world_m: np.ndarray
    """(K+1, 3) what the follower's controller is given (the estimate)."""
    p_dot_control_world_m_s: np.ndarray | None
    """(K+1, 3) the estimate's velocity, None for the ``none`` estimate (P = 0)."""


def _track_static(leader: Robot, q0_rad: np.ndarray, point_m: np.ndarray) -> tuple[np.ndarray,
                                                                                   float]:
    t = np.arange(int(REACH_S / PERIOD_REACH_S) + 1) * PERIOD_REACH_S
    r = np.tile(point_m, (t.size, 1))
    run = track_reference(leader, q0_rad, t, r, np.zeros_like(r))
    q = run.q_rad[-1]
    return q, float(np.linalg.norm(leader.camera_pose(q)[0] - point_m))


def leader_start_deg(leader: Robot, start_deg: tuple[float, ...], lo_m: np.ndarray,
                     hi_m: np.ndarray) -> tuple[float, ...]:
    """The leader's joints (deg) with its tool at the box's centre; raises
    WorkspaceUnreachableError for the points it cannot reach (module docstring)."""
    lo, hi = np.asarray(lo_m, dtype=float), np.asarray(hi_m, dtype=float)
    centre = 0.5 * (lo + hi)
    q_c, miss = _track_static(leader, leader.check_joints(np.radians(start_deg), "leader start"),
                              centre)
    if miss > REACH_TOLERANCE_M:
        raise WorkspaceUnreachableError([tuple(centre.tolist())], [miss])
    far, misses = [], []
    half = REACH_FRACTION * 0.5 * (hi - lo)
    for axis in range(3):
        for sign in (-1.0, 1.0):
            point = centre.copy()
            point[axis] += sign * half[axis]
            miss = _track_static(leader, q_c, point)[1]
            if miss > REACH_TOLERANCE_M:
                far.append(tuple(point.tolist()))
                misses.append(miss)
    if far:
        raise WorkspaceUnreachableError(far, misses)
    return tuple(np.degrees(q_c).tolist())


def leader_path(leader: Robot, config) -> LeaderPath:  # noqa: ANN001 (a SimConfig)
    """The path of ``config`` (its seed, duration, period, leader start and box, the
    measurement and the estimate): simulate's stages 1-3 for the tracking scenario."""
    K = max(int(round(config.duration_s / config.period_s)), 1)
    t = np.arange(K + 1) * config.period_s
    q_home = np.radians(np.asarray(config.leader_q0_deg, dtype=float))
    r0 = leader.camera_pose(q_home)[0]
    r, r_dot = leader_motion(config.scenario, r0, config.seed, config.leader_speed_m_s,
                             config.leader_box_half_m).sample(t)
    run = track_reference(leader, q_home, t, r, r_dot)
    meas = MeasurementModel(config.delay_s, config.noise_m, config.seed).measure(t, run.p_world_m)
    p_ctrl, v_ctrl = ESTIMATORS[config.estimator](t, meas, run.p_world_m, run.v_world_m_s, config)
    return LeaderPath(t, run.p_world_m, run.q_rad, p_ctrl, v_ctrl)
