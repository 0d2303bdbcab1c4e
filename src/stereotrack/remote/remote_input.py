"""The operator's set-points from the remote station, as an operator input of the cell
(:class:`stereotrack.cell.operator_input.OperatorInput`) for the dead-man to judge.

Each set-point that arrives (Zenoh's callback thread, :meth:`RemoteOperatorInput.receive`):

* decoded and validated (:mod:`stereotrack.remote.codec`): a malformed or foreign one is
  dropped and counted;
* its transit a = receive - send added to the clock estimate (:mod:`stereotrack.remote.clock`;
  the station's own transit minimum B comes along in the set-point);
* dropped as ``out_of_sequence`` when its sequence number is not above the newest accepted
  (late, reordered, duplicated: a gap never replays old set-points), unless nothing was
  accepted for ``restart_after_s`` (1 s): then it starts a new stream (a restarted station
  counts from 1 again), still judged by the deadline below on the same clock estimate (an old
  message is no new stream's start: it is stale; a new station whose clock is behind the old
  one's is refused as stale until the estimate's window has passed, 10 s);
* dropped as ``stale`` when it comes later than its deadline, its send time plus the apparent
  offset A plus the dead-man timeout (a frozen link's flood when it thaws);
* otherwise it is the newest set-point.

Each control cycle (:meth:`sample`) hands the newest set-point over once (None while nothing
newer came), numbered by this input's own count (the dead-man's sequence never goes back, also
across a station's restart), and sets the dead-man's clock offset to A (on the drive's clock):
the dead-man
stops the leader when the newest set-point is older than the timeout over the fastest delivery,
whatever the two clocks' offset (:mod:`stereotrack.cell.dead_man`).
"""

from __future__ import annotations

import logging
import threading
import time
from collections import deque
from typing import Any

import numpy as np

from stereotrack.cell.operator_input import OperatorSample
from stereotrack.remote.clock import ClockOffsetEstimator
from stereotrack.remote.codec import DROP_KINDS, MessageDroppedError, SetPoint, decode

__all__ = ["RemoteOperatorInput"]

log = logging.getLogger(__name__)


class RemoteOperatorInput:
    """Args:
        cell_name: the cell's name (a set-point of another cell is foreign).
        timeout_s: the dead-man timeout (also the deadline past the fastest delivery).
        clock: the receive clock (the server's: ``time.perf_counter``).
        control_clock: the control loop's clock (default: the receive clock).
    """

    def __init__(self, cell_name: str, timeout_s: float, clock: Any = time.perf_counter, *,
                 restart_after_s: float = 1.0, control_clock: Any = None) -> None:
        self.control_clock = control_clock
        self._newest_due_s = 0.0
        self.cell_name = cell_name
        self.timeout_s = float(timeout_s)
        self.restart_after_s = float(restart_after_s)
        self.restarts = 0
        self._handed_count = 0
        self.clock = clock
        self.estimator = ClockOffsetEstimator()
        self.dropped = dict.fromkeys(DROP_KINDS, 0)
        self.received = 0
        self.accepted = 0
        self.drive: Any = None
        """The leader drive (its ``t0_s`` and ``dead_man``), set by :meth:`attach`."""
        self.handed_seq = 0
        """The newest set-point handed to the dead-man."""
        self.t_last_arrival_s: float | None = None
        self._lock = threading.Lock()
        self._newest: SetPoint | None = None
        self._arrivals: deque[tuple[float, int]] = deque(maxlen=200)  # (receive time, seq)

    def attach(self, drive: Any) -> None:
        self.drive = drive

    # -- Zenoh's thread ----------------------------------------------------------------------
    def receive(self, payload: bytes, t_receive_s: float | None = None) -> str | None:
        """Take one payload; returns the drop kind or None when accepted."""
        t = self.clock() if t_receive_s is None else float(t_receive_s)
        r = t if (t_receive_s is not None or self.control_clock is None) else float(
            self.control_clock())
        with self._lock:
            self.received += 1
            try:
                sp = decode("setpoint", payload, self.cell_name)
            except MessageDroppedError as exc:
                return self._drop(exc.kind, exc.detail)
            if not isinstance(sp, SetPoint):
                return self._drop("foreign", f"a {type(sp).__name__}, not a set-point")
            newest = self._newest
            if (newest is not None and sp.seq <= newest.seq and self.t_last_arrival_s is not None
                    and t - self.t_last_arrival_s > self.restart_after_s):
                log.warning("set-points: a new stream from seq %d (after %d, %.1f s silent)",
                            sp.seq, newest.seq, t - self.t_last_arrival_s)
                self.restarts += 1
                self._newest = newest = None
                self.handed_seq = 0
            self.estimator.add(sp.t_send_s, t)
            self.estimator.set_reverse(sp.link.status_transit_min_s)
            if newest is not None and sp.seq <= newest.seq:
                return self._drop("out_of_sequence", f"seq {sp.seq} after {newest.seq}")
            age = self.estimator.age_s(sp.t_send_s, t)
            if age > self.timeout_s:
                return self._drop("stale", f"seq {sp.seq} {age * 1e3:.0f} ms late")
            self._newest = sp
            self._newest_due_s = r - max(0.0, age)
            self.accepted += 1
            self.t_last_arrival_s = t
            self._arrivals.append((t, sp.seq))
            return None

    def _drop(self, kind: str, detail: str) -> str:
        self.dropped[kind] += 1
        log.debug("set-point dropped (%s): %s", kind, detail)
        return kind

    # -- the control loop --------------------------------------------------------------------
    def sample(self, t_s: float) -> OperatorSample | None:
        """The newest set-point once (None: nothing newer); ``t_s`` on the drive's clock."""
        with self._lock:
            sp, due = self._newest, self._newest_due_s
        if self.drive is not None:
            self.drive.dead_man.clock_offset_s = -self.drive.t0_s
        if sp is None or sp.seq <= self.handed_seq:
            return None
        self.handed_seq = sp.seq
        self._handed_count += 1
        return OperatorSample(np.array(sp.v_world_m_s, dtype=float), bool(sp.enabled),
                              float(due), self._handed_count)

    def newest_age_ms(self, t_now_s: float) -> float | None:
        """The newest set-point's age over the fastest delivery, ms (None before any)."""
        with self._lock:
            sp = self._newest
            if sp is None:
                return None
            return 1e3 * self.estimator.age_s(sp.t_send_s, t_now_s)

    def station_view(self) -> tuple[Any, float | None]:
        """The newest set-point's :class:`~stereotrack.remote.codec.StationView` and when it
        arrived (None, None before any)."""
        with self._lock:
            sp = self._newest
            return (None, None) if sp is None else (sp.link, self.t_last_arrival_s)

    def loss_fraction(self, window: int = 200) -> float:
        """Share of sequence numbers missing among the last accepted set-points."""
        with self._lock:
            arr = list(self._arrivals)[-window:]
        if len(arr) < 2:
            return 0.0
        span = arr[-1][1] - arr[0][1] + 1
        return max(0.0, 1.0 - len(arr) / span)

    def close(self) -> None:
        return None
