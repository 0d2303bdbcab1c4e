"""The soak's cell server in a process of its own: ``stereotrack cell run --remote`` with the
recording on (:func:`stereotrack.cell.run.run_cell`, the remote operator input and the link of
:mod:`stereotrack.remote.cell_side`, a :class:`~stereotrack.soak.rolling_recording.
RollingRecording`), both robots on loopback (the cell file's robots, on the given ports).

On its pipe it answers ``("status",)`` with :class:`CellStatus` (read from the running sessions:
plain counters, read without the loop's lock) and ``("stop",)`` by braking both robots to rest
and sending Stop; at the end it sends ``("done", CellStatus)``.
"""

from __future__ import annotations

import contextlib
import dataclasses
import logging
import os
import sys
import threading
import time
from pathlib import Path
from typing import Any, NamedTuple

__all__ = ["CellStatus", "RobotCounts", "cell_main"]

log = logging.getLogger(__name__)

RT_PRIORITY = 20
"""The server's loops, the emulated controllers, the station's sending thread and the link
emulator run SCHED_FIFO at this where permitted: they stand for dedicated machines (two robot
controllers, the cell's PC, the station's), not for jobs on one shared PC."""


class RobotCounts(NamedTuple):
    datagrams: int
    foreign: int
    rejected: int
    restarts: int
    fault: str | None


class CellStatus(NamedTuple):
    t_s: float
    """perf_counter now."""
    t0_s: float
    """The leader drive's start (perf_counter): the dead-man's times count from it."""
    follower: RobotCounts
    leader: RobotCounts
    following: bool
    stops: tuple[tuple[float, str], ...]
    """Every dead-man stop: (t [s since t0_s], reason)."""
    resumes_s: tuple[float, ...]
    """When the leader followed again [s since t0_s]."""
    setpoints_accepted: int
    stream_restarts: int
    dropped: dict[str, int]
    pieces: tuple[str, ...]
    writer_pid: int | None
    input_lost: str | None


def _counts(session: Any) -> RobotCounts:
    s = session.stats
    return RobotCounts(s.datagrams, s.foreign, sum(s.rejected.values()), s.restarts,
                       session.fault)


def cell_main(cell: Any, endpoint: str, ports: tuple[int, int], folder: str,
              record_options: Any, conn: Any) -> None:
    """The process (module docstring); ``ports``: the follower's and the leader's."""
    from stereotrack.cell.run import run_cell
    from stereotrack.remote.cell_side import attach_remote
    from stereotrack.remote.remote_input import RemoteOperatorInput
    from stereotrack.remote.session import open_session
    from stereotrack.rsi.timing.realtime import RealtimeSettings
    from stereotrack.soak.rolling_recording import RollingRecording

    logging.basicConfig(level=logging.WARNING, format="%(levelname)s cell %(name)s: %(message)s")
    logging.getLogger("stereotrack.rsi.pc.link_monitor").setLevel(logging.ERROR)
    sys.setswitchinterval(0.001)  # the control loop waits less for the GIL (as the demo's)
    cell = dataclasses.replace(
        cell, follower=dataclasses.replace(cell.follower, server_ip="127.0.0.1", port=ports[0]),
        leader=dataclasses.replace(cell.leader, server_ip="127.0.0.1", port=ports[1]))
    remote = RemoteOperatorInput(cell.name, cell.operator.dead_man_s)
    rolling = RollingRecording(Path(folder), options=record_options)
    wired: dict[str, Any] = {}
    session = open_session(listen=(endpoint,))
    lock = threading.Lock()

    def wire(sessions: Any, stack: Any) -> None:
        applied, link = attach_remote(cell, sessions, session, remote, image=False,
                                      keep_applied=0)  # as cell run: none kept
        stack.enter_context(link)
        wired.update(sessions=sessions, applied=applied)

    def status() -> CellStatus | None:
        s = wired.get("sessions")
        if s is None:
            return None
        t0 = s.drive.t0_s
        transitions = list(wired["applied"].transitions)
        return CellStatus(
            time.perf_counter(), t0, _counts(s.follower), _counts(s.leader),
            not s.drive.dead_man.stopped,
            tuple((ev.t_s, ev.reason) for ev in list(s.drive.dead_man.stops)),
            tuple(tr.t_s - t0 for tr in transitions if tr.following), remote.accepted,
            remote.restarts, dict(remote.dropped), tuple(rolling.pieces), rolling.writer_pid,
            s.drive.lost)

    def serve_pipe() -> None:
        while True:
            try:
                msg = conn.recv()
            except (EOFError, OSError):  # the soak has gone: stop the cell
                msg = ("stop",)
            if msg[0] == "stop" and rolling.server is not None:
                rolling.server.request_stop()
            with lock:
                conn.send(("status", status()))
            if msg[0] == "stop":
                return

    def ready() -> None:
        with lock:
            conn.send(("ready", None))

    threading.Thread(target=serve_pipe, name="soak-cell-pipe", daemon=True).start()
    try:  # the run's live lines are not the soak's output
        with open(os.devnull, "w") as quiet, contextlib.redirect_stdout(quiet):
            run_cell(cell, duration_s=None, local=True, operator=remote, on_sessions=wire,
                     recorder=rolling, on_start=ready,
                     realtime=RealtimeSettings(rt_priority=RT_PRIORITY))
    finally:
        rolling.close()
        session.close()
        with lock:
            conn.send(("done", status()))
