"""What the collision avoidance did in a cycle: its mode and figures
(:class:`~stereotrack.collision.safe_controller.SafePointingController` and its compiled cycle,
:mod:`stereotrack.fast.safe_controller`, both report them)."""

from __future__ import annotations

from enum import StrEnum
from typing import NamedTuple

__all__ = ["AvoidanceInfo", "AvoidanceMode"]


class AvoidanceMode(StrEnum):
    FREE = "free"
    """Nothing within the influence distance: the wrapped controller's command."""
    NULL_SPACE = "null_space"
    """Repulsion and range weighting in the task's null space; the task is exact."""
    AVOIDANCE_PRIMARY = "avoidance_primary"
    """Priority switch: the distance bounds first, the pointing task in what is left."""
    LEADER_UNKNOWN = "leader_unknown"
    """No valid leader joints for too long (or ever): held still."""


class AvoidanceInfo(NamedTuple):
    """What the avoidance did in the last cycle."""

    mode: AvoidanceMode
    min_distance_m: float
    """Smallest signed distance over all pairs (inf without pairs; nan when the leader is
    unknown: mode LEADER_UNKNOWN)."""
    closest_pair: tuple[str, str]
    active_pairs: int
    """Pairs within the influence distance used this cycle."""
    enforced_bounds: int
    """Damper bounds binding in the switched solve (0 unless the priority switched)."""
    bound_violation_m_s: float
    """Largest b - d_dot left after the solve (<= tolerance when all bounds are kept)."""
    in_contact: bool
