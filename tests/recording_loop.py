"""The cell's two sessions (follower pointing, leader driven) against two emulated robots, in one
process on simulated time, with a recorder on both (the recording tests' run)."""

from __future__ import annotations

import dataclasses
import math
from types import SimpleNamespace

from stereotrack.cell import load_cell_file
from stereotrack.cell.assemble import assemble
from stereotrack.cell.dry_run import emulator_config, scripted_operator
from stereotrack.rsi.emulation.emulator import build_emulated_robot


def fake_reply_ns(k: int) -> int:
    """A reply latency the test knows: 40..139 us, every 97th cycle 2.5 ms (late)."""
    return 2_500_000 if k % 97 == 96 else 40_000 + (k * 7919) % 100_000


def run_cell_in_process(recorder, cycles: int, estimate: str = "kalman", server_cpu=None):
    """Both robots for ``cycles`` cycles; returns the server-like object (session, others,
    options: ``server_cpu`` as ``ServerOptions.cpu``) and each robot's own values per cycle:
    (last cycle record, target used, reply ns)."""
    cell = load_cell_file(None)
    operator = scripted_operator(cell, duration_s=cycles * cell.follower.period_s + 5.0)
    sessions = assemble(cell, operator, estimate=estimate, local=True)
    server = SimpleNamespace(session=sessions.follower, others=((sessions.leader, None),),
                             options=SimpleNamespace(cpu=server_cpu))
    if recorder is not None:
        recorder.attach_server(server)
    f_emu = build_emulated_robot(emulator_config(cell.follower), cell.follower.model)
    l_emu = build_emulated_robot(dataclasses.replace(emulator_config(cell.leader),
                                                     ipoc_start=7_000_000), cell.leader.model)
    T = cell.follower.period_s
    own = {"follower": [], "leader": []}
    k = 0
    for _ in range(cycles):
        for role, emu, session, at, dt in (
                ("leader", l_emu, sessions.leader, ("127.0.0.1", 40003), -T / 2),
                ("follower", f_emu, sessions.follower, ("127.0.0.1", 40001), 0.0)):
            reply = session.answer(emu.datagram(), at, emu.t_s + dt)
            ns = None
            if reply is not None:
                emu.receive(reply)
                ns = fake_reply_ns(k)
                session.stats.reply(ns, ns // 2)
            session.finish()
            emu.end_cycle()
            k += 1
            if session.last is not None and (not own[role]
                                             or own[role][-1][0] is not session.last):
                own[role].append((session.last, session.target_used, ns))
    if recorder is not None:
        recorder.finish_server(server, sessions.follower.stats.summary(sessions.follower.link))
    return server, own


def deg(x: float):
    return None if not math.isfinite(x) else math.degrees(x)
