"""The follower's target during the live calibration: the marker's centre through the believed
leader at the leader's measured joints, shifted by the planned pose's aim offset.

    p     = T_fb_lb FK(AIPos_leader) c_tool0 + o(t)       (c_tool0 the marker's centre in tool0)
    p_dot = the leader's commanded motion at c_tool0       (the feedforward, as in cell run)

The marker point and its feedforward are :class:`~stereotrack.rsi.pc.driven_leader.
DrivenLeaderTarget`'s (the leader's session, the believed leader robot); o(t) is the
:class:`~stereotrack.calibration.pose_drive.PoseDrive`'s offset, so that the marker appears
where the plan put it in the picture. Its age is the leader's last datagram's: the follower's
watchdog holds it when the leader falls silent.
"""

from __future__ import annotations

from typing import Any

from stereotrack.rsi.pc.driven_leader import DrivenLeaderTarget
from stereotrack.rsi.pc.targets import TargetState

__all__ = ["MarkerAimTarget"]


class MarkerAimTarget:
    """Args: marker: the marker point's DrivenLeaderTarget; drive: the leader's PoseDrive."""

    def __init__(self, marker: DrivenLeaderTarget, drive: Any) -> None:
        self.marker = marker
        self.drive = drive

    def poll(self, t_s: float) -> None:
        return None

    def position_at(self, t_s: float) -> TargetState | None:
        state = self.marker.position_at(t_s)
        if state is None:
            return None
        return TargetState(state.p_m + self.drive.aim_offset_m(), state.p_dot_m_s)

    @property
    def samples(self) -> tuple[Any, ...]:
        return self.marker.samples

    def age_s(self, t_s: float) -> float:
        return self.marker.age_s(t_s)

    def filenos(self) -> tuple[int, ...]:
        return ()

    def summary(self) -> dict[str, Any]:
        return {"driven": True, "calibration": True}

    def close(self) -> None:
        return None
