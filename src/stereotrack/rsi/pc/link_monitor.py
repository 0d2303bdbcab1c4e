"""Watching the robot's datagram stream: IPOC steps, lost packets, gaps, the Delay counter.

IPOC is the robot's millisecond timestamp; its step per packet is not assumed (real KR C4s step
by 4, simulators by 1): the monitor takes the smallest positive step seen as the nominal one.
From it, per datagram:

* lost = round(dIPOC / step) - 1 robot packets that never arrived (dIPOC > step);
* an IPOC jump when dIPOC <= 0 (repeated or reordered) or is off the step grid or huge
  (a restarted RSI context);
* a gap when the arrival interval exceeds 2.5 periods (logged: the target is held meanwhile);
* delay_rise: how much the robot's late-packet counter ``Delay`` rose (answers it did not use);
* the robot's own cycle (:mod:`stereotrack.rsi.pc.robot_period`), from the arrival intervals
  and the IPOC step: the per-cycle step bounds are made for it.
"""

from __future__ import annotations

import logging
from typing import NamedTuple

from stereotrack.rsi.pc.robot_period import RobotPeriod

__all__ = ["PERIOD_SAMPLES", "LinkEvent", "LinkMonitor"]

log = logging.getLogger(__name__)

PERIOD_SAMPLES = 50
"""The IPOC step is learnt (the smallest positive one) over this many packets."""
_HUGE_STEPS = 1000


class LinkEvent(NamedTuple):
    lost: int
    """Robot packets missing before this one."""
    ipoc_jump: bool
    delay_rise: int
    gap: bool


class LinkMonitor:
    """Args: period_s: the configured RSI cycle."""

    def __init__(self, period_s: float) -> None:
        self.period_s = float(period_s)
        self.packets = 0
        self.lost = 0
        self.ipoc_jumps = 0
        self.gaps = 0
        self.delay_last: int | None = None
        self.delay_max = 0
        self.delay_resets = 0
        self.ipoc_step: int | None = None
        self.period = RobotPeriod(period_s)
        """The robot's measured cycle."""
        self._ipoc: int | None = None
        self._t: float | None = None

    @property
    def last_ipoc(self) -> int | None:
        """The IPOC of the last datagram (None: none yet)."""
        return self._ipoc

    def steps_to(self, ipoc: int) -> int | None:
        """Robot cycles from the last datagram to one with this IPOC, by the step learnt so far
        (1: the next; None where the step is not known, IPOC did not go forward or jumped off
        the grid or by more than ``_HUGE_STEPS``)."""
        step = self.ipoc_step
        if self._ipoc is None or step is None:
            return None
        ratio = (ipoc - self._ipoc) / step
        if ratio < 1.0 or ratio > _HUGE_STEPS or abs(ratio - round(ratio)) > 0.25:
            return None
        return round(ratio)

    def lost_before(self, ipoc: int) -> int:
        """Robot packets missing before a datagram with this IPOC, by the step learnt so far
        (0 where the step is not known, IPOC did not go forward or jumped off the grid)."""
        steps = self.steps_to(ipoc)
        return 0 if steps is None else steps - 1

    def update(self, ipoc: int, delay: int | None, t_s: float) -> LinkEvent:
        self.packets += 1
        lost = 0
        jump = False
        gap = False
        if self._ipoc is not None:
            d = ipoc - self._ipoc
            if d > 0 and (self.ipoc_step is None
                          or (d < self.ipoc_step and self.packets <= PERIOD_SAMPLES)):
                self.ipoc_step = d
            step = self.ipoc_step
            if d <= 0 or step is None:
                jump = True
            elif d != step:
                ratio = d / step
                if ratio > _HUGE_STEPS or abs(ratio - round(ratio)) > 0.25:
                    jump = True
                else:
                    lost = round(ratio) - 1
            if jump:
                self.ipoc_jumps += 1
                log.warning("IPOC jump: %d after %d", ipoc, self._ipoc)
            self.lost += lost
        if self._t is not None:
            interval = t_s - self._t
            if interval > 2.5 * self.period_s:
                gap = True
                self.gaps += 1
                log.warning("no robot datagram for %.1f ms", interval * 1e3)
            self.period.update(interval, lost, jump, self.ipoc_step)
        self._ipoc = ipoc
        self._t = t_s
        rise = 0
        if delay is not None:
            if self.delay_last is not None:
                if delay > self.delay_last:
                    rise = delay - self.delay_last
                elif delay < self.delay_last:
                    self.delay_resets += 1
            self.delay_last = delay
            self.delay_max = max(self.delay_max, delay)
        return LinkEvent(lost, jump, rise, gap)
