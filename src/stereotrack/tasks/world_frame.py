"""Derivatives of the two world-frame unit vectors the world-frame tasks compare.

The view axis e3 (third column of R_world_camera) and the unit line of sight u = (p - x)/|p - x|
(world coordinates) move as

    de3/dq = -S(e3) Jw,      du/dq = (1/|z|) S(u)^2 Jv,      du/dp = -(1/|z|) S(u)^2.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from stereotrack.line_of_sight import LineOfSight, skew

__all__ = ["WorldDirections", "world_directions"]


class WorldDirections(NamedTuple):
    e3: np.ndarray
    de3_dq: np.ndarray
    u: np.ndarray
    du_dq: np.ndarray
    du_dp: np.ndarray


def world_directions(los: LineOfSight) -> WorldDirections:
    e3 = los.R_world_camera[:, 2]
    u = los.u_world
    Su = skew(u)
    S2u_d = (Su @ Su) / los.distance_m
    return WorldDirections(e3, -skew(e3) @ los.J_world[3:], u, S2u_d @ los.J_world[:3], -S2u_d)
