"""The soak's checks over the whole run, from the emulated robots' side and the files.

* Commands beyond a limit: each controller process checks every commanded joint increment
  against its speed limit (|dq_i| <= v_max,i T), its acceleration bound and its software limit
  switches (:class:`~stereotrack.rsi.emulation.emulated_robot.EmulatedRobot`), and faults on the
  first one it sees; counted here from every process's last progress (killed ones included):
  one per process that saw one (a fault stops that controller).
* Dead-man stops: each stop of the run against its braking bound
  (:func:`stereotrack.remote.stop_figures.stop_figures`), from the emulated leader's own axes
  (the trace of the leader process that ran through the stop, read back from its file around
  each stop: :mod:`stereotrack.soak.trace_file`; a stop whose window crosses a restart of the
  leader's controller is not judged: the robot itself started again).
* Recordings: every piece read back with the package's reader
  (:func:`stereotrack.soak.piece_check.read_pieces`, in a process of its own).
"""

from __future__ import annotations

import math
from typing import Any, NamedTuple

__all__ = ["DeadManCheck", "beyond_limits", "dead_man_check"]

_LIMIT_FAULTS = ("speed", "acceleration", "software limit switch")


class DeadManCheck(NamedTuple):
    stops: int
    judged: int
    worst_distance_m: float | None
    braking_bound_m: float | None
    worst_ratio: float | None
    beyond: list[dict[str, Any]]
    """The stops that went past their bound."""


def beyond_limits(runs: list[Any]) -> tuple[int, list[str]]:
    """(count, one line each) of the controller processes that saw a command beyond a limit."""
    lines = []
    for run in runs:
        p = run.progress
        if p is None:
            continue
        if p.max_speed_ratio > 1.0 + 1e-6 or (p.fault or "").startswith(_LIMIT_FAULTS):
            lines.append(f"{run.role} controller (pid {run.pid}): max step/limit "
                         f"{p.max_speed_ratio:.3f}, {p.fault or 'no fault'}")
    return len(lines), lines


STOP_WINDOW_BEFORE_S = 1.0
"""Trace read before each stop's input cut (t_stop - t_dm): the speed at the cut needs the row
before it."""
STOP_WINDOW_AFTER_S = 30.0
"""Trace read after each stop: its braking to rest (well under a second on the shipped cell; a
leader not at rest by then is past its bound either way)."""


def dead_man_check(cell: Any, status: Any, runs: list[Any]) -> DeadManCheck:
    """Every dead-man stop of ``status`` against its bound (module docstring), each judged on
    its window of the leader's trace (:data:`STOP_WINDOW_BEFORE_S` before the input cut to
    :data:`STOP_WINDOW_AFTER_S` after the stop, read from the trace file: the figures of the
    whole trace, as long as the leader comes to rest within the window)."""
    from stereotrack.cell.dead_man import StopEvent
    from stereotrack.remote.stop_figures import StopFigure, stop_figures, worst

    leader_robot = cell.leader_robot()
    t0 = status.t0_s
    stops = [StopEvent(t, r) for t, r in status.stops]
    t_dm = cell.operator.dead_man_s
    resumes = list(status.resumes_s)
    figs: list[StopFigure] = []
    for run in (r for r in runs if r.role == "leader" and r.trace is not None):
        tf = run.trace
        if tf.rows < 3:
            continue
        t_lo, t_hi = tf.t_first_s - t0, tf.t_last_s - t0  # the dead-man's clock
        mine = [ev for ev in stops if t_lo <= ev.t_s - t_dm and ev.t_s + 1.0 <= t_hi]
        spans = [(t0 + ev.t_s - t_dm - STOP_WINDOW_BEFORE_S, t0 + ev.t_s + STOP_WINDOW_AFTER_S)
                 for ev in mine]
        for ev, window in zip(mine, tf.windows(spans), strict=True):
            window[:, 0] -= t0
            figs += stop_figures(cell, leader_robot, window, [ev], resumes)
    w = worst(figs)
    beyond = [f.to_dict() for f in figs if not f.within_bound]
    ratio = w["worst_ratio"]
    return DeadManCheck(len(stops), len(figs), w["worst_distance_m"], w["braking_bound_m"],
                        None if ratio is None or not math.isfinite(ratio) else ratio, beyond)
