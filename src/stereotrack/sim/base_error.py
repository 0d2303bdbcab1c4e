"""The leader's base as the cell file believes it, off from the truth (an uncalibrated cell):
``simulate --leader-base-error MM DEG``.

World frame (the follower's base); the leader's true base origin c. The believed base is the
true one moved MM along world x and turned DEG about the world's vertical through c, so a
point p the leader's joints put at p on the true base is, on the believed one,

    p_b = Rz(DEG) (p - c) + c + MM e_x,

and a velocity v (the commanded motion, expressed in the leader's base) v_b = Rz(DEG) v. The
believed base's origin c + MM e_x is the fused estimator's pivot
(:mod:`stereotrack.estimation.fusion_model`).
"""

from __future__ import annotations

import math

import numpy as np

from stereotrack.errors import InvalidInputError

__all__ = ["BaseError"]


class BaseError:
    """The believed base of a leader whose true base origin is ``c_world_m``."""

    def __init__(self, offset_x_m: float, yaw_deg: float, c_world_m: np.ndarray) -> None:
        if not (math.isfinite(offset_x_m) and abs(offset_x_m) <= 1.0):
            raise InvalidInputError("leader base error (MM)", "within +-1000 mm",
                                    f"{offset_x_m * 1e3:g} mm")
        if not (math.isfinite(yaw_deg) and abs(yaw_deg) <= 45.0):
            raise InvalidInputError("leader base error (DEG)", "within +-45 deg", f"{yaw_deg}")
        c, s = math.cos(math.radians(yaw_deg)), math.sin(math.radians(yaw_deg))
        self.R = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
        self.c_world_m = np.asarray(c_world_m, dtype=float).copy()
        self.offset_world_m = np.array([offset_x_m, 0.0, 0.0])
        self.pivot_world_m = self.c_world_m + self.offset_world_m
        """The believed base's origin."""
        self.is_zero = offset_x_m == 0.0 and yaw_deg == 0.0

    def believed_points(self, p_world_m: np.ndarray) -> np.ndarray:
        """p_b of each row (N, 3) or of one point (3,)."""
        return (p_world_m - self.c_world_m) @ self.R.T + self.pivot_world_m

    def believed_vectors(self, v_world: np.ndarray) -> np.ndarray:
        return v_world @ self.R.T
