"""Emulated robots in worker processes, started once and given one run after another (the field
matrix's cells, the cell check's runs): each worker is a separate process, as the real
controllers are separate machines, with its own clock.

    with emulator_workers(2) as (a, b):
        a.start(config, target, duration_s, phase_s)      # returns at once
        report = a.result(timeout_s)                      # the run's EmulatorReport

A run ends when its robot's RSI stops (the server's Stop, its Timeout, a fault) or its duration
has passed; :meth:`EmulatorWorker.end_run` ends it at once (the robot's report up to there), for
a robot that did not take the server's Stop: a robot whose Timeout is off and whose answers come
late on a loaded PC would otherwise run on for its whole duration.
"""

from __future__ import annotations

import multiprocessing as mp
from collections.abc import Iterator
from contextlib import contextmanager, suppress
from typing import Any

from stereotrack.errors import StereotrackError
from stereotrack.rsi.emulation.emulated_robot import EmulatorConfig, EmulatorReport
from stereotrack.stopping import end_worker, start_worker

__all__ = ["EmulatorWorker", "emulator_workers"]

_START_TIMEOUT_S = 60.0


def _worker_main(conn: Any, end: Any = None) -> None:
    """A worker process: runs emulated robots on request, one at a time; ``end`` (an Event):
    set, it ends the run under way (cleared before each run)."""
    from stereotrack.rsi.emulation.emulator import build_emulated_robot, run_emulator

    should_stop = None if end is None else end.is_set
    conn.send("ready")
    while True:
        try:
            job = conn.recv()
        except (EOFError, OSError):  # the parent is gone
            return
        if job is None:
            return
        config, robot_name, target, duration_s, phase_s, rt_priority, cpu = job
        try:
            report = run_emulator(build_emulated_robot(config, robot_name), target,
                                  duration_s=duration_s, phase_s=phase_s,
                                  rt_priority=rt_priority, cpu=cpu, should_stop=should_stop)
        except StereotrackError as exc:
            report = str(exc)
        conn.send(report)


class EmulatorWorker:
    """One worker process's end of the pipe."""

    def __init__(self, conn: Any, name: str, end: Any = None) -> None:
        self.conn = conn
        self.name = name
        self.running = False
        self._end = end

    def start(self, config: EmulatorConfig, target: tuple[str, int], duration_s: float,
              phase_s: float = 0.0, robot_name: str = "kr16_2", *,
              rt_priority: int | None = None, cpu: int | None = None) -> None:
        """Start a run of ``duration_s`` robot time against ``target`` (returns at once), at
        SCHED_FIFO ``rt_priority`` and on CPU ``cpu`` where given (as ``run_emulator``)."""
        if self._end is not None:
            self._end.clear()
        self.conn.send((config, robot_name, target, duration_s, phase_s, rt_priority, cpu))
        self.running = True

    def reported(self, timeout_s: float) -> bool:
        """The run started last has ended (its report waits for :meth:`result`), waiting up to
        ``timeout_s``."""
        return self.running and self.conn.poll(timeout_s)

    def end_run(self) -> None:
        """End the run under way at once (module docstring); :meth:`result` then has its
        report."""
        if self._end is not None and self.running:
            self._end.set()

    def result(self, timeout_s: float) -> EmulatorReport:
        """The report of the run started last; raises StereotrackError when it failed or did
        not end in time."""
        if not self.running:
            raise StereotrackError(f"{self.name}: no run was started")
        if not self.conn.poll(timeout_s):
            raise StereotrackError(f"{self.name}: the emulated robot did not report within "
                                   f"{timeout_s:.0f} s")
        self.running = False
        try:
            report = self.conn.recv()
        except (EOFError, OSError):
            raise StereotrackError(f"{self.name}: the worker process ended") from None
        if isinstance(report, str):
            raise StereotrackError(f"{self.name}: the emulated robot failed: {report}")
        return report


@contextmanager
def emulator_workers(n: int, name: str = "rsi-emulator") -> Iterator[list[EmulatorWorker]]:
    """``n`` worker processes, ended on exit whatever happens."""
    ctx = mp.get_context("spawn")
    procs, conns, ends = [], [], []
    try:
        for i in range(n):
            parent, child = ctx.Pipe()
            end = ctx.Event()
            proc = ctx.Process(target=_worker_main, args=(child, end), name=f"{name}-{i}",
                               daemon=True)
            start_worker(proc)  # Ctrl-C reaches the parent only (stereotrack.stopping)
            child.close()
            procs.append(proc)
            conns.append(parent)
            ends.append(end)
        for c in conns:
            try:
                ready = c.poll(_START_TIMEOUT_S) and c.recv() == "ready"
            except (EOFError, OSError):
                ready = False
            if not ready:
                raise StereotrackError(f"an emulator worker ({name}) did not start")
        yield [EmulatorWorker(c, f"{name}-{i}", e) for i, (c, e) in enumerate(zip(conns, ends,
                                                                                   strict=True))]
    finally:
        for e in ends:  # a run still under way ends now: the worker then reads its None
            e.set()
        for c in conns:
            with suppress(OSError, ValueError, BrokenPipeError):
                c.send(None)
        for p in procs:
            end_worker(p, 5.0)
