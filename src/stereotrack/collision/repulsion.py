"""The avoidance terms: a repulsive null-space velocity and a velocity damper on each distance.

For each pair i closer than the influence distance d_i < d_inf (:mod:`distances` gives d_i, its
Jacobian Jd_i (1 x n, m/rad) and the leader's share d_obs_i of its rate, m/s):

Repulsive null-space velocity (the secondary objective, projected by (I - J+ Jt) in eq 8):

    v_rep(d) = v_r ((d_inf - d) / (d_inf - d_s))^2     (m/s; v_r for d <= d_s)
    F_rep = sum_i Jd_i^T v_rep(d_i) / (|Jd_i|^2 + eps^2)

each term the least-norm joint velocity that opens distance i at v_rep (eps keeps it bounded
where a distance hardly depends on q); zero at d_inf, so it switches on smoothly.

Velocity damper (after Faverjon & Tournassoud; the condition the priority switch keeps):

    d_i_dot = Jd_i q_dot + d_obs_i >= b(d_i),
    b(d) = -xi (d - d_s) / (d_inf - d)     (m/s), capped at v_sep above

A distance may shrink at any speed as it enters the influence zone (b = -inf at d_inf, so the
bound takes hold gradually and the priority switch engages without a jump in the command), at
xi m/s halfway to d_s, ever slower toward d_s, not at all at d_s, and must grow (at up to
v_sep) below it. In continuous time d never crosses d_s from above; in steps of T it approaches
d_s geometrically (near d_s by the factor 1 - xi T / (d_inf - d_s) per step).

Degenerate cases: a pair in contact or overlapping (d <= 0) has b = min(xi (d_s - d) /
(d_inf - d), v_sep) > 0: the follower is pushed out along the contact normal.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from stereotrack.collision.distances import PairDistance
from stereotrack.errors import InvalidInputError

__all__ = ["AvoidanceSettings", "damper_bound_m_s", "repulsive_velocity", "repulsion_speed_m_s"]


@dataclass(frozen=True)
class AvoidanceSettings:
    """The avoidance's distances (m), speeds (m/s) and limits."""

    influence_m: float = 0.30
    """d_inf: pairs closer than this take part."""
    safety_m: float = 0.13
    """d_s: the distance the velocity damper keeps."""
    damper_speed_m_s: float = 0.6
    """xi: the approach speed allowed halfway between d_inf and d_s."""
    separation_speed_m_s: float = 0.5
    """v_sep: the largest separation speed demanded below d_s."""
    repulsion_speed_m_s: float = 0.3
    """v_r: the null-space repulsion's speed at d_s."""
    jacobian_floor_m: float = 0.05
    """eps in F_rep."""
    max_pairs: int = 6
    """At most this many of the closest pairs are used in a cycle."""
    tolerance_m_s: float = 1e-6
    """A damper bound counts as violated below b - tolerance."""

    def __post_init__(self) -> None:
        if not (0.0 < self.safety_m < self.influence_m) or not np.isfinite(self.influence_m):
            raise InvalidInputError("avoidance distances", "0 < safety_m < influence_m, finite",
                                    f"safety_m={self.safety_m}, influence_m={self.influence_m}")
        for name in ("damper_speed_m_s", "separation_speed_m_s", "jacobian_floor_m"):
            v = getattr(self, name)
            if not (np.isfinite(v) and v > 0):
                raise InvalidInputError(name, "a finite value > 0", f"{v}")
        for name in ("repulsion_speed_m_s", "tolerance_m_s"):
            v = getattr(self, name)
            if not (np.isfinite(v) and v >= 0):
                raise InvalidInputError(name, "a finite value >= 0", f"{v}")
        if not (isinstance(self.max_pairs, int) and self.max_pairs >= 1):
            raise InvalidInputError("max_pairs", "an integer >= 1", f"{self.max_pairs}")


def damper_bound_m_s(distance_m: float, s: AvoidanceSettings) -> float:
    """b(d): the smallest allowed d_dot (module docstring); -inf at and beyond d_inf."""
    gap = s.influence_m - distance_m
    if gap <= 0.0:
        return -math.inf
    return min(-s.damper_speed_m_s * (distance_m - s.safety_m) / gap, s.separation_speed_m_s)


def repulsion_speed_m_s(distance_m: float, s: AvoidanceSettings) -> float:
    """v_rep(d): 0 beyond d_inf, v_r at and below d_s."""
    if distance_m >= s.influence_m:
        return 0.0
    x = min((s.influence_m - distance_m) / (s.influence_m - s.safety_m), 1.0)
    return s.repulsion_speed_m_s * x * x


def repulsive_velocity(pairs: Sequence[PairDistance], n: int, s: AvoidanceSettings) -> np.ndarray:
    """F_rep (n,) rad/s: the joint velocity that opens the distances (module docstring)."""
    F = np.zeros(n)
    eps2 = s.jacobian_floor_m**2
    for p in pairs:
        v = repulsion_speed_m_s(p.distance_m, s)
        if v > 0.0:
            Jd = p.jacobian_m_rad
            F += Jd * (v / (float(Jd @ Jd) + eps2))
    return F
