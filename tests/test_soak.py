"""The soak (``stereotrack soak``): its schedule, and a short run of the whole cell with each
fault kind once (the hour is the command's: docs/soak.md). The short run waits for the cell's
states in its own cycles, never for wall time; it asserts the report's invariants."""

from __future__ import annotations

import importlib.util

import numpy as np
import pytest

from stereotrack.errors import InvalidInputError
from stereotrack.soak.schedule import FAULT_KINDS, fault_schedule

needs_remote = pytest.mark.skipif(
    any(importlib.util.find_spec(m) is None for m in ("zenoh", "jsonschema", "mcap")),
    reason="the remote and record extras are not installed")


@pytest.mark.parametrize("duration_s", [20.0, 300.0, 3600.0])
def test_every_kind_comes_at_least_once_spread_over_the_run(duration_s):
    faults = fault_schedule(duration_s, seed=3)
    assert {f.kind for f in faults} == set(FAULT_KINDS)
    times = [f.due_s for f in faults]
    assert times == sorted(times) and 0 < times[0] and times[-1] < duration_s
    if duration_s == 3600.0:  # one every two minutes; each kind 3 or 4 times
        assert len(faults) == 30
        counts = [sum(f.kind == k for f in faults) for k in FAULT_KINDS]
        assert min(counts) >= 3 and max(counts) <= 4
        jumps = [f.detail for f in faults if f.kind == "clock_jump"]
        assert "forward" in jumps and "backward" in jumps
        roles = [f.detail for f in faults if f.kind == "controller_restart"]
        assert set(roles) == {"follower", "leader"}


def test_the_schedule_is_seeded():
    assert fault_schedule(600.0, seed=1) == fault_schedule(600.0, seed=1)
    assert fault_schedule(600.0, seed=1) != fault_schedule(600.0, seed=2)


def test_a_schedule_refuses_unknown_kinds_and_too_short_runs():
    with pytest.raises(InvalidInputError, match="meteor"):
        fault_schedule(600.0, kinds=("meteor",))
    with pytest.raises(InvalidInputError, match="duration"):
        fault_schedule(5.0)


SHORT_KINDS = tuple(k for k in FAULT_KINDS if k != "link_cut_10s")
"""The 10 s cut is the 2 s cut's mechanism, ten seconds longer: the command's runs have it."""


@pytest.mark.alone  # make test runs it by itself: on two busy cores its SCHED_IDLE writer
@needs_remote     # wrote nothing in 20 s (a 0-byte piece when killed)
def test_a_short_soak_survives_each_fault_once(tmp_path):
    from stereotrack.cell import load_cell_file
    from stereotrack.soak import run_soak

    d = run_soak(load_cell_file(None), 20.0, tmp_path, seed=1, kinds=SHORT_KINDS).to_dict()
    context = {k: d[k] for k in ("failures", "each_fault", "controllers_stopped_on_their_own")}
    assert d["faults"] == dict.fromkeys(SHORT_KINDS, 1), context
    # each failure's cause in full (a dict in the message is cut short)
    assert d["survived"] == d["faults"], "\n".join(d["failures"]) or context
    assert d["commands_beyond_limits"] == 0, context
    dm = d["dead_man"]
    # the cut and the station's restart stop the leader, each within its bound
    assert dm["stops"] >= 2 and dm["beyond_bound"] == [], dm
    assert dm["judged"] == 0 or dm["worst_distance_m"] <= dm["braking_bound_m"], dm
    rec = d["recordings"]
    # the writer killed and the disk full: two pieces ended early, a third to the end
    assert rec["written"] >= 3 and rec["readable"] == rec["written"], rec
    for key in ("rss_mb", "open_files", "threads"):
        assert d[key]["start"] > 0 and d[key]["end"] > 0, d[key]
        assert {"cell", "soak", "station", "writer"} <= set(d[key]["by_process"]), d[key]
    assert d["failures"] == [] and d["passed"], context


def _leader_trace(cell, t_s, stops_s, resume_after_s=5.0):
    """A leader moving its first two axes at 0.05 rad/s, braking to rest over 0.3 s from 0.1 s
    after each stop, moving again ``resume_after_s`` later: rows (t, q_actual, q_command)."""
    v = np.full_like(t_s, 0.05)
    for ts in stops_s:
        braking = (t_s >= ts + 0.1) & (t_s < ts + 0.4)
        v[braking] = 0.05 * (ts + 0.4 - t_s[braking]) / 0.3
        v[(t_s >= ts + 0.4) & (t_s < ts + resume_after_s)] = 0.0
    travel = np.concatenate([[0.0], np.cumsum(v[1:] * np.diff(t_s))])
    q = np.tile(np.radians(cell.leader.start_deg), (len(t_s), 1))
    q[:, 0] += travel
    q[:, 1] -= 0.5 * travel
    return np.column_stack([t_s, q, q])


def test_the_dead_man_check_judges_each_stop_from_the_trace_file_as_from_the_whole_trace(
        tmp_path, monkeypatch):
    from types import SimpleNamespace

    from stereotrack.cell import load_cell_file
    from stereotrack.cell.dead_man import StopEvent
    from stereotrack.remote.stop_figures import stop_figures, worst
    from stereotrack.soak import trace_file
    from stereotrack.soak.checks import dead_man_check
    from stereotrack.soak.processes import ControllerRun

    monkeypatch.setattr(trace_file, "CHUNK_ROWS", 997)  # windows across the chunks' edges
    cell = load_cell_file(None)
    t0 = 5000.0  # the rows on the perf_counter clock, the stops on the dead-man's (since t0)
    t = np.arange(0.0, 300.0, 0.02)
    stops_s = [40.0, 123.45, 250.0]
    rows = _leader_trace(cell, t, stops_s)
    tf = trace_file.TraceFile(tmp_path / "leader-trace-000.f64", rows.shape[1])
    on_perf_counter = rows.copy()
    on_perf_counter[:, 0] += t0
    for k in range(0, len(rows), 10):  # as the controller's progress sends them
        tf.append(on_perf_counter[k:k + 10])
    assert tf.rows == len(rows)
    resumes = tuple(s + 5.0 for s in stops_s)
    status = SimpleNamespace(t0_s=t0, stops=tuple((s, "stale") for s in stops_s),
                             resumes_s=resumes)
    dm = dead_man_check(cell, status, [ControllerRun("leader", 1, 0.0, trace=tf)])
    whole = stop_figures(cell, cell.leader_robot(), rows,
                         [StopEvent(s, "stale") for s in stops_s], list(resumes))
    w = worst(whole)
    assert dm.stops == dm.judged == len(whole) == 3
    assert dm.worst_distance_m == pytest.approx(w["worst_distance_m"], rel=1e-12)
    assert dm.braking_bound_m == pytest.approx(w["braking_bound_m"], rel=1e-12)
    assert dm.worst_distance_m > 0 and dm.beyond == [f.to_dict() for f in whole
                                                      if not f.within_bound]
