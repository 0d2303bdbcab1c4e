"""The real-time side of a recording: what the loops call to hand a cycle to the recorder.

Each tap packs the values the loop already has straight into its row of the ring's shared
buffer, one ``struct.pack_into`` call between the ring's ``reserve`` and ``commit``
(:mod:`stereotrack.recording.ring`): no row object, no numpy conversion, no encoding, no
file, no lock, no waiting (about 1-2 us a cycle: benchmarks/recording_tap.py). It
runs after the answer went out (:meth:`FollowerSession.finish` calls ``session.recorder``; the
leader's target source calls its ``recorder`` after its answer), so a recording never delays an
answer; a full ring drops the row and counts it.

* :class:`SessionTap`: a :class:`~stereotrack.rsi.pc.session.FollowerSession` (the follower, or a
  driven leader): its last cycle record, the target its controller used, the cycle's reply
  latency (the statistics' last sample, when the cycle was answered), the robot's Delay, the
  packets lost so far, and an image target's newest picture's pointing error (its source's
  ``image_status``, once per image);
* :class:`LeaderTap`: a monitored leader (:class:`~stereotrack.rsi.pc.leader.LeaderRsiTarget`):
  its measured axes and its tool point, the reply latency of its zero-correction answer;
* :class:`RingLogHandler`: log records, as fixed-size byte rows (JSON, cut at the row's size).
"""

from __future__ import annotations

import json
import logging
import math
import struct
from typing import Any

import numpy as np

from stereotrack.recording.alternation import AlternatingGate
from stereotrack.recording.cycle_record import WATCHDOG_STATES, CycleLayout
from stereotrack.recording.ring import SharedRing

__all__ = ["LOG_ROW_BYTES", "LeaderTap", "RingLogHandler", "SessionTap", "decode_log_row",
           "row_packer"]

LOG_ROW_BYTES = 512
_NAN3 = (math.nan, math.nan, math.nan)
_NAN9 = _NAN3 * 3
"""Clamps, watchdog, pointing error, the estimated target and its velocity: none in a
monitored leader's row."""
_WATCHDOG_CODE = {s.value: float(i) for i, s in enumerate(WATCHDOG_STATES)}


class SessionTap:
    """Called with the session after each :meth:`finish` (module docstring)."""

    def __init__(self, ring: SharedRing, layout: CycleLayout, *, target: bool,
                 gate: AlternatingGate | None = None, drives_gate: bool = False) -> None:
        self.ring = ring
        self.layout = layout
        self.target = target
        self.gate = gate
        """Record only while it is open (None: always; :mod:`stereotrack.recording.alternation`)."""
        self.drives_gate = drives_gate
        """This session's answers open and close the gate (the follower's tap)."""
        self._pack = row_packer(layout)
        self._last: Any = None
        self._answered = 0
        self._image_seq = 0

    def __call__(self, session: Any) -> None:
        gate = self.gate
        if gate is not None and not (gate.follow(session.stats.answered) if self.drives_gate
                                     else gate.open):
            return
        last = session.last
        if last is None or last is self._last:
            return
        self._last = last
        ring = self.ring
        offset = ring.reserve()
        if offset < 0:
            return
        stats = session.stats
        if stats.answered != self._answered:
            self._answered = stats.answered
            reply, handler, answered = stats.reply_last_ns, stats.handler_last_ns, 1.0
        else:
            reply = handler = math.nan
            answered = 0.0
        link = session.link
        delay = link.delay_last
        image = math.nan
        status = getattr(session.source, "image_status", None)  # (seq, theta_image [rad])
        if status is not None and status[0] != self._image_seq:
            self._image_seq, image = status
        try:
            p_est = p_dot = p_meas = _NAN3
            if self.target and (used := session.target_used) is not None:
                p_est = used.p_m.tolist()  # numpy (3,): tolist is 8x faster than *array
                if used.p_dot_m_s is not None:
                    p_dot = used.p_dot_m_s.tolist()
                measured = getattr(session.source, "measured", used)
                if measured is not None:
                    p_meas = p_est if measured is used else measured.p_m.tolist()
            self._pack(ring.buffer, offset, last.t_s, last.ipoc, *last.q_measured_rad,
                       *last.q_command_rad, last.clamped,
                       _WATCHDOG_CODE.get(last.watchdog._value_, math.nan),
                       last.angle_error_rad, *p_est, *p_dot, *p_meas, reply, handler,
                       math.nan if delay is None else delay, link.lost, answered, image)
        except (struct.error, TypeError, AttributeError):  # the wrong shape: dropped, counted
            ring.count_drop()
            return
        ring.commit()


class LeaderTap:
    """Called by a monitored leader with its datagram, arrival time and reply latency."""

    def __init__(self, ring: SharedRing, layout: CycleLayout,
                 gate: AlternatingGate | None = None) -> None:
        self.ring = ring
        self.layout = layout
        self.gate = gate
        """Record only while it is open (None: always)."""
        self._pack = row_packer(layout)
        self._nan_q = (math.nan,) * layout.n_joints

    def __call__(self, msg: Any, t_s: float, reply_ns: int | None, p_m: Any) -> None:
        if self.gate is not None and not self.gate.open:
            return
        ring = self.ring
        offset = ring.reserve()
        if offset < 0:
            return
        delay = msg.delay
        try:
            self._pack(ring.buffer, offset, t_s, msg.ipoc, *map(math.radians, msg.aipos_deg),
                       *self._nan_q, *_NAN9, *(_NAN3 if p_m is None else p_m.tolist()),
                       math.nan if reply_ns is None else reply_ns, math.nan,
                       math.nan if delay is None else delay, math.nan,
                       0.0 if reply_ns is None else 1.0, math.nan)
        except (struct.error, TypeError, AttributeError):  # the wrong shape: dropped, counted
            ring.count_drop()
            return
        ring.commit()


def row_packer(layout: CycleLayout) -> Any:
    """``pack_into(buffer, offset, *values)`` of one row: ``width`` native float64 values
    straight into the ring's slot (ints, bools and numpy scalars become their float)."""
    return struct.Struct(f"={layout.width}d").pack_into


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
