"""The soak's faults: each injected into the running cell, then the cell judged against its
documented state, waiting in the cell's own cycles (:mod:`stereotrack.soak.waits`).

What each must lead to (T the RSI cycle, t_dm the dead-man timeout, from docs/remote.md,
:mod:`stereotrack.rsi.pc.session` and :mod:`stereotrack.remote.remote_input`):

* ``controller_restart``: a new RSI session on the server after the silence (its ``restarts``
  + 1) and the new controller answered (its datagrams counted) within 2500 cycles;
* ``link_cut_*``: the dead-man stops the leader (``stale``) within t_dm / T + 50 cycles; when
  the link is back the leader follows again within 5000 cycles (Zenoh's session recovers);
* ``malformed_burst``: every datagram counted as not the robot's (``foreign``: the session is
  locked onto its controller) within 500 cycles, none answered, no robot fault;
* ``station_restart``: a stop within t_dm / T + 50 cycles; the new station's set-points a new
  stream (``restarts`` + 1) and the leader following within 2500 cycles of its first status;
* ``writer_killed``, ``disk_full``: the run goes on (no fault, the leader following), a new
  recording piece within 2500 (killed) / 15000 (full) cycles, the old piece readable with the
  package's reader up to where the writer ended and no larger than its limit (full: the writer
  stops recording and drains on, the run goes on for ``FULL_CYCLES``; then the soak ends that
  writer, as an operator who freed the disk records anew);
* ``clock_jump``: forward, the leader goes on following: 500 cycles on it follows (a stop the
  jump caused would last: its set-points taken for late ones; a stop of the load's, the input
  gone stale for t_dm on a busy machine, is over by then: it is counted, ``stops``); backward
  (the set-points look late by the jump until the estimate's 10 s window has passed), a stop,
  then following again within (10 s + 5 s) / T cycles.

After each: no fault on either session or controller, the operator input not lost. The
dead-man's states are counted in leader cycles (it is judged once per leader cycle), the rest
in the cycles of whichever robot runs on.
"""

from __future__ import annotations

import logging
import os
import resource
import socket
import time
from typing import Any, NamedTuple

from stereotrack.soak.piece_check import read_piece, read_pieces
from stereotrack.soak.waits import Waited, wait_for

__all__ = ["BURST", "JUMP_S", "Verdict", "inject", "read_piece"]

log = logging.getLogger(__name__)

FULL_CYCLES = 2500
"""Cycles the run goes on with the recording's disk full before a new piece is begun."""

JUMP_S = 3.0
BURST = 30
"""Malformed datagrams per robot port and burst."""
FULL_HEADROOM_BYTES = 256 * 1024
_RESTART_DOWN_CYCLES = 250
"""A killed controller stays down while the other robot runs this many cycles (1 s at 4 ms)."""


class Verdict(NamedTuple):
    kind: str
    detail: str
    due_s: float
    at_s: float
    """Run time [s] at which it was injected."""
    survived: bool
    cause: str
    """Why not (empty when survived)."""
    cycles: dict[str, int]
    """Cell cycles each awaited state took."""


def _healthy(cell: Any, st: Any) -> str:
    for role in ("follower", "leader"):
        if getattr(st, role).fault:
            return f"{role} session fault: {getattr(st, role).fault}"
        p = cell.current_run(role).progress
        if p is not None and p.fault:
            return f"{role} controller fault: {p.fault}"
    return f"operator input lost: {st.input_lost}" if st.input_lost else ""


def _following(st: Any) -> bool:
    return bool(st.following)


def _stopped(st: Any) -> bool:
    return not st.following


class _Judge:
    def __init__(self, cell: Any) -> None:
        self.cell = cell
        self.cycles: dict[str, int] = {}
        self.cause = ""

    def wait(self, name: str, condition: Any, bound: int, what: str,
             robot: str | None = None) -> Waited:
        w = wait_for(self.cell, condition, bound, what, robot=robot)
        self.cycles[name] = w.cycles
        if not w.ok and not self.cause:
            self.cause = w.why
        return w

    def fail(self, cause: str) -> None:
        if cause and not self.cause:
            self.cause = cause


