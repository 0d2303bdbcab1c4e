"""``stereotrack soak``: the whole cell for a while on a schedule of faults, then its report.

    processes (:mod:`stereotrack.soak.processes`): the cell server (the cell file's robots over
    RSI, the remote operator input, the recording on), both emulated controllers, the station
    over the link emulator;
    faults (:mod:`stereotrack.soak.schedule`, :mod:`stereotrack.soak.injectors`): each when
    due, once the cell follows again after the one before; each judged against the cell's
    documented state within a bounded number of its cycles;
    over the run (:mod:`stereotrack.soak.checks`): no command beyond a limit, every dead-man
    stop within its braking bound, every recording piece readable; resident memory, open files
    and threads of every process at start (once the cell first follows) and end
    (:mod:`stereotrack.soak.resources`).

The run's time counts from when the cell first follows; ``duration_s`` is its length (the
last fault's judgement may run over it).
"""

from __future__ import annotations

import logging
import time
from pathlib import Path
from typing import Any

from stereotrack.errors import StereotrackError
from stereotrack.soak.checks import beyond_limits, dead_man_check
from stereotrack.soak.injectors import inject
from stereotrack.soak.piece_check import read_pieces
from stereotrack.soak.processes import SoakCell
from stereotrack.soak.report import SoakReport
from stereotrack.soak.resources import sample_processes
from stereotrack.soak.schedule import FAULT_KINDS, fault_schedule
from stereotrack.soak.waits import wait_for

__all__ = ["run_soak"]

log = logging.getLogger(__name__)

_START_BOUND_CYCLES = 25_000
"""The cell's first following: Zenoh's session through the link and the station's start."""
_READY_BOUND_CYCLES = 5000
"""Before each fault the cell follows again (the one before may still be settling)."""


def _following(st: Any) -> bool:
    return bool(st.following)


def run_soak(cell: Any, duration_s: float, folder: Path, *, seed: int = 0,
             kinds: tuple[str, ...] = FAULT_KINDS) -> SoakReport:
    """Module docstring."""
    from stereotrack.recording.writer import RecorderOptions

    schedule = fault_schedule(duration_s, seed, kinds)
    soak = SoakCell(cell, folder, seed, RecorderOptions(tf_rate_hz=10.0))
    errors: list[str] = []
    verdicts = []
    res_start: dict[str, Any] = {}
    res_end: dict[str, Any] = {}
    status = None
    try:
        soak.start()
        if not soak.station_up():
            raise StereotrackError("the station got no status from the cell through the link")
        w = wait_for(soak, _following, _START_BOUND_CYCLES, "following at the start")
        if not w.ok:
            raise StereotrackError(f"the cell did not start: {w.why}")
        t_run0 = time.perf_counter()
        res_start = sample_processes(soak.pids(w.status))
        for fault in schedule:
            while time.perf_counter() - t_run0 < fault.due_s:
                soak.supervise()
                time.sleep(0.2)
            soak.supervise()
            ready = wait_for(soak, lambda st: st.following and soak.controllers_up(),
                             _READY_BOUND_CYCLES, "following with both controllers up")
            if not ready.ok:
                log.warning("soak: %s before %s", ready.why, fault.kind)
            verdicts.append(inject(soak, fault, time.perf_counter() - t_run0))
            log.info("soak: %s", verdicts[-1])
        while time.perf_counter() - t_run0 < duration_s:
            soak.supervise()
            time.sleep(0.2)
        soak.supervise()
        wait_for(soak, lambda st: soak.controllers_up(), _READY_BOUND_CYCLES, "")
        status = soak.status()
        res_end = sample_processes(soak.pids(status))
    except StereotrackError as exc:
        errors.append(str(exc))
    finally:
        last = soak.stop()
    status = last or soak.done or status
    if status is None:
        errors.append("no status from the cell")
        from stereotrack.soak.checks import DeadManCheck

        dm = DeadManCheck(0, 0, None, None, None, [])
        pieces: list[tuple[str, bool, str, int]] = []
        cycles = {}
    else:
        dm = dead_man_check(cell, status, soak.runs)
        pieces = [(p, *r) for p, r in zip(status.pieces, read_pieces(status.pieces),
                                          strict=True)]
        cycles = {"follower": status.follower.datagrams, "leader": status.leader.datagrams}
    n_beyond, beyond = beyond_limits(soak.runs)
    return SoakReport(duration_s, seed, verdicts, n_beyond, beyond, dm, pieces, res_start,
                      res_end, list(soak.unscheduled), cycles, errors)
