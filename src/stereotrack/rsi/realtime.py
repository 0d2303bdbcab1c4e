"""Optional real-time scheduling (SCHED_FIFO) for the server and the emulated robots.

An RSI answer must arrive within the cycle; on a machine shared with other work, an ordinary
process can be kept off the CPU for milliseconds. ``realtime_priority(n)`` runs the block with
the first-in-first-out real-time policy at priority n (1..99; needs root or CAP_SYS_NICE), so the
process preempts ordinary ones as soon as its datagram arrives. The processes here sleep in
select/recv between datagrams, and Linux caps real-time tasks at 95% of a CPU by default, so
this cannot lock up the machine. Where the policy is not available it logs a warning and runs
as before.
"""

from __future__ import annotations

import logging
import os
from collections.abc import Iterator
from contextlib import contextmanager

from stereotrack.errors import InvalidInputError

__all__ = ["realtime_priority"]

log = logging.getLogger(__name__)


@contextmanager
def realtime_priority(priority: int | None) -> Iterator[bool]:
    """SCHED_FIFO at ``priority`` inside the block (None: unchanged). Yields whether it is on."""
    if priority is None:
        yield False
        return
    if not (isinstance(priority, int) and 1 <= priority <= 99):
        raise InvalidInputError("rt priority", "an integer 1..99", repr(priority))
    if not hasattr(os, "sched_setscheduler"):
        log.warning("real-time scheduling is not available on this platform")
        yield False
        return
    previous_policy = os.sched_getscheduler(0)
    previous_param = os.sched_getparam(0)
    try:
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(priority))
    except OSError as exc:
        log.warning("could not switch to SCHED_FIFO %d: %s", priority, exc)
        yield False
        return
    try:
        yield True
    finally:
        os.sched_setscheduler(0, previous_policy, previous_param)
