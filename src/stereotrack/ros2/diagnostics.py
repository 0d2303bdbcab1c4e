"""``/diagnostics``: each robot's link and safety state, and the external target's counters, as
a ``diagnostic_msgs/DiagnosticArray`` once per interval.

One ``DiagnosticStatus`` per robot (name ``stereotrack/<role>``), from the rows of the interval:

* level ERROR: no cycle in the interval (the robot is silent: its RSI is off or the link is
  down); WARN: a late reply (over ``late_reply_s``), a clamp, or (the follower) the target
  watchdog not ``fresh``; else OK;
* values: ``cycles`` (in the interval), ``late_replies``, ``lost_total``, ``robot_delay``,
  ``clamps`` (the safety layer's, by name), ``ring_dropped`` (rows the bridge's ring dropped:
  published nowhere); the follower's also ``watchdog`` and ``pointing_error_deg``.

And ``stereotrack/target_in`` (when subscribed): received, taken, dropped by reason
(:mod:`stereotrack.ros2.target_filter`); WARN once something was dropped.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

from stereotrack.recording.cycle_record import WATCHDOG_STATES, CycleLayout, clamp_names
from stereotrack.ros2.messages import (
    LEVEL_ERROR,
    LEVEL_OK,
    LEVEL_WARN,
    DiagnosticArray,
    DiagnosticStatus,
    Header,
    KeyValue,
    stamp_of,
)

__all__ = ["RobotDiagnostics", "diagnostic_array", "target_in_status"]


class RobotDiagnostics:
    """One robot's status over an interval: :meth:`add` each row, :meth:`status` at its end."""

    def __init__(self, role: str, layout: CycleLayout, *, target: bool,
                 late_reply_s: float = 0.002) -> None:
        self.role = role
        self.target = target
        """The robot follows a target (the follower): its watchdog counts."""
        self.layout = layout
        self.late_ns = late_reply_s * 1e9
        self._last: Sequence[float] | None = None
        self._cycles = 0
        self._late = 0
        self._clamps = 0

    def add(self, row: Sequence[float]) -> None:
        L = self.layout
        self._cycles += 1
        if row[L.ANSWERED] == 1.0 and row[L.REPLY_NS] > self.late_ns:
            self._late += 1
        c = row[L.CLAMPS]
        if math.isfinite(c):
            self._clamps |= int(c)
        self._last = row

    def status(self, ring_dropped: int) -> DiagnosticStatus:
        """The interval's status; starts the next interval."""
        L, row = self.layout, self._last
        values = {"cycles": self._cycles, "late_replies": self._late,
                  "clamps": ",".join(clamp_names(self._clamps)) or "none",
                  "ring_dropped": ring_dropped}
        watchdog = "-"
        if row is not None and self.target:
            wd = row[L.WATCHDOG]
            watchdog = WATCHDOG_STATES[int(wd)].value if math.isfinite(wd) else "-"
            err = row[L.ERROR]
            values.update({"watchdog": watchdog, "pointing_error_deg": f"{math.degrees(err):.3f}"
                           if math.isfinite(err) else "-"})
        if row is not None:
            lost, delay = row[L.LOST], row[L.DELAY]
            values.update({"lost_total": int(lost) if math.isfinite(lost) else 0,
                           "robot_delay": int(delay) if math.isfinite(delay) else "-"})
        if self._cycles == 0:
            level, message = LEVEL_ERROR, "no cycle in the interval: the robot is silent"
        elif self._late or self._clamps or watchdog not in ("fresh", "-"):
            level = LEVEL_WARN
            message = ", ".join(m for m, on in (
                (f"{self._late} late replies", self._late),
                (f"clamped ({values['clamps']})", self._clamps),
                (f"target {watchdog}", watchdog not in ("fresh", "-"))) if on)
        else:
            level, message = LEVEL_OK, "running"
        self._cycles = self._late = self._clamps = 0
        return DiagnosticStatus(level, f"stereotrack/{self.role}", message, self.role,
                                [KeyValue(k, str(v)) for k, v in values.items()])


def target_in_status(counts: dict[str, Any]) -> DiagnosticStatus:
    dropped = counts.get("dropped", {})
    n = sum(dropped.values())
    values = [KeyValue("received", str(counts.get("received", 0))),
              KeyValue("taken", str(counts.get("taken", 0))),
              *(KeyValue(f"dropped_{k}", str(v)) for k, v in dropped.items())]
    return DiagnosticStatus(LEVEL_WARN if n else LEVEL_OK, "stereotrack/target_in",
                            f"{n} samples dropped" if n else "ok", "ros2", values)


def diagnostic_array(t_ns: int, statuses: Sequence[DiagnosticStatus]) -> DiagnosticArray:
    return DiagnosticArray(Header(stamp_of(t_ns), ""), list(statuses))
