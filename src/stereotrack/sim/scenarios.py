"""The simulator's scenarios and their built-in defaults.

* ``static``: the target is a fixed point ``target_m`` (world = follower base frame); the
  follower starts at ``q0_deg``.
* ``approach``: the paper's first experiment (Fig. 4): the leader stands still at its home pose,
  the target is its end effector, and the follower starts far off (by default facing away,
  about 150 degrees off).
* ``tracking``: the paper's second experiment (Fig. 5): the follower starts aligned on the
  leader's end effector, and the leader moves under a seeded operator-like motion (speed up to
  ``leader_speed_m_s``).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from stereotrack.errors import UnknownNameError
from stereotrack.sim.leader_motion import LeaderMotion, OperatorMotion, StaticMotion

__all__ = ["SCENARIOS", "ScenarioDefaults", "scenario_defaults"]


class ScenarioDefaults(NamedTuple):
    duration_s: float
    q0_deg: tuple[float, ...]
    uses_leader_arm: bool
    start_aligned: bool
    settle_after_s: float | None
    """For tracking: judge the error after this time instead of after the first 1 degree."""


SCENARIOS: dict[str, ScenarioDefaults] = {
    "static": ScenarioDefaults(8.0, (0.0, -90.0, 90.0, 0.0, 0.0, 0.0), False, False, None),
    "approach": ScenarioDefaults(10.0, (160.0, -90.0, 90.0, 0.0, 30.0, 0.0), True, False, None),
    "tracking": ScenarioDefaults(20.0, (0.0, -90.0, 90.0, 0.0, 0.0, 0.0), True, True, 1.0),
}

DEFAULT_STATIC_TARGET_M = (2.0, 0.5, 1.0)


def scenario_defaults(name: str) -> ScenarioDefaults:
    try:
        return SCENARIOS[name]
    except KeyError:
        raise UnknownNameError("scenario", name, list(SCENARIOS)) from None


def leader_motion(
    name: str, r0_world_m: np.ndarray, seed: int, leader_speed_m_s: float
) -> LeaderMotion:
    """The leader's reference motion of a scenario, about its start point r0."""
    if name == "tracking":
        return OperatorMotion(r0_world_m, seed=seed, max_speed_m_s=leader_speed_m_s)
    return StaticMotion(r0_world_m)