def inject(cell: Any, fault: Any, run_t_s: float) -> Verdict:
    """Inject ``fault`` (a :class:`~stereotrack.soak.schedule.Fault`) and judge it."""
    j = _Judge(cell)
    T = cell.cell.leader.period_s
    stop_bound = int(cell.cell.operator.dead_man_s / T) + 50
    st0 = cell.status()
    kind = fault.kind
    log.info("soak: %s %s at %.1f s", kind, fault.detail, run_t_s)
    if kind == "controller_restart":
        role = fault.detail
        other = "leader" if role == "follower" else "follower"
        r0 = getattr(st0, role).restarts
        cell.kill(role)
        j.wait("down", lambda s: getattr(s, other).datagrams
               >= getattr(st0, other).datagrams + _RESTART_DOWN_CYCLES, 10 * _RESTART_DOWN_CYCLES,
               f"{other} running on")
        down = cell.status()
        cell.start_controller(role)
        j.wait("new_session", lambda s: getattr(s, role).restarts > r0
               and getattr(s, role).datagrams > getattr(down, role).datagrams + 100, 2500,
               f"a new RSI session of the {role} answered")
    elif kind.startswith("link_cut_"):
        import dataclasses

        length = float(kind.removeprefix("link_cut_").removesuffix("s"))
        relay = cell.relay
        start = time.monotonic() - relay.t0_s
        relay.set_settings(dataclasses.replace(cell.link_settings, cuts=((start, length),)))
        j.wait("stop", _stopped, stop_bound, "stopped by the dead-man", "leader")
        time.sleep(max(0.0, relay.t0_s + start + length - time.monotonic()))  # the cut itself
        j.wait("resume", _following, 5000, "following again after the cut", "leader")
    elif kind == "malformed_burst":
        sent = _burst(cell)
        f0, l0 = st0.follower.foreign, st0.leader.foreign
        j.wait("counted", lambda s: s.follower.foreign >= f0 + BURST
               and s.leader.foreign >= l0 + BURST, 500, f"{BURST} foreign datagrams counted "
               "per robot")
        if sent:
            j.fail(f"{sent} answers to the malformed datagrams")
    elif kind == "station_restart":
        r0 = st0.stream_restarts
        cell.kill("station")
        j.wait("stop", _stopped, stop_bound, "stopped by the dead-man", "leader")
        cell.start_station()
        if not cell.station_up():
            j.fail("the new station got no status from the cell")
        j.wait("resume", lambda s: s.following and s.stream_restarts > r0, 2500,
               "following the new station's set-points", "leader")
    elif kind in ("writer_killed", "disk_full"):
        pid, pieces = st0.writer_pid, len(st0.pieces)
        if pid is None:
            j.fail("no recording writer to fault")
        else:
            path = st0.pieces[-1]
            limit = None
            if kind == "writer_killed":
                os.kill(pid, 9)
            else:  # the disk fills: the recording stops, the run goes on (docs/recording.md)
                limit = os.path.getsize(path) + FULL_HEADROOM_BYTES
                resource.prlimit(pid, resource.RLIMIT_FSIZE, (limit, limit))
                w = wait_for(cell, lambda s: False, FULL_CYCLES, "")  # the run goes on
                j.cycles["full"] = w.cycles
                os.kill(pid, 9)  # then the operator, the disk freed, records anew
            j.wait("new_piece", lambda s: len(s.pieces) > pieces and s.writer_pid not in
                   (None, pid), 2500 if kind == "writer_killed" else 15000,
                   "recording into a new piece")
            ok, why, _ = read_pieces([path])[0]
            if not ok:
                j.fail(f"{path} not readable: {why}")
            if limit is not None and os.path.getsize(path) > limit:
                j.fail(f"{path} grew past its limit of {limit} bytes")
    elif kind == "clock_jump":
        n0 = len(st0.stops)
        cell.station_command("clock_jump", JUMP_S if fault.detail == "forward" else -JUMP_S)
        if fault.detail == "forward":
            w = wait_for(cell, lambda s: False, 500, "", robot="leader")  # 500 on: following
            j.cycles["steady"] = w.cycles
            j.cycles["stops"] = len(w.status.stops) - n0
            if w.cycles <= 500:
                j.fail(w.why)
            elif not w.status.following:
                j.wait("following", _following, 2500, "following after a forward clock jump "
                       f"(stopped: {w.status.stops[-1][1] if w.status.stops else 'no stop'})",
                       "leader")
        else:
            j.wait("stop", _stopped, stop_bound, "stopped (the set-points look late)", "leader")
            j.wait("resume", _following, int(15.0 / T), "following again", "leader")
    st = cell.status()
    j.fail(_healthy(cell, st))
    if kind != "clock_jump" and not st.following and not j.cause:
        j.wait("following", _following, 2500, "following at the end", "leader")
    return Verdict(kind, fault.detail, fault.due_s, round(run_t_s, 3), not j.cause, j.cause,
                   j.cycles)


def _burst(cell: Any) -> int:
    """BURST malformed datagrams at each robot port (garbage, truncated XML, a wrong IPOC);
    returns how many answers came back."""
    from stereotrack.rsi.protocol.codec import RobDatagram, format_rob

    q = (0.0, -90.0, 90.0, 0.0, 45.0, 0.0)
    good = format_rob(RobDatagram(123, q, q, None, None, 0, "KUKA"))
    kinds = [os.urandom(64), good[: len(good) // 2],
             format_rob(RobDatagram(1, q, q, None, None, 0, "KUKA"))]
    answers = 0
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        s.setblocking(False)
        for port in cell.ports:
            for k in range(BURST):
                s.sendto(kinds[k % len(kinds)], ("127.0.0.1", port))
        time.sleep(0.1)
        while True:
            try:
                s.recv(65535)
                answers += 1
            except BlockingIOError:
                return answers
