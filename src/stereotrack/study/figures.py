"""A layout study's figures: per (placement, path) run, per placement, and the score.

Angles in degrees, distances in metres, shares in [0, 1]. Per run (a path's K cycles, the
samples from ``SETTLE_S`` on judged; theta_k the angle between view axis and the true line of
sight, :mod:`stereotrack.sim.summary`):

* ``max_deg``, ``p95_deg``, ``rms_deg``: max, 95th percentile and sqrt(mean theta^2) of theta;
* ``in_view_share``: the share of the judged samples with theta < ``VIEW_DEG`` (1 deg) and
  the line of sight not blocked;
* ``sight_blocked_share``: the share of the judged samples whose line of sight (camera to
  target, less its last 6 cm) enters the leader or a fixed object of the cell, the pedestal
  included (:mod:`stereotrack.study.sight_line`);
* ``min_clearance_m``: the smallest follower-to-leader-or-cell distance, and leader-to-pedestal
  distance (negative: overlap);
* ``pedestal_clearance_m``: the smallest distance from the placement's pedestal
  (:mod:`stereotrack.study.pedestal`) to the leader or the follower's links (+inf: no
  pedestal);
* ``speed_limit_share``: the share of cycles with a joint at its speed limit,
  max_j |q_dot_j| / (speed_fraction v_max_j) >= 1 - 1e-6;
* ``trap_s``: how long a joint sat at an end of its range (within 1e-6 rad).

Per placement, over its paths: the max of ``max_deg``, the 95th percentile and RMS of every
judged sample together, the mean ``in_view_share``, ``speed_limit_share`` and
``sight_blocked_share`` (and its worst path's, ``sight_blocked_share_max``), the smallest
clearances, ``sight_blocker`` (the obstacle that blocks the most judged samples, "" none),
``trap_paths`` (paths with ``trap_s`` >= 0.1 s: a joint-range trap), and from the
static points ``pointable_share`` (the share of the workspace's sampled points the follower
turns to within 1 deg from its start in ``POINT_S``) and ``singular_points`` (Proposition 1's
view points p_s inside the workspace, :mod:`stereotrack.study.singular_points`).

The score, 0 (useless or blocked) to 1:

    score = in_view_share * pointable_share * clip(min_clearance_m / SAFE_CLEARANCE_M, 0, 1)
            * (1 - trap_paths / paths) * (1 - speed_limit_share / 2)
            / ((1 + p95_deg / VIEW_DEG) (1 + singular_points / 10))

A sample whose line of sight is blocked is not in view, whatever theta: a placement that
cannot see the target scores 0 however well it points. Each factor is 1 at its best: every
sample in view, every point reachable, 5 cm of clearance or
more, no trap, never at the speed limit, no error, no singular view point; the p95 term keeps
ranking placements that are all in view by how closely they track.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from stereotrack.sim.summary import HELD_AT_LIMIT_WARN_S, LIMIT_TOLERANCE_RAD

__all__ = ["POINT_S", "SAFE_CLEARANCE_M", "VIEW_DEG", "PlacementFigures", "RunFigures",
           "placement_figures", "run_figures", "score"]

VIEW_DEG = 1.0
SAFE_CLEARANCE_M = 0.05
"""Clearance below this lowers the score linearly to 0 at contact."""
POINT_S = 2.0
"""Time the follower has to turn to a static point of the workspace."""
SPEED_TOLERANCE = 1e-6


class RunFigures(NamedTuple):
    max_deg: float
    p95_deg: float
    rms_deg: float
    in_view_share: float
    min_clearance_m: float
    speed_limit_share: float
    trap_s: float
    sight_blocked_share: float
    pedestal_clearance_m: float


class PlacementFigures(NamedTuple):
    pointable_share: float
    in_view_share: float
    max_deg: float
    p95_deg: float
    rms_deg: float
    min_clearance_m: float
    trap_paths: int
    speed_limit_share: float
    singular_points: int
    sight_blocked_share: float
    sight_blocked_share_max: float
    pedestal_clearance_m: float
    sight_blocker: str
    score: float


def judged_deg(t_s: np.ndarray, angle_error_rad: np.ndarray, settle_s: float) -> np.ndarray:
    """theta in degrees at the samples t >= settle_s (nan, no line of sight: 180 deg)."""
    deg = np.degrees(angle_error_rad[t_s >= settle_s])
    return np.where(np.isnan(deg), 180.0, deg)


def run_figures(t_s: np.ndarray, deg: np.ndarray, q_rad: np.ndarray, q_dot_rad_s: np.ndarray,
                clearance_m: np.ndarray, v_max_rad_s: np.ndarray, lower_rad: np.ndarray,
                upper_rad: np.ndarray, sight_blocked: np.ndarray | None = None,
                pedestal_clearance_m: np.ndarray | None = None) -> RunFigures:
    """One run's figures (module docstring); ``deg`` from :func:`judged_deg`,
    ``sight_blocked`` the same judged samples' blocked lines of sight (None: none blocked),
    ``pedestal_clearance_m`` every sample's (None: no pedestal)."""
    period_s = float(t_s[1] - t_s[0])
    at_speed = np.max(np.abs(q_dot_rad_s) / v_max_rad_s, axis=1) >= 1.0 - SPEED_TOLERANCE
    at_end = np.any((np.abs(q_rad - lower_rad) <= LIMIT_TOLERANCE_RAD)
                    | (np.abs(q_rad - upper_rad) <= LIMIT_TOLERANCE_RAD), axis=1)
    blocked = np.zeros(deg.shape, dtype=bool) if sight_blocked is None else sight_blocked
    pedestal = math.inf if pedestal_clearance_m is None else float(np.min(pedestal_clearance_m))
    return RunFigures(float(deg.max()), float(np.percentile(deg, 95)),
                      float(math.sqrt(float(np.mean(deg * deg)))),
                      float(np.mean((deg < VIEW_DEG) & ~blocked)),
                      min(float(np.nanmin(clearance_m)), pedestal),
                      float(np.mean(at_speed)), float(np.count_nonzero(at_end) * period_s),
                      float(np.mean(blocked)), pedestal)


