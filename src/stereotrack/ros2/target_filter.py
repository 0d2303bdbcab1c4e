"""What of an external target (``/stereotrack/target_in``) may reach the follower: the rules,
without DDS.

A sample is a point ``p_frame`` (m) in a named frame, its header stamp and its source
timestamp (the publisher's DDS write time, ns). Taken, in this order, else dropped and counted
by reason (:attr:`TargetFilter.dropped`):

* ``flood``: the publisher is sending faster than ``max_rate_hz`` (the last ``window``
  samples' source timestamps span less than ``window / max_rate_hz``): every sample is dropped
  while it floods and until it has been calm (no ``window`` samples faster than that) for
  ``calm_s``: once seen, a flooding publisher is not followed, not even one sample in ten (its
  first ``window - 1`` samples cannot be told from a burst and are judged as any other; counted
  before the other reasons: a flood of NaN is a flood);
* ``non_finite``: a coordinate NaN or infinite;
* ``unknown_frame``: a frame the cell does not know (``frames``: name -> T_base_frame, the
  frame's pose in the follower's base frame; the cell's static frames: ``world``, each robot's
  ``<role>/base_link``); an empty frame too;
* ``reordered``: a header stamp older than the last sample taken (stamps of 0 are not compared:
  a publisher without a clock).

A sample taken is the point in the follower's base frame:

    p_base = R_base_frame p_frame + t_base_frame

Its age for the watchdog is measured from its arrival on this machine's monotonic clock, never
from its stamp (a publisher's clock need not agree with ours).
"""

from __future__ import annotations

import math
from collections import Counter, deque
from typing import Any

import numpy as np

from stereotrack.errors import InvalidInputError

__all__ = ["DROP_REASONS", "TargetFilter"]

DROP_REASONS = ("flood", "non_finite", "unknown_frame", "reordered")


class TargetFilter:
    """Args: frames: frame name -> T_base_frame (4x4); max_rate_hz: the fastest publisher
    followed; window: samples the rate is judged over (50: a burst of a few dozen, as an rclpy
    loop makes when it catches up, is no flood; a 10 kHz flood is seen within 5 ms); calm_s: how
    long a flood's end must last before samples are taken again."""

    def __init__(self, frames: dict[str, Any], *, max_rate_hz: float = 2000.0,
                 window: int = 50, calm_s: float = 0.25) -> None:
        if not (math.isfinite(max_rate_hz) and max_rate_hz > 0):
            raise InvalidInputError("max_rate_hz", "a finite rate > 0 Hz", f"{max_rate_hz}")
        if not (isinstance(window, int) and window >= 2):
            raise InvalidInputError("window", "an integer >= 2", repr(window))
        self._frames = {name: (np.asarray(T, dtype=float)[:3, :3].copy(),
                               np.asarray(T, dtype=float)[:3, 3].copy())
                        for name, T in frames.items()}
        self.max_rate_hz = float(max_rate_hz)
        self.window = window
        self.calm_ns = int(calm_s * 1e9)
        self.received = 0
        self.taken = 0
        self.dropped: Counter[str] = Counter()
        self._times: deque[int] = deque(maxlen=window)
        self._span_ns = int(window / max_rate_hz * 1e9)
        self._flood_until_ns: int | None = None
        self._stamp_ns = 0

    @property
    def frames(self) -> tuple[str, ...]:
        return tuple(self._frames)

    def take(self, frame_id: str, p_frame: tuple[float, float, float], stamp_ns: int,
             source_ns: int) -> np.ndarray | None:
        """The sample in the follower's base frame (3,), or None: dropped (module docstring)."""
        self.received += 1
        if self._flooding(source_ns):
            return self._drop("flood")
        if not all(math.isfinite(v) for v in p_frame):
            return self._drop("non_finite")
        pose = self._frames.get(frame_id)
        if pose is None:
            return self._drop("unknown_frame")
        if stamp_ns and self._stamp_ns and stamp_ns < self._stamp_ns:
            return self._drop("reordered")
        if stamp_ns:
            self._stamp_ns = stamp_ns
        R, t = pose
        self.taken += 1
        return R @ np.asarray(p_frame, dtype=float) + t

    def _flooding(self, source_ns: int) -> bool:
        times = self._times
        times.append(source_ns)
        if len(times) == self.window and times[-1] - times[0] < self._span_ns:
            self._flood_until_ns = source_ns + self.calm_ns
        return self._flood_until_ns is not None and source_ns < self._flood_until_ns

    def _drop(self, reason: str) -> None:
        self.dropped[reason] += 1
        return None

    def counts(self) -> dict[str, Any]:
        """received, taken, and dropped by reason (every reason, 0 included)."""
        return {"received": self.received, "taken": self.taken,
                "dropped": {r: self.dropped[r] for r in DROP_REASONS}}
