"""What every teleoperation input gives: the operator's velocity command for the leader.

Frames: commands are Cartesian velocities of the leader's end effector in the world frame,
m/s. The hand-held devices map their axes through the operator's frame (see
:mod:`stereotrack.teleop.axes`): forward is world +x (from the follower toward the leader),
left is +y, up is +z.
"""

from __future__ import annotations

from typing import Protocol

import numpy as np

__all__ = ["InputDevice"]


class InputDevice(Protocol):
    """A source of velocity commands, polled once per control cycle."""

    def velocity_world_m_s(self, t_s: float) -> np.ndarray:
        """The commanded end-effector velocity (3,) at time t_s (s since the run started)."""
        ...

    def close(self) -> None:
        """Release the device (terminal mode, joystick handle)."""
        ...
