"""Figures of merit of one run (the JSON that ``stereotrack simulate --json`` prints).

The angle error is measured against the TRUE target p(t), not the measurement:

    theta(t) = acos(e3 . (p - x) / |p - x|)     (the paper's Fig. 4 and 5)

Settling: the error statistics after settling are taken after the first time theta < 1 degree
(or, for the tracking scenario, after ``settle_after_s``); they are None if that never happens.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

__all__ = ["HELD_AT_LIMIT_WARN_S", "LIMIT_TOLERANCE_RAD", "RunSummary", "first_time_below",
           "limit_warnings", "summarize_errors"]

LIMIT_TOLERANCE_RAD = 1e-6
"""A joint this close to an end of its range is at its limit."""

HELD_AT_LIMIT_WARN_S = 0.1
"""A joint at its limit for at least this long in a run is warned about."""


@dataclass(frozen=True)
class RunSummary:
    task: str
    scenario: str
    period_s: float
    duration_s: float
    initial_error_deg: float
    final_error_deg: float
    time_to_1deg_s: float | None
    time_to_0_1deg_s: float | None
    max_error_deg_after_settle: float | None
    rms_error_deg_after_settle: float | None
    max_joint_speed_ratio: float
    held_cycles: int
    """Cycles in which the controller held still (undefined task or no line of sight)."""
    wall_time_s: float
    min_clearance_m: float | None = None
    """Smallest distance between any follower link and any leader link or cell object over the
    run (m; negative: penetration depth), from stereotrack.collision's capsules and cell file."""
    robot: str = ""
    """The follower robot's name."""
    compiled_path: bool = False
    """The follower's loop ran on the compiled path."""
    warnings: tuple[str, ...] = ()
    """What the run did that a user should know: a collision, a joint held at its limit."""
    target: str = "leader"
    """Where the target came from: leader, vision or fused."""
    image_max_error_deg_after_settle: float | None = None
    image_rms_error_deg_after_settle: float | None = None
    """The angle error the picture shows (the marker's direction against the view axis, at
    each accepted capture after settling), beside the kinematic one above; None without
    images."""
    vision_frames: int = 0
    vision_accepted: int = 0
    """Captures, and those the estimator took."""
    vision_rejected: int = 0
    """Captures the measurement refused or the estimator did not take (its gate)."""
    vision_latency_median_ms: float | None = None
    vision_latency_p99_ms: float | None = None
    vision_latency_clock: str | None = None
    """Capture to the first target that includes the image, over the accepted images; on
    simulated time ("simulated": the drawn capture-to-result latency rounded up to the control
    cycle, not this machine's processing time: :mod:`stereotrack.sim.image_target_run`)."""
    coasting_s: float = 0.0
    holding_s: float = 0.0
    """Time the estimate spent coasting on its motion model and holding (no position
    measurement for longer than the estimator's limits)."""

    def to_dict(self) -> dict[str, object]:
        return asdict(self)


def first_time_below(t_s: np.ndarray, error_deg: np.ndarray, threshold_deg: float) -> float | None:
    """First time the error is below the threshold, or None."""
    below = np.flatnonzero(error_deg < threshold_deg)
    return float(t_s[below[0]]) if below.size else None


def summarize_errors(
    t_s: np.ndarray, error_deg: np.ndarray, settle_after_s: float | None
) -> tuple[float | None, float | None]:
    """(max, rms) of the error after settling (see module docstring)."""
    start = settle_after_s if settle_after_s is not None else first_time_below(t_s, error_deg, 1.0)
    if start is None:
        return None, None
    tail = error_deg[t_s >= start]
    if tail.size == 0:
        return None, None
    return float(tail.max()), float(math.sqrt(float(np.mean(tail * tail))))


def limit_warnings(t_s: np.ndarray, q_rad: np.ndarray, lower_rad: np.ndarray,
                   upper_rad: np.ndarray) -> list[str]:
    """One line per joint that sat at an end of its range for HELD_AT_LIMIT_WARN_S or more."""
    if q_rad.shape[0] < 2:
        return []
    period_s = float(t_s[1] - t_s[0])
    held = {side: np.count_nonzero(np.abs(q_rad - limits) <= LIMIT_TOLERANCE_RAD, axis=0)
            for side, limits in (("lower", lower_rad), ("upper", upper_rad))}
    out = []
    for j in range(q_rad.shape[1]):
        for side, limit in (("lower", lower_rad[j]), ("upper", upper_rad[j])):
            held_s = float(held[side][j]) * period_s
            if held_s >= HELD_AT_LIMIT_WARN_S:
                out.append(f"joint {j + 1} held at its {side} limit ({math.degrees(limit):.1f} "
                           f"deg) for {held_s:.2f} s of {float(t_s[-1]):.2f} s")
    return out
