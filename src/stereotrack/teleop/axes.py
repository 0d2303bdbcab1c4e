"""From a hand-held device's axes to a Cartesian velocity command.

Each axis a in [-1, 1] passes a dead zone d with rescaling (so the command starts from zero at
the edge of the dead zone and still reaches full scale):

    a' = sign(a) (|a| - d) / (1 - d)   for |a| > d,   0 otherwise,

then the operator-frame vector s = (forward, left, up) (each a' clipped to [-1, 1]) is scaled
to the top speed, limited in norm (a diagonal push is not faster than a straight one) and
turned into the world frame:

    v_world = R_world_operator (v_max s / max(1, |s|)).

The default operator frame is the world frame: forward +x, left +y, up +z.
"""

from __future__ import annotations

import numpy as np

from stereotrack.errors import InvalidInputError

__all__ = ["apply_deadzone", "axes_to_velocity"]


def apply_deadzone(a: np.ndarray, deadzone: float) -> np.ndarray:
    """Dead zone with rescaling (module docstring), elementwise; output in [-1, 1]."""
    if not (0.0 <= deadzone < 1.0):
        raise InvalidInputError("deadzone", "a value in [0, 1)", f"{deadzone}")
    a = np.clip(np.asarray(a, dtype=float), -1.0, 1.0)
    mag = np.maximum(np.abs(a) - deadzone, 0.0) / (1.0 - deadzone)
    return np.sign(a) * mag


def axes_to_velocity(
    forward_left_up: np.ndarray,
    max_speed_m_s: float,
    deadzone: float = 0.0,
    R_world_operator: np.ndarray | None = None,
) -> np.ndarray:
    """The world velocity (3,) for three device axes (forward, left, up) in [-1, 1]."""
    if not (np.isfinite(max_speed_m_s) and max_speed_m_s >= 0):
        raise InvalidInputError("max_speed_m_s", "a finite speed >= 0", f"{max_speed_m_s}")
    s = apply_deadzone(np.asarray(forward_left_up, dtype=float).reshape(3), deadzone)
    norm = float(np.linalg.norm(s))
    v = max_speed_m_s * s / max(1.0, norm)
    return v if R_world_operator is None else np.asarray(R_world_operator, dtype=float) @ v
