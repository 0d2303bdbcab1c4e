"""The fixed parts of the drawn cell: the leader's gantry and the floor.

The paper's leader hangs from a gantry whose shape is not given; the one drawn here only gives
the picture a sense of where the leader is held. Colours are sRGB in [0, 1].
"""

from __future__ import annotations

import numpy as np

from stereotrack.view.collada import MeshPart
from stereotrack.view.primitives import box, floor_tiles

__all__ = ["FLOOR_HALF_SIZE_M", "floor_parts", "gantry_parts"]

GANTRY_RGB = (0.55, 0.58, 0.62)
FLOOR_HALF_SIZE_M = 6.0
_SECTION_M = 0.3
_ARM_M = 1.2
"""Length of the arm from above the leader's base back (+x) to the cross beam."""
_HALF_WIDTH_M = 1.4
"""Half the distance between the two posts (along y)."""


def gantry_parts(leader_base_world_m: np.ndarray) -> tuple[MeshPart, ...]:
    """The support (world coordinates) of a robot hung at ``leader_base_world_m``.

    A portal behind the leader (away from the follower): two posts and a cross beam at
    x + ``_ARM_M``, and an arm from the cross beam to the plate the robot hangs from, so that
    nothing stands between the follower's camera and the leader.
    """
    x, y, z = (float(c) for c in leader_base_world_m)
    s = _SECTION_M
    zc = z + s / 2
    top = z + s
    arm = box((_ARM_M + s / 2, s, s), (x + (_ARM_M - s / 2) / 2, y, zc), GANTRY_RGB, "gantry")
    cross = box((s, 2 * _HALF_WIDTH_M + s, s), (x + _ARM_M, y, zc), GANTRY_RGB, "gantry")
    posts = [box((s, s, top), (x + _ARM_M, y + side * _HALF_WIDTH_M, top / 2), GANTRY_RGB,
                 "gantry") for side in (-1, 1)]
    return (arm, cross, *posts)


def floor_parts(centre_xy_m: tuple[float, float]) -> tuple[MeshPart, MeshPart]:
    """A 12 m checkerboard of 1 m tiles about ``centre_xy_m``."""
    return floor_tiles(centre_xy_m, FLOOR_HALF_SIZE_M, 1.0, (0.80, 0.80, 0.78),
                       (0.68, 0.68, 0.66))
