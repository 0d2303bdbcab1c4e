"""The paper's lab cell: a floor-mounted follower and a gantry-mounted leader (Section VIII).

World frame: the follower's base, z up. The leader (a KR 16 by default) hangs upside down from
a gantry at ``leader_base_m``, facing the follower (its base x axis points toward -x of the
world), so that its end effector works about 1.5-2 m in front of the follower's camera, as in
the paper's Fig. 3.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from stereotrack.robot import Robot, load_robot

__all__ = ["Cell", "LEADER_HOME_DEG", "gantry_pose", "paper_cell"]

LEADER_HOME_DEG = (0.0, -90.0, 90.0, 0.0, 90.0, 0.0)
"""The leader's start pose (KUKA's KRL start pose): flange pointing away from its base."""

DEFAULT_LEADER_BASE_M = (3.8, 0.0, 2.6)


def gantry_pose(position_m: tuple[float, float, float]) -> np.ndarray:
    """T_world_base of an upside-down robot at ``position_m`` facing -x: Rz(pi) Rx(pi)."""
    T = np.eye(4)
    T[:3, :3] = np.diag([-1.0, 1.0, -1.0])
    T[:3, 3] = position_m
    return T


@dataclass(frozen=True)
class Cell:
    follower: Robot
    leader: Robot
    collision: Any = None
    """The cell's static objects (:class:`stereotrack.collision.cell_file.CellDescription`);
    None: the collision cell shipped with the package (the paper's lab)."""


def paper_cell(
    follower: str = "kr16_2",
    leader: str = "kr16_2",
    leader_base_m: tuple[float, float, float] = DEFAULT_LEADER_BASE_M,
) -> Cell:
    """Follower on the floor at the world origin, leader on the gantry (both KR 16-2 by default)."""
    return Cell(load_robot(follower), load_robot(leader, T_world_base=gantry_pose(leader_base_m)))