def score(in_view_share: float, pointable_share: float, min_clearance_m: float,
          trap_paths: int, paths: int, speed_limit_share: float, p95_deg: float,
          singular_points: int) -> float:
    """The module docstring's score."""
    clearance = min(max(min_clearance_m / SAFE_CLEARANCE_M, 0.0), 1.0)
    return (in_view_share * pointable_share * clearance * (1.0 - trap_paths / paths)
            * (1.0 - 0.5 * speed_limit_share)
            / ((1.0 + p95_deg / VIEW_DEG) * (1.0 + singular_points / 10.0)))


def placement_figures(runs: list[RunFigures], judged: list[np.ndarray],
                      point_errors_rad: np.ndarray, singular_points: int,
                      sight_blocker: str = "") -> PlacementFigures:
    """A placement's figures over its runs (``judged``: each run's judged degrees;
    ``sight_blocker``: the name of the obstacle that blocks most of its judged samples)."""
    every = np.concatenate(judged)
    pointable = float(np.mean(np.degrees(np.nan_to_num(point_errors_rad, nan=np.pi)) < VIEW_DEG))
    in_view = float(np.mean([r.in_view_share for r in runs]))
    clearance = float(min(r.min_clearance_m for r in runs))
    traps = sum(r.trap_s >= HELD_AT_LIMIT_WARN_S for r in runs)
    at_speed = float(np.mean([r.speed_limit_share for r in runs]))
    p95 = float(np.percentile(every, 95))
    return PlacementFigures(
        pointable, in_view, float(max(r.max_deg for r in runs)), p95,
        float(math.sqrt(float(np.mean(every * every)))), clearance, int(traps), at_speed,
        int(singular_points), float(np.mean([r.sight_blocked_share for r in runs])),
        float(max(r.sight_blocked_share for r in runs)),
        float(min(r.pedestal_clearance_m for r in runs)), sight_blocker,
        score(in_view, pointable, clearance, traps, len(runs), at_speed, p95, singular_points))
