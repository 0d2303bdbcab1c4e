"""What one calibration picture contributes: the marker's corners and both robots' poses."""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

__all__ = ["Observation"]


class Observation(NamedTuple):
    name: str
    """The picture's name (its file, or its index)."""
    corners_px: np.ndarray
    """(4, 2) the marker's detected corners (top-left, top-right, bottom-right, bottom-left)."""
    T_fbase_flange: np.ndarray
    """(4, 4) the follower's tool0 in its base frame (forward kinematics at the picture)."""
    T_lbase_tool0: np.ndarray
    """(4, 4) the leader's tool0 in its base frame."""
