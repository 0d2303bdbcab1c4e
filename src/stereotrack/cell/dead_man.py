"""The dead-man on the operator's set-points: what the leader may follow of them, cycle by cycle.

Per control cycle at server time t, with the newest sample s (tool velocity v_s, enabling button,
send time t_s on the sender's clock, sequence number) and the sender's clock offset c (server
time = sender time + c; 0 on site, estimated over a remote link):

* a sample not newer than the last accepted one (sequence number not higher) is dropped and
  counted: a late or duplicated message never replaces a newer one, and a gap never replays
  old set-points (only the newest is ever used);
* stop when there is no sample yet, the button is released, or the newest sample is older than
  ``timeout_s`` (t - (t_s + c) > timeout): :meth:`DeadMan.update` returns None and the leader's
  safety layer brakes it to rest within its acceleration bound; it stays at rest until a fresh,
  enabled sample comes, and then starts again from zero velocity;
* otherwise the set-point, with its speed clipped to ``max_speed_m_s`` and its change per cycle
  to ``max_accel_m_s2`` T (a jump in the set-points is limited, never passed on);
* when the leader was held by something else (its RSI began anew, a stale joint reading: the
  leader drive was not asked for cycles), :meth:`DeadMan.from_rest` starts the set-point's ramp
  again from zero, as after a stop: the leader gains speed again at ``max_accel_m_s2``, never
  at its joints' acceleration bound (the dead-man's braking bound assumes the former).

Every stop is recorded (:class:`StopEvent`: when, why), for the log and the report.
"""

from __future__ import annotations

import logging
import math
from typing import NamedTuple

import numpy as np

from stereotrack.cell.operator_input import OperatorSample
from stereotrack.errors import InvalidInputError

__all__ = ["DeadMan", "StopEvent"]

log = logging.getLogger(__name__)


class StopEvent(NamedTuple):
    t_s: float
    reason: str
    """"no input", "released", "stale" or "input lost"."""


class DeadMan:
    """Args: timeout_s, max_speed_m_s, max_accel_m_s2, period_s (see the module docstring)."""

    def __init__(self, timeout_s: float, max_speed_m_s: float, max_accel_m_s2: float,
                 period_s: float) -> None:
        for name, v in (("timeout_s", timeout_s), ("max_speed_m_s", max_speed_m_s),
                        ("max_accel_m_s2", max_accel_m_s2), ("period_s", period_s)):
            if not (math.isfinite(v) and v > 0):
                raise InvalidInputError(name, "a finite value > 0", f"{v}")
        self.timeout_s = float(timeout_s)
        self.max_speed_m_s = float(max_speed_m_s)
        self.dv_max = float(max_accel_m_s2) * float(period_s)
        self.clock_offset_s = 0.0
        self.stops: list[StopEvent] = []
        self.out_of_sequence = 0
        self.rate_limited_cycles = 0
        self._last: OperatorSample | None = None
        self._v = np.zeros(3)
        self._moving = False

    @property
    def stopped(self) -> bool:
        return not self._moving

    def stop(self, t_s: float, reason: str) -> None:
        """Stop now (also from outside: the input device was lost); recorded when moving."""
        if self._moving:
            self.stops.append(StopEvent(t_s, reason))
            log.warning("operator input: %s at t = %.3f s: the leader stops", reason, t_s)
        self._moving = False
        self._v = np.zeros(3)

    def from_rest(self) -> None:
        """The leader was held by something else (module docstring): the ramp starts from
        zero velocity again; not a stop (nothing recorded, the input still counts)."""
        self._v = np.zeros(3)

    def update(self, sample: OperatorSample | None, t_s: float) -> np.ndarray | None:
        """The set-point to follow at t_s, or None: stop (module docstring)."""
        if sample is not None:
            if self._last is not None and sample.seq <= self._last.seq:
                self.out_of_sequence += 1
            elif np.all(np.isfinite(sample.v_world_m_s)) and math.isfinite(sample.t_s):
                self._last = sample
        last = self._last
        if last is None:
            reason = "no input"
        elif not last.enabled:
            reason = "released"
        elif t_s - (last.t_s + self.clock_offset_s) > self.timeout_s:
            reason = "stale"
        else:
            reason = ""
        if reason:
            self.stop(t_s, reason)
            return None
        v = np.asarray(last.v_world_m_s, dtype=float)
        speed = float(np.linalg.norm(v))
        if speed > self.max_speed_m_s:
            v = v * (self.max_speed_m_s / speed)
        dv = v - self._v
        n = float(np.linalg.norm(dv))
        if n > self.dv_max:
            v = self._v + dv * (self.dv_max / n)
            self.rate_limited_cycles += 1
        if not self._moving:
            log.info("operator input: following again at t = %.3f s", t_s)
        self._moving = True
        self._v = v
        return v.copy()
