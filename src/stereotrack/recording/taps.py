"""The real-time side of a recording: what the loops call to hand a cycle to the recorder.

Each tap fills a row it owns (a list made once) from values the loop already has and pushes it
into its ring (:mod:`stereotrack.recording.ring`): no encoding, no file, no lock, no waiting. It
runs after the answer went out (:meth:`FollowerSession.finish` calls ``session.recorder``; the
leader's target source calls its ``recorder`` after its answer), so a recording never delays an
answer; a full ring drops the row and counts it.

* :class:`SessionTap`: a :class:`~stereotrack.rsi.pc.session.FollowerSession` (the follower, or a
  driven leader): its last cycle record, the target its controller used, the cycle's reply
  latency (the statistics' last sample, when the cycle was answered), the robot's Delay and the
  packets lost so far;
* :class:`LeaderTap`: a monitored leader (:class:`~stereotrack.rsi.pc.leader.LeaderRsiTarget`):
  its measured axes and its tool point, the reply latency of its zero-correction answer;
* :class:`RingLogHandler`: log records, as fixed-size byte rows (JSON, cut at the row's size).
"""

from __future__ import annotations

import json
import logging
import math
from typing import Any

import numpy as np

from stereotrack.recording.cycle_record import WATCHDOG_STATES, CycleLayout
from stereotrack.recording.ring import SharedRing

__all__ = ["LOG_ROW_BYTES", "LeaderTap", "RingLogHandler", "SessionTap", "decode_log_row"]

LOG_ROW_BYTES = 512
_NAN3 = (math.nan, math.nan, math.nan)
_WATCHDOG_CODE = {s: float(i) for i, s in enumerate(WATCHDOG_STATES)}


class SessionTap:
    """Called with the session after each :meth:`finish` (module docstring)."""

    def __init__(self, ring: SharedRing, layout: CycleLayout, *, target: bool) -> None:
        self.ring = ring
        self.layout = layout
        self.target = target
        self._row = layout.empty_row()
        self._last: Any = None
        self._answered = 0

    def __call__(self, session: Any) -> None:
        last = session.last
        if last is None or last is self._last:
            return
        self._last = last
        L, row = self.layout, self._row
        row[L.T_S] = last.t_s
        row[L.IPOC] = float(last.ipoc)
        row[L.Q_MEASURED] = last.q_measured_rad
        row[L.Q_COMMAND] = last.q_command_rad
        row[L.CLAMPS] = float(int(last.clamped))
        row[L.WATCHDOG] = _WATCHDOG_CODE.get(last.watchdog, math.nan)
        row[L.ERROR] = last.angle_error_rad
        if self.target:
            used = session.target_used
            if used is None:
                row[L.P_ESTIMATED] = row[L.P_DOT] = row[L.P_MEASURED] = _NAN3
            else:
                row[L.P_ESTIMATED] = used.p_m
                row[L.P_DOT] = _NAN3 if used.p_dot_m_s is None else used.p_dot_m_s
                measured = getattr(session.source, "measured", used)
                row[L.P_MEASURED] = _NAN3 if measured is None else measured.p_m
        stats = session.stats
        if stats.answered != self._answered:
            self._answered = stats.answered
            row[L.REPLY_NS] = float(stats.reply_ns.last())
            row[L.HANDLER_NS] = float(stats.handler_ns.last())
            row[L.ANSWERED] = 1.0
        else:
            row[L.ANSWERED] = 0.0
        link = session.link
        row[L.DELAY] = math.nan if link.delay_last is None else float(link.delay_last)
        row[L.LOST] = float(link.lost)
        self.ring.push(row)


class LeaderTap:
    """Called by a monitored leader with its datagram, arrival time and reply latency."""

    def __init__(self, ring: SharedRing, layout: CycleLayout) -> None:
        self.ring = ring
        self.layout = layout
        self._row = layout.empty_row()

    def __call__(self, msg: Any, t_s: float, reply_ns: int | None, p_m: Any) -> None:
        L, row = self.layout, self._row
        row[L.T_S] = t_s
        row[L.IPOC] = float(msg.ipoc)
        row[L.Q_MEASURED] = [math.radians(v) for v in msg.aipos_deg]
        row[L.P_MEASURED] = _NAN3 if p_m is None else p_m
        row[L.ANSWERED] = 0.0 if reply_ns is None else 1.0
        row[L.REPLY_NS] = math.nan if reply_ns is None else float(reply_ns)
        row[L.DELAY] = math.nan if msg.delay is None else float(msg.delay)
        self.ring.push(row)


class RingLogHandler(logging.Handler):
    """Log records into a byte ring (the handler's lock serialises the threads that log)."""

    def __init__(self, ring: SharedRing, level: int = logging.INFO) -> None:
        super().__init__(level)
        self.ring = ring
        self._buf = np.zeros(ring.width, dtype=np.uint8)

    def emit(self, record: logging.LogRecord) -> None:
        try:
            text = json.dumps({"t": record.created, "level": record.levelno,
                               "name": record.name, "message": record.getMessage(),
                               "file": record.pathname, "line": record.lineno}).encode()
        except (TypeError, ValueError):
            self.handleError(record)
            return
        n = min(len(text), self.ring.width - 2)
        buf = self._buf
        buf[:2] = (n & 0xFF, n >> 8)
        buf[2:2 + n] = np.frombuffer(text[:n], dtype=np.uint8)
        self.ring.push(buf)


def decode_log_row(row: np.ndarray) -> dict[str, Any] | None:
    """A log row back as its fields (None: cut off beyond repair)."""
    n = int(row[0]) | (int(row[1]) << 8)
    raw = bytes(row[2:2 + n])
    try:
        return json.loads(raw)
    except ValueError:
        text = raw.decode("utf-8", "replace")
        return {"t": None, "level": 0, "name": "", "message": text, "file": "", "line": 0}
