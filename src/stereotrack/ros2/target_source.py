"""The follower's target from ROS 2 (``--target ros2``): a target source
(:mod:`stereotrack.rsi.pc.targets`) on the ROS 2 bridge's target ring.

The bridge's process subscribes ``/stereotrack/target_in``, filters each sample
(:mod:`stereotrack.ros2.target_filter`: floods, NaN, unknown frames and reordered samples
dropped and counted there) and pushes what it takes into a shared ring as
``[t_arrival_s, x_m, y_m, z_m]``: the arrival on the monotonic clock the server uses
(``time.perf_counter``, one clock for every process of the machine) and the point in the
follower's base frame. :meth:`Ros2Target.poll` takes the newest row (two header reads when
nothing came: the server polls it between datagrams); the age of the data is
``t_s - t_arrival_s`` of the newest sample, so a publisher that goes quiet makes the target
stale and the watchdog holds the follower (:mod:`stereotrack.rsi.pc.watchdog`). Its velocity is
not known (no feedforward).

``inner``: another source polled alongside (a monitored leader keeps its answers and its
recording while the follower follows the ROS target: ``rsi demo --target ros2``); its sockets
are this source's.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

from stereotrack.recording.ring import SharedRing
from stereotrack.rsi.pc.targets import TargetState

__all__ = ["TARGET_ROW", "Ros2Target"]

TARGET_ROW = 4
"""The target ring's row: t_arrival_s, then the point in the follower's base frame (m)."""


class Ros2Target:
    """Args: ring: the bridge's target ring (this side the consumer); counts: the bridge's
    filter counters (for :meth:`summary`; None: none); inner: a source polled alongside."""

    def __init__(self, ring: SharedRing, counts: Callable[[], dict[str, Any]] | None = None,
                 inner: Any = None) -> None:
        self.ring = ring
        self.inner = inner
        self._counts = counts
        self._state: TargetState | None = None
        self._t_fresh = math.nan
        self.samples_taken = 0
        """Rows taken from the ring (a poll takes only the newest of those waiting)."""

    def poll(self, t_s: float) -> None:
        if self.inner is not None:
            self.inner.poll(t_s)
        row = self.ring.take_latest()
        if row is None:
            return
        self.samples_taken += 1
        self._state = TargetState(row[1:4], None)
        self._t_fresh = float(row[0])

    def position_at(self, t_s: float) -> TargetState | None:
        return self._state

    def age_s(self, t_s: float) -> float:
        if self._state is None:
            return math.inf
        return max(0.0, t_s - self._t_fresh)

    def filenos(self) -> tuple[int, ...]:
        return () if self.inner is None else tuple(self.inner.filenos())

    def summary(self) -> dict[str, Any]:
        out: dict[str, Any] = {"ros2_target": {"rows_taken": self.samples_taken,
                                               **(self._counts() if self._counts else {})}}
        if self.inner is not None:
            out.update(self.inner.summary())
        return out

    def close(self) -> None:
        if self.inner is not None:
            self.inner.close()
