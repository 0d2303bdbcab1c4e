"""The recorder's hot-path taps, timed call by call: ``python benchmarks/recording_tap.py``.

The cell's two sessions (follower pointing, leader driven; :mod:`stereotrack.cell`) run on
simulated time in this process against two emulated robots, as in the recording tests; each
session's :class:`~stereotrack.recording.taps.SessionTap` is timed around every call
(``perf_counter_ns``), and a :class:`~stereotrack.recording.taps.LeaderTap` (the monitored
leader of ``rsi demo``) is timed on the leader robot's datagrams. The rings are drained every
50 cycles (as the writer would). Prints one row per tap: calls, p50, p90, p99 and max in us.
Run it on two trees side by side (``PYTHONPATH=.../src``) for a before/after.
"""

from __future__ import annotations

import argparse
import dataclasses
import gc
import time

import numpy as np

from stereotrack.cell import load_cell_file
from stereotrack.cell.assemble import assemble
from stereotrack.cell.dry_run import emulator_config, scripted_operator
from stereotrack.recording.cycle_record import CycleLayout
from stereotrack.recording.ring import SharedRing
from stereotrack.recording.taps import LeaderTap, SessionTap
from stereotrack.rsi.emulation.emulator import build_emulated_robot
from stereotrack.rsi.protocol.codec import parse_rob


def _timed(tap, samples: list[int]):
    def call(*args):
        t0 = time.perf_counter_ns()
        tap(*args)
        samples.append(time.perf_counter_ns() - t0)
    return call


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cycles", type=int, default=5000)
    args = ap.parse_args()
    cell = load_cell_file(None)
    T = cell.follower.period_s
    operator = scripted_operator(cell, duration_s=args.cycles * T + 5.0)
    sessions = assemble(cell, operator, estimate="kalman", local=True)
    rings, times = {}, {"follower SessionTap": [], "leader SessionTap": [], "LeaderTap": []}
    for role, session, target in (("follower", sessions.follower, True),
                                  ("leader", sessions.leader, False)):
        layout = CycleLayout(session.robot.n_joints)
        rings[role] = SharedRing(1 << 16, layout.width, "f8")
        session.recorder = _timed(SessionTap(rings[role], layout, target=target),
                                  times[f"{role} SessionTap"])
    layout = CycleLayout(sessions.leader.robot.n_joints)
    rings["monitored"] = SharedRing(1 << 16, layout.width, "f8")
    leader_tap = _timed(LeaderTap(rings["monitored"], layout), times["LeaderTap"])
    f_emu = build_emulated_robot(emulator_config(cell.follower), cell.follower.model)
    l_emu = build_emulated_robot(dataclasses.replace(emulator_config(cell.leader),
                                                     ipoc_start=7_000_000), cell.leader.model)
    p_m = np.array([1.0, 0.5, 0.8])
    gc.collect()
    gc.freeze()
    for k in range(args.cycles):
        for emu, session, at, dt in (
                (l_emu, sessions.leader, ("127.0.0.1", 40003), -T / 2),
                (f_emu, sessions.follower, ("127.0.0.1", 40001), 0.0)):
            data = emu.datagram()
            reply = session.answer(data, at, emu.t_s + dt)
            if reply is not None:
                emu.receive(reply)
                session.stats.reply(60_000, 30_000)
            session.finish()
            if session is sessions.leader:
                leader_tap(parse_rob(data, cartesian=False), emu.t_s, 60_000, p_m)
            emu.end_cycle()
        if k % 50 == 49:
            for ring in rings.values():
                ring.drain()
    gc.unfreeze()
    print(f"{'tap':<22} {'calls':>6} {'p50 us':>8} {'p90 us':>8} {'p99 us':>8} {'max us':>8}")
    for name, ns in times.items():
        a = np.asarray(ns[100:], dtype=float) / 1e3  # the first calls warm the caches
        print(f"{name:<22} {a.size:>6} {np.percentile(a, 50):>8.2f} "
              f"{np.percentile(a, 90):>8.2f} {np.percentile(a, 99):>8.2f} {a.max():>8.2f}")
    for ring in rings.values():
        ring.close()


if __name__ == "__main__":
    main()
