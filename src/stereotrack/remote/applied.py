"""What the leader did with the operator's set-points: the leader session's planner wrapped, so
that each answer that carries a new set-point, and each change between following and holding,
is recorded (for the status sent to the station and the demo's figures).

    plan(q, t) = drive.plan(q, t); a step (not None) after the remote input handed over
                 set-point n > the last applied: n is *applied* at t (the leader's first
                 answer that carries it)
"""

from __future__ import annotations

import time
from typing import Any, NamedTuple

import numpy as np

__all__ = ["AppliedRecorder", "Transition"]


class Transition(NamedTuple):
    t_s: float
    following: bool
    reason: str
    """Why it stopped ("" when it follows again)."""


class AppliedRecorder:
    """Args: drive: the leader drive; remote: its :class:`~stereotrack.remote.remote_input.
    RemoteOperatorInput`; wall_clock: the wall clock the applied times are also read on (the
    simulated cell's sessions run on the robots' clock, which may lag it)."""

    def __init__(self, drive: Any, remote: Any, keep: int = 200_000,
                 wall_clock: Any = time.perf_counter) -> None:
        self.wall_clock = wall_clock
        self.applied_wall: list[tuple[int, float]] = []
        """(seq, wall clock) of the same."""
        self.drive = drive
        self.robot = drive.robot
        self.period_s = drive.period_s
        self.remote = remote
        self.keep = int(keep)
        self.applied_seq: int | None = None
        self.t_applied_s: float | None = None
        self.applied: list[tuple[int, float]] = []
        """(seq, server time) of each set-point's first answer."""
        self.transitions: list[Transition] = []
        self._following = False

    def plan(self, q_rad: np.ndarray, t_s: float) -> list[float] | None:
        step = self.drive.plan(q_rad, t_s)
        seq = self.remote.handed_seq
        if step is not None and seq and seq != self.applied_seq and (
                self.applied_seq is None or seq > self.applied_seq or self.remote.restarts):
            wall = float(self.wall_clock())
            self.applied_seq = seq
            self.t_applied_s = wall
            if len(self.applied) < self.keep:
                self.applied.append((seq, float(t_s)))
                self.applied_wall.append((seq, wall))
        following = not self.drive.dead_man.stopped
        if following != self._following:
            stops = self.drive.dead_man.stops
            reason = "" if following else (stops[-1].reason if stops else "no input")
            self.transitions.append(Transition(float(t_s), following, reason))
            self._following = following
        return step

    @property
    def stop_reason(self) -> str | None:
        """Why the leader does not follow now (None while it follows)."""
        if self._following:
            return None
        if self.drive.lost:
            return "input lost"
        stops = self.drive.dead_man.stops
        return stops[-1].reason if stops else "no input"
