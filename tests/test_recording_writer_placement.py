"""The recorder out of the loop's way: the writer process under SCHED_IDLE and off the server's
CPU (read back from the writer's pid), its return to an ordinary priority to catch up and to
finish, the fallbacks where a setting is unavailable, and the packed taps' rows (the monitored
leader's, and a record of the wrong shape dropped and counted, never raised)."""

from __future__ import annotations

import logging
import math
import os
import time
from types import SimpleNamespace

import numpy as np
import pytest
from recording_loop import run_cell_in_process

from stereotrack.errors import InvalidInputError
from stereotrack.recording import Recorder, RecorderOptions, SharedRing
from stereotrack.recording.cycle_record import CycleLayout
from stereotrack.recording.taps import LeaderTap
from stereotrack.recording.writer_placement import WriterPlacement, raise_writer
from stereotrack.rsi.protocol.codec import RobDatagram

linux = pytest.mark.skipif(not hasattr(os, "SCHED_IDLE"), reason="SCHED_IDLE is Linux only")


def _policy_becomes(pid: int, policy: int, timeout_s: float = 10.0) -> bool:
    t_end = time.monotonic() + timeout_s
    while time.monotonic() < t_end:
        if os.sched_getscheduler(pid) == policy:
            return True
        time.sleep(0.01)
    return False


@linux
def test_the_writer_runs_under_sched_idle_off_the_servers_cpu(tmp_path):
    """A server pinned to CPU c: the writer (its pid) is SCHED_IDLE on every other CPU, and
    goes back to SCHED_OTHER once the run is over; the recording is complete either way."""
    cpus = sorted(os.sched_getaffinity(0))
    if len(cpus) < 2:
        pytest.skip("needs two CPUs")
    cpu = cpus[0]
    path = tmp_path / "placed.mcap"
    seen = {}

    class Probe:  # the writer as it is during the run, read from its pid
        def attach_server(self, server):
            rec.attach_server(server)
            seen.update(pid=rec.writer_pid, policy=os.sched_getscheduler(rec.writer_pid),
                        cpus=os.sched_getaffinity(rec.writer_pid))

        def finish_server(self, server, summary):
            rec.finish_server(server, summary)

    with Recorder(path) as rec:
        _server, own = run_cell_in_process(Probe(), 50, server_cpu=cpu)
        assert seen["policy"] == os.SCHED_IDLE
        assert seen["cpus"] == set(cpus) - {cpu}
        assert _policy_becomes(seen["pid"], os.SCHED_OTHER)  # finishing
    assert rec.report.placement == "SCHED_IDLE, CPUs " + ",".join(map(str, cpus[1:]))
    assert sum(rec.report.dropped.values()) == 0
    assert rec.report.counts["/follower/cycle"] == len(own["follower"])


@linux
def test_a_filling_ring_takes_the_writer_out_of_sched_idle(tmp_path):
    """Rows pushed faster than the writer wakes (every 3 s), over half its 16-row ring: the
    producer raises it out of SCHED_IDLE at once (a starved writer could not), the writer
    drains, goes back to SCHED_IDLE and says so; nothing is dropped."""
    with Recorder(tmp_path / "fill.mcap",
                  options=RecorderOptions(capacity=16, poll_s=3.0)) as rec:
        layout = CycleLayout(6)
        rec._stream("leader", SimpleNamespace(n_joints=6, model=None,
                                              T_world_base=np.eye(4)), target=False)
        rec.start()
        pid = rec.writer_pid
        assert os.sched_getscheduler(pid) == os.SCHED_IDLE
        ring = rec._rings["leader"]
        tap = LeaderTap(ring, layout)
        for k in range(12):
            tap(RobDatagram(k, (0.0,) * 6, delay=0), 0.004 * k, 50_000, None)
        assert os.sched_getscheduler(pid) == os.SCHED_OTHER  # by the producer, at push 8
        assert _policy_becomes(pid, os.SCHED_IDLE)  # the writer woke and drained
    assert "left it 1 time(s) to catch up" in rec.report.placement
    assert rec.report.counts["/leader/cycle"] == 12 and rec.report.dropped["leader"] == 0


@linux
def test_a_large_ring_raises_the_writer_at_its_catch_up_rows_not_at_half(tmp_path):
    """A ring of 4096 rows with catch_up_rows 20: the push that finds 20 rows undrained takes
    the writer out of SCHED_IDLE (a recording lags its run by catch_up_rows at most, not by
    half its ring: 130 s of a 4 ms cycle at the default capacity)."""
    options = RecorderOptions(capacity=4096, poll_s=3.0, catch_up_rows=20)
    with Recorder(tmp_path / "rows.mcap", options=options) as rec:
        rec._stream("leader", SimpleNamespace(n_joints=6, model=None,
                                              T_world_base=np.eye(4)), target=False)
        rec.start()
        pid = rec.writer_pid
        tap = LeaderTap(rec._rings["leader"], CycleLayout(6))
        for k in range(19):
            tap(RobDatagram(k, (0.0,) * 6, delay=0), 0.004 * k, 50_000, None)
        assert os.sched_getscheduler(pid) == os.SCHED_IDLE or rec._rings["leader"].fill < 19
        for k in range(19, 21):
            tap(RobDatagram(k, (0.0,) * 6, delay=0), 0.004 * k, 50_000, None)
        assert os.sched_getscheduler(pid) == os.SCHED_OTHER or rec._rings["leader"].fill < 20
        assert _policy_becomes(pid, os.SCHED_IDLE)  # drained to an eighth: back to idle
    assert "left it 1 time(s) to catch up" in rec.report.placement
    assert rec.report.counts["/leader/cycle"] == 21


