"""Where and when the recorder's writer process runs: out of the real-time loop's way.

* policy: ``SCHED_IDLE`` (Linux): the writer runs only on a CPU that no ordinary or real-time
  task wants at that moment, and any waking task preempts it at once; besides, ``nice``
  (``RecorderOptions.nice``, 10), its priority where ``SCHED_IDLE`` is not available and while
  it catches up;
* CPUs: when the server runs pinned to a CPU (``--cpu N``: ``ServerOptions.cpu``), the writer is
  pinned to all the other CPUs it may use (none left: it stays where it is, with a warning);
* catching up: on a machine kept busy by other work, ``SCHED_IDLE`` can starve the writer
  (measured: with both cores busy, nothing written in 19 s). When a ring is
  ``RecorderOptions.catch_up_rows`` behind (500: 2 s of a 4 ms cycle; at most half the ring)
  the writer returns to ``SCHED_OTHER`` at its nice value until it has drained to an eighth of
  that, then goes back to ``SCHED_IDLE``: a recording lags its run by about 2 s at most, so a
  writer killed or a PC losing power loses no more. A starved writer cannot notice, so the
  ring's producer does it (:func:`raise_writer`, one system call when the ring falls that far
  behind: :meth:`~stereotrack.recording.ring.SharedRing.watch`). The first catch-up is a
  warning, the others are counted (:meth:`WriterPlacement.describe`). At the end of the run
  the recorder raises it for good, to finish the file promptly. A ring never blocks the loop
  either way: a full ring drops and counts (:mod:`stereotrack.recording.ring`).

Where a setting is not available (not Linux, not permitted) it logs a warning and the writer
runs as before; :attr:`WriterPlacement.policy` and :attr:`WriterPlacement.cpus` say what holds.
"""

from __future__ import annotations

import logging
import os

__all__ = ["WriterPlacement", "raise_writer"]

log = logging.getLogger(__name__)


class WriterPlacement:
    """Args: nice: the writer's niceness; idle: use ``SCHED_IDLE``; server_cpu: the CPU the
    server is pinned to (None: not pinned)."""

    def __init__(self, nice: int, idle: bool, server_cpu: int | None) -> None:
        self.nice = nice
        self.idle_wanted = idle
        self.server_cpu = server_cpu
        self.policy = "ordinary"
        """``"idle"`` (SCHED_IDLE), ``"ordinary"`` (SCHED_OTHER at :attr:`nice`)."""
        self.cpus: tuple[int, ...] | None = None
        """The CPUs the writer is pinned to (None: not pinned)."""
        self.catch_ups = 0
        """Times it left SCHED_IDLE to catch up with a filling ring."""
        self._finished = False

    def apply(self) -> None:
        """In the writer process, once its file's header is written: nice, CPUs, then
        SCHED_IDLE."""
        try:
            os.nice(self.nice)
        except OSError as exc:
            log.warning("recorder: could not set nice %d: %s", self.nice, exc)
        self._pin()
        if self.idle_wanted:
            self._set_idle(True)

    def _pin(self) -> None:
        from stereotrack.rsi.timing.realtime import keep_off_cpu

        self.cpus = keep_off_cpu(self.server_cpu, "recorder's writer")

    def _set_idle(self, idle: bool) -> bool:
        if not hasattr(os, "SCHED_IDLE"):
            log.warning("recorder: SCHED_IDLE is not available on this platform: the writer "
                        "runs at nice %d", self.nice)
            self.idle_wanted = False
            return False
        policy = os.SCHED_IDLE if idle else os.SCHED_OTHER
        try:
            os.sched_setscheduler(0, policy, os.sched_param(0))
        except OSError as exc:
            log.warning("recorder: could not switch the writer to %s: %s",
                        "SCHED_IDLE" if idle else "SCHED_OTHER", exc)
            if idle:
                self.idle_wanted = False
            return False
        self.policy = "idle" if idle else "ordinary"
        return True

    def fill(self, behind: float) -> None:
        """How far behind the writer is now (1: a ring at its catch-up threshold,
        :meth:`~stereotrack.recording.writer.RecordingWriter.behind`): out of SCHED_IDLE above
        1 (by the writer itself, or already by the ring's producer: :func:`raise_writer`),
        back to it once drained to an eighth. A raise first seen with the rings below that
        eighth is the recorder's at the run's end, not a catch-up: it is not counted."""
        if not self.idle_wanted or self._finished:
            return
        idle_now = os.sched_getscheduler(0) == os.SCHED_IDLE
        if idle_now and behind > 1.0:
            if self._set_idle(False):
                self._caught_up(behind)
        elif not idle_now:
            if self.policy == "idle":  # raised by a ring's producer, or by the recorder
                self.policy = "ordinary"
                if behind >= 1 / 8:  # a ring that fell behind, not the run's end
                    self._caught_up(behind)
                else:  # the recorder's raise at the run's end, seen before finishing()
                    return
            if behind < 1 / 8:
                self._set_idle(True)

    def _caught_up(self, behind: float) -> None:
        self.catch_ups += 1
        if self.catch_ups == 1:
            log.warning("recorder: the writer fell behind (a busy machine): it leaves "
                        "SCHED_IDLE (nice %d) to catch up, each time it does", self.nice)

    def finishing(self) -> None:
        """The run is over: an ordinary priority (nice) to drain and finish the file."""
        self._finished = True
        if self.idle_wanted and os.sched_getscheduler(0) == os.SCHED_IDLE:
            self._set_idle(False)

    def describe(self) -> str:
        """``"SCHED_IDLE, CPUs 1"``, ``"nice 10"``: what held during the run."""
        what = "SCHED_IDLE" if self.idle_wanted else f"nice {self.nice}"
        if self.catch_ups:
            what += f" (left it {self.catch_ups} time(s) to catch up)"
        if self.cpus is not None:
            what += ", CPUs " + ",".join(str(c) for c in self.cpus)
        return what


def raise_writer(pid: int) -> bool:
    """From the recorder's side (the writer may be starved and cannot do it itself): the writer
    process ``pid`` out of SCHED_IDLE to SCHED_OTHER (its nice stays). Quick, never raises (a
    ring's :meth:`~stereotrack.recording.ring.SharedRing.watch` calls it from the loop); False:
    not done (not SCHED_IDLE, not available, not permitted, gone)."""
    if not hasattr(os, "SCHED_IDLE"):
        return False
    try:
        if os.sched_getscheduler(pid) != os.SCHED_IDLE:
            return False
        os.sched_setscheduler(pid, os.SCHED_OTHER, os.sched_param(0))
    except OSError:
        return False
    return True
