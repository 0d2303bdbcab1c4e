"""The cell without robots: both sessions of the cell file (:func:`stereotrack.cell.assemble.
assemble`) answering two emulated controllers datagram by datagram in this process
(:mod:`stereotrack.cell.dry_run`'s in-process run), either paced by the wall clock (the remote
chain: the operator's set-points arrive in real time) or on simulated time (the local run of
the same motion, as fast as it computes).

Per cycle of period T (both robots share it), at server time t:

    leader:   answer(datagram, t) -> the emulated leader   (the operator through the dead-man)
    follower: answer(datagram, t) -> the emulated follower (pointing at the leader's point)

Paced, cycle k runs at t0 + kT on the wall clock, or at once when it comes late (caught up).
The cell's control runs on the robots' clock t0 + kT (:meth:`SimulatedCell.robot_clock`): the
sessions (their datagrams come every T, also while this loop catches up) and the remote input's
time since a set-point arrived (its lateness at arrival is judged on the wall clock: the
network's), so that the dead-man's timeout and the stop distance are both in the robots' time
even when this process is starved of CPU (on a shared machine the loop may fall behind the
wall clock: ``late_cycles`` and ``max_lag_s``).
The emulated robots' traces give the figures.
"""

from __future__ import annotations

import dataclasses
import logging
import threading
import time
from typing import Any

from stereotrack.cell.assemble import CellSessions, assemble
from stereotrack.cell.cell_file import CellFile
from stereotrack.cell.dry_run import emulator_config
from stereotrack.errors import StereotrackError

__all__ = ["BRAKE_LIMIT_S", "SimulatedCell"]

log = logging.getLogger(__name__)

BRAKE_LIMIT_S = 10.0
"""``run_paced(brake=...)``: pace on at most this long after the stop."""


class SimulatedCell:
    """Args: cell: the cell file; operator: the leader's operator input; estimate: the
    follower's target estimate (:data:`stereotrack.cell.assemble.ESTIMATES`); target: a target
    source instead (:func:`~stereotrack.cell.assemble.assemble`'s)."""

    def __init__(self, cell: CellFile, operator: Any, estimate: str = "commanded",
                 target: Any = None) -> None:
        from stereotrack.rsi.emulation.emulator import build_emulated_robot

        if cell.follower.cycle_ms != cell.leader.cycle_ms:
            raise StereotrackError("the simulated cell: both robots must share the RSI cycle")
        self.cell = cell
        self.operator = operator
        self.estimate = estimate
        self.sessions: CellSessions = assemble(cell, operator, estimate=estimate, local=True,
                                               target_source=target)
        self.follower = build_emulated_robot(emulator_config(cell.follower), cell.follower.model)
        self.leader = build_emulated_robot(dataclasses.replace(
            emulator_config(cell.leader), ipoc_start=7_000_000), cell.leader.model)
        self.period_s = cell.follower.period_s
        self.cycles = 0
        self.late_cycles = 0
        self.max_lag_s = 0.0
        self.robot_time_s: float | None = None
        self._f_at, self._l_at = ("127.0.0.1", 40001), ("127.0.0.1", 40003)

    def step(self, t_s: float) -> bool:
        """One cycle at server time t_s; False once an emulated robot stopped (a stopped one
        sends no more, as RSI off)."""
        self.sessions.follower.source.poll(t_s)  # as the server does between datagrams
        for emu, session, at in ((self.leader, self.sessions.leader, self._l_at),
                                 (self.follower, self.sessions.follower, self._f_at)):
            if emu.stopped:
                continue
            reply = session.answer(emu.datagram(), at, t_s)
            if reply is not None:
                emu.receive(reply)
            session.finish()
            emu.end_cycle()
        self.cycles += 1
        return not (self.follower.stopped or self.leader.stopped)

    def run_simulated(self, duration_s: float) -> None:
        """On simulated time from 0 (the drive's t0 = 0)."""
        self.sessions.drive.t0_s = 0.0
        for k in range(round(duration_s / self.period_s)):
            if not self.step(k * self.period_s):
                break

    def run_paced(self, duration_s: float | None, stop: threading.Event,
                  clock: Any = time.perf_counter, on_cycle: Any = None,
                  rt_priority: int | None = None, brake: Any = None) -> None:
        """On the wall clock until ``duration_s`` or ``stop``; the drive's t0 is now. With
        ``rt_priority`` this thread runs SCHED_FIFO at it (:mod:`stereotrack.rsi.timing.
        realtime`; a warning and ordinary scheduling where not permitted). ``brake`` (an
        event) set at the stop: both sessions brake to rest and send Stop, paced on, until
        the emulated robots end on it (at most :data:`BRAKE_LIMIT_S`)."""
        from stereotrack.rsi.timing.realtime import realtime_priority

        with realtime_priority(rt_priority):
            k = self._run_paced(duration_s, stop, clock, on_cycle)
            if brake is not None and brake.is_set() and stop.is_set():
                self._brake(k, clock)

    def _brake(self, k: int, clock: Any) -> None:
        """From cycle k: both sessions brake to rest and send Stop, cycles paced on until both
        emulated robots ended on it."""
        self.sessions.follower.request_stop()
        self.sessions.leader.request_stop()
        T, t0 = self.period_s, self.sessions.drive.t0_s
        for j in range(k, k + round(BRAKE_LIMIT_S / T)):
            if self.follower.stopped and self.leader.stopped:
                return
            now = clock()
            if now < t0 + j * T:
                time.sleep(t0 + j * T - now)
            self.robot_time_s = t0 + j * T
            self.step(t0 + j * T)
        log.warning("simulated cell: not at rest %.0f s after the stop", BRAKE_LIMIT_S)

    def _run_paced(self, duration_s: float | None, stop: threading.Event, clock: Any,
                   on_cycle: Any) -> int:
        """Cycles from the drive's t0 (now); returns the next cycle's number."""
        T = self.period_s
        t0 = clock()
        self.sessions.drive.t0_s = t0
        k = 0
        while not stop.is_set() and (duration_s is None or k * T < duration_s):
            due = t0 + k * T
            now = clock()
            if now < due:
                time.sleep(due - now)
                now = clock()
            elif now - due > T:
                self.late_cycles += 1
                self.max_lag_s = max(self.max_lag_s, now - due)
            self.robot_time_s = due
            if not self.step(due):
                log.warning("simulated cell: an emulated robot stopped (%s / %s)",
                            self.follower.report().fault, self.leader.report().fault)
                break
            if on_cycle is not None and k % 5 == 0:
                on_cycle()
            k += 1
        return k

    def robot_clock(self) -> float:
        """The robots' clock now: the server time of the cycle being run (module docstring);
        the wall clock before the paced run starts."""
        t = self.robot_time_s
        return time.perf_counter() if t is None else t

    def faults(self) -> tuple[str, ...]:
        s = self.sessions
        return tuple(x for x in (s.follower.fault, s.leader.fault, s.drive.lost) if x)
