"""The simulator's scenarios and their built-in defaults.

* ``static``: the target is a fixed point ``target_m`` (world = follower base frame); the
  follower starts at ``q0_deg``.
* ``approach``: the paper's first experiment (Fig. 4): the leader stands still at its home pose,
  the target is its end effector, and the follower starts far off (by default facing away,
  about 150 degrees off).
* ``tracking``: the paper's second experiment (Fig. 5): the follower starts aligned on the
  leader's end effector, and the leader moves under a seeded operator-like motion (speed up to
  ``leader_speed_m_s``).
* ``crossing``: the leader's arm sweeps through the follower (collision avoidance).
  The gantry brings the leader to ``CROSSING_LEADER_BASE_M``, 1.2 m nearer than in the default
  layout, where the two arms cannot touch (their shoulder axes are 3.5 m apart, their reaches
  1.5 m each to the flange). The follower starts aligned on a fixed point on the workpiece table
  (``CROSSING_TARGET_M``); the leader's end effector moves from its home position to the start
  of a horizontal arc about its own vertical axis and swings along it, through the follower's
  camera (see ``CROSSING_ARC_RADIUS_M``), on minimum-jerk legs of peak speed
  ``leader_speed_m_s``. Without avoidance the leader's wrist runs into the follower's camera;
  with it the follower has to move out of the way while it keeps pointing.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from stereotrack.errors import InvalidInputError, UnknownNameError
from stereotrack.sim.leader_motion import LeaderMotion, OperatorMotion, StaticMotion

__all__ = [
    "CROSSING_ARC_HALF_ANGLE_DEG",
    "CROSSING_ARC_HEIGHT_M",
    "CROSSING_ARC_RADIUS_M",
    "CROSSING_LEADER_BASE_M",
    "CROSSING_TARGET_M",
    "SCENARIOS",
    "ScenarioDefaults",
    "SweepMotion",
    "crossing_waypoints",
    "scenario_defaults",
]


class ScenarioDefaults(NamedTuple):
    duration_s: float
    q0_deg: tuple[float, ...]
    uses_leader_arm: bool
    start_aligned: bool
    settle_after_s: float | None
    """For tracking: judge the error after this time instead of after the first 1 degree."""
    leader_base_m: tuple[float, float, float] | None = None
    """Where the gantry carries the leader (None: the cell's default)."""
    target_m: tuple[float, float, float] | None = None
    """A fixed target while the leader moves (None: the leader's end effector)."""


CROSSING_LEADER_BASE_M = (2.6, 0.0, 2.6)
CROSSING_TARGET_M = (2.2, 0.0, 0.75)

SCENARIOS: dict[str, ScenarioDefaults] = {
    "static": ScenarioDefaults(8.0, (0.0, -90.0, 90.0, 0.0, 0.0, 0.0), False, False, None),
    "approach": ScenarioDefaults(10.0, (160.0, -90.0, 90.0, 0.0, 30.0, 0.0), True, False, None),
    "tracking": ScenarioDefaults(20.0, (0.0, -90.0, 90.0, 0.0, 0.0, 0.0), True, True, 1.0),
    "crossing": ScenarioDefaults(13.0, (0.0, -90.0, 90.0, 0.0, 0.0, 0.0), True, True, None,
                                 leader_base_m=CROSSING_LEADER_BASE_M,
                                 target_m=CROSSING_TARGET_M),
}

DEFAULT_STATIC_TARGET_M = (2.0, 0.5, 1.0)

CROSSING_ARC_RADIUS_M = 1.35
"""The crossing sweep: the leader's end effector on a horizontal arc about the leader's own
vertical axis (its arm swung round by A1, as a clock hand), this far from the axis, at height
``CROSSING_ARC_HEIGHT_M``, from ``-CROSSING_ARC_HALF_ANGLE_DEG`` to ``+...`` about the -x
direction. With the leader at ``CROSSING_LEADER_BASE_M`` the arc passes 5 cm in front of the
follower's camera (at about (1.20, 0, 1.09) when it looks at the crossing target from its start
pose), at 88 % of the leader's reach all along."""
CROSSING_ARC_HEIGHT_M = 1.15
CROSSING_ARC_HALF_ANGLE_DEG = 40.0


def crossing_waypoints(r0_world_m: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The crossing's two legs: r0 to the arc's start (a segment), then the arc (31 points)."""
    cx, cy, _ = CROSSING_LEADER_BASE_M
    phi = np.radians(np.linspace(-CROSSING_ARC_HALF_ANGLE_DEG, CROSSING_ARC_HALF_ANGLE_DEG, 31))
    arc = np.column_stack([cx - CROSSING_ARC_RADIUS_M * np.cos(phi),
                           cy + CROSSING_ARC_RADIUS_M * np.sin(phi),
                           np.full(phi.size, CROSSING_ARC_HEIGHT_M)])
    return np.vstack([np.asarray(r0_world_m, dtype=float), arc[0]]), arc


@dataclass(frozen=True)
class SweepMotion:
    """r(t) along polylines ("legs"), each on its own minimum-jerk time profile.

    Leg j (total length L_j) starts after a pause of ``pause_s`` and takes 1.875 L_j / v_peak:
    its arc length s(t) = L_j (10 x^3 - 15 x^4 + 6 x^5), x = (t - t_j) / duration, whose peak
    rate is 1.875 L_j / duration = v_peak. Each leg starts where the previous one ends; the
    motion rests at the last point. (A polyline's corners turn the velocity: keep them small.)
    """

    legs: tuple[np.ndarray, ...]
    """Each (N_j >= 2, 3): points in the world, m."""
    peak_speed_m_s: float = 0.5
    pause_s: float = 0.5

    def sample(self, t_s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        if not (np.isfinite(self.peak_speed_m_s) and self.peak_speed_m_s > 0):
            raise InvalidInputError("peak_speed_m_s", "a finite speed > 0",
                                    f"{self.peak_speed_m_s}")
        first = np.asarray(self.legs[0], dtype=float)
        r = np.tile(first[0], (t_s.size, 1))
        v = np.zeros((t_s.size, 3))
        legs = [np.asarray(leg, dtype=float) for leg in self.legs]
        starts, durations = [], []
        start = 0.0
        for P in legs:
            length = float(np.cumsum(np.linalg.norm(np.diff(P, axis=0), axis=1))[-1])
            start += self.pause_s
            starts.append(start)
            durations.append(max(1.875 * length / self.peak_speed_m_s, 1e-9))
            start += durations[-1]
        # leg j decides the samples from its start to the next leg's (at rest at its end in
        # between); t_s is ascending
        bounds = np.searchsorted(t_s, np.asarray(starts + [np.inf]), side="left")
        for j, P in enumerate(legs):
            i0, i1 = int(bounds[j]), int(bounds[j + 1])
            if i1 <= i0:
                continue
            seg = np.diff(P, axis=0)
            seg_len = np.linalg.norm(seg, axis=1)
            cum = np.concatenate([[0.0], np.cumsum(seg_len)])
            length = float(cum[-1])
            x = np.clip((t_s[i0:i1] - starts[j]) / durations[j], 0.0, 1.0)
            s_m = length * x**3 * (10.0 - 15.0 * x + 6.0 * x * x)
            s_dot = length * 30.0 * x * x * (1.0 - x) ** 2 / durations[j]
            k = np.clip(np.searchsorted(cum, s_m, side="right") - 1, 0, seg.shape[0] - 1)
            unit = seg[k] / np.maximum(seg_len[k], 1e-300)[:, None]
            r[i0:i1] = P[k] + (s_m - cum[k])[:, None] * unit
            v[i0:i1] = s_dot[:, None] * unit
        return r, v


def scenario_defaults(name: str) -> ScenarioDefaults:
    try:
        return SCENARIOS[name]
    except KeyError:
        raise UnknownNameError("scenario", name, list(SCENARIOS)) from None


def leader_motion(
    name: str, r0_world_m: np.ndarray, seed: int, leader_speed_m_s: float,
    box_half_m: tuple[float, float, float] | None = None,
) -> LeaderMotion:
    """The leader's reference motion of a scenario, about its start point r0 (tracking: kept
    in the box r0 +- ``box_half_m``, None: OperatorMotion's default box)."""
    if name == "tracking":
        if box_half_m is None:
            return OperatorMotion(r0_world_m, seed=seed, max_speed_m_s=leader_speed_m_s)
        return OperatorMotion(r0_world_m, seed=seed, max_speed_m_s=leader_speed_m_s,
                              box_half_m=tuple(box_half_m))
    if name == "crossing":
        return SweepMotion(crossing_waypoints(r0_world_m), peak_speed_m_s=leader_speed_m_s)
    return StaticMotion(r0_world_m)
