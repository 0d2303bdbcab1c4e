"""What a calibration error costs in pointing, on the simulator's tracking scenario (the paper's
Fig. 5: the leader under the seeded operator-like motion, the follower tracking its tool).

The follower's controller runs on the believed cell (its camera frame and the leader's base
as believed: the drawn, or the calibrated, values); the physical cell is the true one. At each
cycle k after the scenario's settling time, with the believed line of sight y_b = R_b^T (p_b -
x_b) / |p_b - x_b| (what the controller drives onto the view axis) and the true one y_t =
R_t^T (p_t - x_t) / |p_t - x_t| (camera pose x_t, R_t of the true camera at the same joints, p_t
the true tool point at the leader's joints),

    pointing error from the calibration   e_k = angle(y_b, y_t),

which is the true pointing error when the controller's own (tracking) error is zero; the
true pointing error with the tracking lag included, angle(e3_t, p_t - x_t), is reported
beside it (``total_max_deg``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from stereotrack.robot import Robot

__all__ = ["PointingError", "tracking_pointing_error"]


@dataclass(frozen=True)
class PointingError:
    max_deg: float
    """max_k e_k (module docstring)."""
    rms_deg: float
    total_max_deg: float
    """The true pointing error with the tracking lag, its max."""


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def tracking_pointing_error(true_follower: Robot, true_leader: Robot, believed_follower: Robot,
                            believed_leader: Robot, duration_s: float | None = None,
                            seed: int = 0) -> PointingError:
    """The tracking scenario run on the believed cell, judged against the true one."""
    from stereotrack.sim import Cell
    from stereotrack.sim.scenarios import scenario_defaults
    from stereotrack.sim.simulator import SimConfig, angle_errors_rad, simulate

    run = simulate(SimConfig(scenario="tracking", duration_s=duration_s, seed=seed),
                   cell=Cell(believed_follower, believed_leader))
    settle = scenario_defaults("tracking").settle_after_s or 0.0
    rows = np.flatnonzero(run.t_s >= min(settle, 0.5 * run.t_s[-1]))
    e = np.empty(rows.size)
    p_true = np.empty((rows.size, 3))
    for j, k in enumerate(rows):
        x_b, R_b = believed_follower.camera_pose(run.q_rad[k])
        x_t, R_t = true_follower.camera_pose(run.q_rad[k])
        p_true[j] = true_leader.camera_pose(run.q_leader_rad[k])[0]
        y_b = _unit(R_b.T @ (run.p_world_m[k] - x_b))
        y_t = _unit(R_t.T @ (p_true[j] - x_t))
        e[j] = np.arctan2(np.linalg.norm(np.cross(y_b, y_t)), float(y_b @ y_t))
    total = angle_errors_rad(true_follower, run.q_rad[rows], p_true)
    deg = np.degrees(e)
    return PointingError(float(deg.max()), float(np.sqrt(np.mean(deg**2))),
                         float(np.degrees(np.nanmax(total))))