def test_catch_up_rows_must_be_a_whole_number():
    for bad in (0, -3, 2.5, True):
        with pytest.raises(InvalidInputError, match="catch_up_rows"):
            RecorderOptions(catch_up_rows=bad)


def test_unavailable_settings_warn_and_leave_the_writer_as_it_was(monkeypatch, caplog):
    """No SCHED_IDLE on the platform, no CPU besides the server's, a refused affinity: a
    warning each, and the placement says what holds (run in this process with the system
    calls replaced: nothing here changes the test process's scheduling)."""
    calls = []
    monkeypatch.setattr(os, "nice", lambda n: calls.append(("nice", n)))
    monkeypatch.setattr(os, "sched_getaffinity", lambda pid: {3})
    monkeypatch.setattr(os, "sched_setaffinity", lambda pid, c: calls.append(("pin", c)))
    monkeypatch.delattr(os, "SCHED_IDLE", raising=False)
    with caplog.at_level(logging.WARNING):
        p = WriterPlacement(10, True, 3)
        p.apply()
    assert calls == [("nice", 10)]
    assert p.cpus is None and p.policy == "ordinary" and p.describe() == "nice 10"
    assert "no CPU besides the server's CPU 3" in caplog.text
    assert "SCHED_IDLE is not available" in caplog.text
    p.fill(8.0)  # nothing to leave
    assert p.catch_ups == 0 and raise_writer(os.getpid()) is False

    def refuse(pid, c):
        raise PermissionError("not permitted")

    monkeypatch.setattr(os, "sched_getaffinity", lambda pid: {0, 1, 2})
    monkeypatch.setattr(os, "sched_setaffinity", refuse)
    caplog.clear()
    with caplog.at_level(logging.WARNING):
        q = WriterPlacement(10, False, 1)
        q.apply()
    assert q.cpus is None and "writer: could not pin it to CPUs [0, 2]" in caplog.text


def test_the_monitored_leaders_row_and_a_bad_record():
    """LeaderTap packs exactly the row the reader decodes: the measured axes in radians, the
    tool point, the reply latency and Delay, NaN elsewhere; a datagram with 5 axes (a row of
    the wrong shape) is dropped and counted, the loop goes on."""
    layout = CycleLayout(6)
    ring = SharedRing(8, layout.width)
    try:
        tap = LeaderTap(ring, layout)
        aipos = (10.0, -20.0, 30.5, 0.0, 45.0, -90.0)
        tap(RobDatagram(1234, aipos, delay=2), 1.5, 61_000, np.array([1.0, 0.5, 0.25]))
        tap(RobDatagram(1235, aipos[:5], delay=None), 1.504, None, None)
        tap(RobDatagram(1236, aipos, delay=None), 1.508, None, None)
        rows = ring.drain()
        assert ring.dropped == 1 and rows.shape == (2, layout.width)
        r = rows[0]
        assert r[layout.T_S] == 1.5 and r[layout.IPOC] == 1234
        np.testing.assert_array_equal(r[layout.Q_MEASURED], [math.radians(v) for v in aipos])
        np.testing.assert_array_equal(r[layout.P_MEASURED], [1.0, 0.5, 0.25])
        assert (r[layout.REPLY_NS], r[layout.DELAY], r[layout.ANSWERED]) == (61_000, 2, 1)
        nan = [layout.CLAMPS, layout.WATCHDOG, layout.ERROR, layout.HANDLER_NS, layout.LOST]
        assert np.all(np.isnan(r[nan])) and np.all(np.isnan(r[layout.Q_COMMAND]))
        assert np.all(np.isnan(r[layout.P_ESTIMATED])) and np.all(np.isnan(r[layout.P_DOT]))
        s = rows[1]
        assert s[layout.IPOC] == 1236 and s[layout.ANSWERED] == 0
        assert np.isnan(s[layout.REPLY_NS]) and np.all(np.isnan(s[layout.P_MEASURED]))
    finally:
        ring.close()


def test_the_ring_calls_when_its_reader_falls_behind_once_each_time():
    """watch(4): the push that finds 4 records undrained calls back, once, until the reader
    caught up to an eighth of that (here: none left); the full ring still drops and counts."""
    ring = SharedRing(6, 1)
    calls = []
    ring.watch(4, lambda: calls.append(ring.pushed))
    try:
        for k in range(8):
            ring.push([k])
        assert calls == [4] and ring.dropped == 2
        ring.drain()
        for k in range(5):
            ring.push([k])
        assert calls == [4, 10]
    finally:
        ring.close()
