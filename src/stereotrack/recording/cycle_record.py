"""One robot's cycle as a fixed-size record (the ring's row) and as the recording's messages.

Row of ``width = 2 n + 20`` float64 values for an n-joint robot (NaN: no value):

    t_s, ipoc, q_measured_rad[n], q_command_rad[n], clamps (Clamp bits), watchdog (index in
    WatchdogState), pointing_error_rad, p_estimated_world_m[3], p_dot_estimated_world_m_s[3],
    p_measured_world_m[3], reply_ns, handler_ns, robot_delay, lost_total, answered (0/1),
    image_pointing_error_rad

``pointing_error_rad`` is the kinematic one (the controller's, or the simulator's against the
true target); ``image_pointing_error_rad`` the one the follower's picture shows, theta_image =
atan2(|p_camera x e3|, p_camera . e3) of the tracked point p_camera measured in the camera
frame (:mod:`stereotrack.vision.world_measurement`), with an image target (``--target
vision|fused``) only: over RSI on the row of the cycle whose target first took that image, in
the simulator on the row of its capture; NaN on the other rows and where the picture was
refused.

``t_s`` is the run clock (the server's ``perf_counter``; the simulator's time); a message's MCAP
log time is ``clock_offset_ns + t_s * 1e9`` (the wall clock). Messages (docs/recording.md):
``/R/cycle`` from every row, ``/R/rsi`` from the rows of an RSI run, ``/target`` from the
follower's rows that carry one.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

from stereotrack.rsi.pc.safety import Clamp
from stereotrack.rsi.pc.watchdog import WatchdogState

__all__ = ["WATCHDOG_STATES", "CycleLayout", "clamp_names", "finite_or_none"]

WATCHDOG_STATES: tuple[WatchdogState, ...] = tuple(WatchdogState)
_CLAMPS = tuple(f for f in Clamp if f)


def finite_or_none(x: float) -> float | None:
    """JSON has no NaN: a missing value is null."""
    return float(x) if math.isfinite(x) else None


def _vector(v: Sequence[float]) -> list[float | None] | None:
    out = [x if math.isfinite(x) else None for x in v]
    return None if all(x is None for x in out) else out


def clamp_names(bits: int) -> list[str]:
    """The safety layer's clamp flags by name (lower case)."""
    return [str(f.name).lower() for f in _CLAMPS if bits & int(f)]


class CycleLayout:
    """Column positions of an n-joint robot's cycle row (module docstring)."""

    def __init__(self, n_joints: int) -> None:
        n = int(n_joints)
        self.n_joints = n
        self.T_S, self.IPOC = 0, 1
        self.Q_MEASURED = slice(2, 2 + n)
        self.Q_COMMAND = slice(2 + n, 2 + 2 * n)
        c = 2 + 2 * n
        self.CLAMPS, self.WATCHDOG, self.ERROR = c, c + 1, c + 2
        self.P_ESTIMATED = slice(c + 3, c + 6)
        self.P_DOT = slice(c + 6, c + 9)
        self.P_MEASURED = slice(c + 9, c + 12)
        self.REPLY_NS, self.HANDLER_NS, self.DELAY, self.LOST, self.ANSWERED = range(
            c + 12, c + 17)
        self.IMAGE_ERROR = c + 17
        self.width = c + 18

    def empty_row(self) -> list[float]:
        return [math.nan] * self.width

    # -- the messages of one row (the writer's side) ----------------------------------------
    # ``row``: Python floats (a batch's ``rows.tolist()``: the writer's way, several times
    # faster than numpy scalars) or a numpy row
    def cycle_message(self, row: Sequence[float]) -> dict[str, Any]:
        wd = row[self.WATCHDOG]
        clamps = row[self.CLAMPS]
        return {
            "t_s": float(row[self.T_S]), "ipoc": int(row[self.IPOC]),
            "q_measured_rad": _vector(row[self.Q_MEASURED]),
            "q_command_rad": _vector(row[self.Q_COMMAND]),
            "clamps": clamp_names(int(clamps)) if math.isfinite(clamps) else [],
            "watchdog": WATCHDOG_STATES[int(wd)].value if math.isfinite(wd) else None,
            "pointing_error_deg": finite_or_none(math.degrees(row[self.ERROR])),
            "image_pointing_error_deg": finite_or_none(math.degrees(row[self.IMAGE_ERROR])),
        }

    def rsi_message(self, row: Sequence[float], late_ns: float) -> dict[str, Any]:
        answered = row[self.ANSWERED] == 1.0
        reply = row[self.REPLY_NS]
        delay = row[self.DELAY]
        lost = row[self.LOST]
        return {
            "t_s": float(row[self.T_S]), "ipoc": int(row[self.IPOC]),
            "reply_latency_us": finite_or_none(reply / 1e3) if answered else None,
            "handler_us": finite_or_none(row[self.HANDLER_NS] / 1e3) if answered else None,
            "robot_delay": int(delay) if math.isfinite(delay) else None,
            "lost_total": int(lost) if math.isfinite(lost) else 0,
            "late": bool(answered and reply > late_ns),
        }

    def target_message(self, row: Sequence[float]) -> dict[str, Any] | None:
        est = _vector(row[self.P_ESTIMATED])
        meas = _vector(row[self.P_MEASURED])
        if est is None and meas is None:
            return None
        return {"t_s": float(row[self.T_S]), "p_measured_world_m": meas,
                "p_estimated_world_m": est,
                "p_dot_estimated_world_m_s": _vector(row[self.P_DOT])}
