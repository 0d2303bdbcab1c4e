"""An independent witness of machine stalls during a timing run.

A late RSI answer is the server's fault only if the server could have run. To tell, the cell
runs one small process per CPU, pinned to it, that does nothing but sleep to ticks
``period_s`` apart and note how late it woke: it has no work, no sockets and allocates nothing,
so when it wakes more than ``threshold_s`` late, the machine did not run it (on a virtual
machine: the host did not run that virtual CPU, counted as steal time in /proc/stat; on real
hardware: firmware interrupts or a higher-priority task). Its stalls are lined up with the
robots' late cycles (:func:`late_in_stalls`).

The witness shares the scheduling settings of the processes it watches (real-time priority and
the CPU latency request), so it sees what they would have seen.
"""

from __future__ import annotations

import gc
import os
import time
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from typing import Any

__all__ = ["Stall", "StallReport", "late_in_stalls", "watch_stalls"]

MAX_STALLS = 10_000


@dataclass(frozen=True)
class Stall:
    t_s: float
    """When the witness should have woken, from the start of the watch [s]."""
    late_ms: float
    """How late it woke [ms]."""
    cpu: int
    """The CPU it is pinned to (-1: not pinned)."""


@dataclass(frozen=True)
class StallReport:
    period_s: float
    threshold_s: float
    duration_s: float
    stalls: tuple[Stall, ...]
    clock_start_s: float = 0.0
    """``time.perf_counter()`` (CLOCK_MONOTONIC: one clock for all processes) at t_s = 0."""

    @property
    def longest_ms(self) -> float:
        return max((s.late_ms for s in self.stalls), default=0.0)

    def to_dict(self) -> dict[str, Any]:
        return {"period_s": self.period_s, "threshold_s": self.threshold_s,
                "duration_s": self.duration_s, "clock_start_s": self.clock_start_s,
                "count": len(self.stalls),
                "longest_ms": round(self.longest_ms, 3),
                "stalls": [[round(s.t_s, 4), round(s.late_ms, 3), s.cpu] for s in self.stalls]}


def watch_stalls(duration_s: float, *, period_s: float = 0.001, threshold_s: float = 0.001,
                 cpu: int | None = None, t0: float | None = None,
                 should_stop: Callable[[], bool] | None = None) -> StallReport:
    """Sleep to ticks ``t0 + k period_s`` (default t0: now, perf_counter) for ``duration_s`` or
    until ``should_stop()`` (checked every tick) and return every wake-up later than
    ``threshold_s``. ``cpu``: pin to this CPU first."""
    if cpu is not None and hasattr(os, "sched_setaffinity"):
        os.sched_setaffinity(0, {cpu})
    gc.collect()
    gc.freeze()
    clock = time.perf_counter
    start = clock() if t0 is None else t0
    stalls: list[Stall] = []
    k = 1
    end = start + duration_s
    label = -1 if cpu is None else cpu
    while True:
        tick = start + k * period_s
        if tick > end or (should_stop is not None and should_stop()):
            break
        now = clock()
        if tick > now:
            time.sleep(tick - now)
            now = clock()
        late = now - tick
        if late > threshold_s:
            if len(stalls) < MAX_STALLS:
                stalls.append(Stall(tick - start, late * 1e3, label))
            k = int((now - start) / period_s) + 1  # the ticks slept through are one stall
        else:
            k += 1
    gc.unfreeze()
    return StallReport(period_s, threshold_s, min(duration_s, clock() - start), tuple(stalls),
                       start)


def late_in_stalls(late_clock_s: Iterable[float], reports: Iterable[StallReport], *,
                   margin_s: float) -> int:
    """How many late cycles (``time.perf_counter()`` times) fall within a stall: from
    ``margin_s`` before the stall's tick to ``margin_s`` after the witness woke."""
    windows = [(r.clock_start_s + s.t_s - margin_s,
                r.clock_start_s + s.t_s + s.late_ms / 1e3 + margin_s)
               for r in reports for s in r.stalls]
    return sum(1 for t in late_clock_s if any(a <= t <= b for a, b in windows))
