"""The dead-man judged on the cell side over a bad link, without sockets: set-points through a
scripted link (delay, jitter, cut, a burst of loss, a freeze, reordering, duplicates, a station
clock 5 s off) into the remote input and the dead-man, cycle by cycle; and the clock estimate."""

from __future__ import annotations

import types

import numpy as np
import pytest

pytest.importorskip("jsonschema")

from stereotrack.cell.dead_man import DeadMan  # noqa: E402
from stereotrack.remote.clock import ClockOffsetEstimator  # noqa: E402
from stereotrack.remote.codec import SetPoint, StationView, encode  # noqa: E402
from stereotrack.remote.remote_input import RemoteOperatorInput  # noqa: E402

CELL = "paper-lab"
T = 0.004
PERIOD = 0.02
TIMEOUT = 0.2
DELAY = 0.15
JITTER = 0.02


def run_link(duration_s=8.0, *, offset_s=5.0, cut=None, freeze=None, loss_window=None,
             reorder=False, duplicate=0.0, seed=0):
    """Station sends every 20 ms (its clock = cell clock + offset_s); returns per-cycle rows
    (t, following, handed seq, age of the followed set-point) and the remote input."""
    rng = np.random.default_rng(seed)
    arrivals = []  # (t_arrival cell clock, payload, t_send cell clock)
    t_prev = 0.0  # the link keeps the order (as the emulator does unless told to reorder)
    n = int(duration_s / PERIOD)
    for k in range(n):
        t_true = k * PERIOD
        seq = k + 1
        sp = SetPoint(CELL, seq, t_true + offset_s, (0.2, 0.0, 0.0), True,
                      StationView(offset_s + DELAY - JITTER, 5.0, 0.0, None))
        t_arr = t_true + DELAY + rng.uniform(-JITTER, JITTER)
        if cut and cut[0] <= t_true < cut[0] + cut[1]:
            continue
        if loss_window and loss_window[0] <= t_true < loss_window[1] and rng.random() < 0.3:
            continue
        if freeze and freeze[0] <= t_true < freeze[0] + freeze[1]:
            t_arr = freeze[0] + freeze[1] + DELAY
        t_arr = t_prev = max(t_arr, t_prev)
        arrivals.append((t_arr, encode(sp), t_true))
        if duplicate and rng.random() < duplicate:
            arrivals.append((t_arr + 0.001, encode(sp), t_true))
    arrivals.sort(key=lambda a: a[0])
    if reorder:  # swap every 5th pair of neighbours
        for i in range(0, len(arrivals) - 1, 5):
            a, b = arrivals[i], arrivals[i + 1]
            arrivals[i], arrivals[i + 1] = (b[0], a[1], a[2]), (a[0], b[1], b[2])
            arrivals[i], arrivals[i + 1] = arrivals[i + 1], arrivals[i]
    remote = RemoteOperatorInput(CELL, TIMEOUT)
    dm = DeadMan(TIMEOUT, 0.5, 2.0, T)
    remote.attach(types.SimpleNamespace(t0_s=0.0, dead_man=dm))
    rows = []
    i = 0
    for c in range(int(duration_s / T)):
        t = c * T
        while i < len(arrivals) and arrivals[i][0] <= t:
            remote.receive(arrivals[i][1], arrivals[i][0])
            i += 1
        s = remote.sample(t)
        v = dm.update(s, t)
        seq = remote.handed_seq  # the station's sequence number, sent at (seq - 1) PERIOD
        age = t - (seq - 1) * PERIOD if seq else np.nan
        rows.append((t, v is not None, seq, age))
    return np.array(rows), remote, dm


def test_clock_offset_and_delay_from_the_transits():
    est = ClockOffsetEstimator(window_s=10.0)
    rng = np.random.default_rng(1)
    c, d = -5.0, 0.15  # receiver clock = sender clock + c
    for k in range(200):
        t_send = k * 0.02
        est.add(t_send, t_send + c + d + rng.uniform(0, 0.04))
    assert est.transit_min_s == pytest.approx(c + d, abs=1e-3)
    assert est.offset_s == pytest.approx(c + d, abs=1e-3)  # no reverse minimum yet: d taken 0
    assert est.one_way_delay_s is None
    est.set_reverse(-c + d)
    assert est.offset_s == pytest.approx(c, abs=1e-3)
    assert est.one_way_delay_s == pytest.approx(d, abs=1e-3)
    # a path that got slower is followed once the window has passed
    for k in range(200, 1000):
        t_send = k * 0.02
        est.add(t_send, t_send + c + 0.3)
    assert est.transit_min_s == pytest.approx(c + 0.3)


def test_a_station_clock_5_s_off_is_no_stop_and_ages_are_over_the_fastest_delivery():
    rows, remote, dm = run_link(offset_s=5.0)
    following = rows[:, 1].astype(bool)
    t_first = rows[following, 0][0]
    assert t_first == pytest.approx(DELAY, abs=JITTER + 2 * T)
    assert following[rows[:, 0] > t_first].all()
    assert dm.stops == [] and sum(remote.dropped.values()) == 0
    assert remote.estimator.offset_s == pytest.approx(-5.0, abs=0.03)
    assert remote.estimator.one_way_delay_s == pytest.approx(DELAY, abs=0.03)


def test_a_cut_link_stops_within_the_timeout_and_follows_again_after():
    rows, remote, dm = run_link(cut=(3.0, 2.0))
    t, following = rows[:, 0], rows[:, 1].astype(bool)
    assert [s.reason for s in dm.stops] == ["stale"]
    t_stop = dm.stops[0].t_s
    last_arrival = 3.0 - PERIOD + DELAY
    assert last_arrival + TIMEOUT - 2 * JITTER - T <= t_stop <= last_arrival + TIMEOUT + JITTER + T
    assert not following[(t > t_stop) & (t < 5.0 + DELAY - JITTER)].any()
    assert following[t > 5.0 + DELAY + JITTER + T].all()
    # every set-point followed was fresh: never older than delay + jitter + timeout
    assert np.nanmax(rows[following, 3]) <= DELAY + JITTER + TIMEOUT + T


def test_a_burst_of_30_percent_loss_is_no_stop_and_nothing_replays():
    rows, remote, dm = run_link(loss_window=(2.0, 4.0), seed=3)
    assert dm.stops == []
    seqs = rows[:, 2]
    assert np.all(np.diff(seqs) >= 0)
    assert remote.received < 0.95 * int(8.0 / PERIOD)


def test_a_2_s_freeze_stops_the_leader_and_its_flood_is_dropped_as_stale():
    rows, remote, dm = run_link(freeze=(3.0, 2.0))
    t, following = rows[:, 0], rows[:, 1].astype(bool)
    assert [s.reason for s in dm.stops] == ["stale"]
    assert 3.0 + DELAY + TIMEOUT - 3 * JITTER <= dm.stops[0].t_s <= 3.0 + DELAY + TIMEOUT + JITTER
    # the held set-points (2 s of them) arrive together at the thaw: all but the last timeout's
    # worth too late, and none of them followed (the newest of the flood is)
    assert remote.dropped["stale"] >= int((2.0 - TIMEOUT) / PERIOD) - 2
    assert np.nanmax(rows[following, 3]) <= DELAY + JITTER + TIMEOUT + T
    assert following[t > 5.0 + 2 * DELAY + JITTER].all()


def test_reordered_and_duplicated_set_points_are_dropped_out_of_sequence_never_followed():
    rows, remote, dm = run_link(reorder=True, duplicate=0.1, seed=5)
    assert dm.stops == []
    assert remote.dropped["out_of_sequence"] > 50
    handed = rows[:, 2]
    assert np.all(np.diff(handed) >= 0)  # the set-point followed never goes back
    assert remote.accepted + sum(remote.dropped.values()) == remote.received


def test_malformed_and_foreign_set_points_are_counted_and_change_nothing():
    remote = RemoteOperatorInput(CELL, TIMEOUT)
    good = SetPoint(CELL, 1, 0.0, (0.1, 0.0, 0.0), True)
    assert remote.receive(encode(good), 0.15) is None
    bad = [b"garbage", b"{}", encode(SetPoint("other", 2, 0.0, (0.1, 0, 0), True)),
           b'{"schema": "stereotrack.remote.setpoint/1", "cell": "paper-lab", "seq": 3}']
    kinds = [remote.receive(p, 0.16) for p in bad]
    assert kinds == ["malformed", "foreign", "foreign", "malformed"]
    assert remote.dropped == {"malformed": 2, "foreign": 2, "stale": 0, "out_of_sequence": 0}
    s = remote.sample(0.17)
    assert s.seq == 1 and remote.sample(0.18) is None


def test_a_restarted_station_is_a_new_stream_after_a_silence_never_a_replay():
    remote = RemoteOperatorInput(CELL, TIMEOUT)
    dm = DeadMan(TIMEOUT, 0.5, 2.0, T)
    remote.attach(types.SimpleNamespace(t0_s=0.0, dead_man=dm))
    for k in range(1, 51):  # the first station: seq 1..50, then it dies
        remote.receive(encode(SetPoint(CELL, k, k * PERIOD, (0.1, 0, 0), True)), k * PERIOD + 0.1)
        assert dm.update(remote.sample(k * PERIOD + 0.1), k * PERIOD + 0.1) is not None
    # a late duplicate within the silence: out of sequence
    assert remote.receive(encode(SetPoint(CELL, 10, 0.2, (0.1, 0, 0), True)), 1.2) == \
        "out_of_sequence"
    assert dm.update(remote.sample(1.4), 1.4) is None  # stale: stopped
    # an old one after the silence is a new stream's first, but stale: not followed
    assert remote.receive(encode(SetPoint(CELL, 20, 0.4, (0.1, 0, 0), True)), 3.0) == "stale"
    # the restarted station (seq from 1, another clock): followed again
    t = 3.5
    for k in range(1, 20):
        t += PERIOD
        remote.receive(encode(SetPoint(CELL, k, 100.0 + t, (0.1, 0, 0), True)), t + 0.1)
        v = dm.update(remote.sample(t + 0.1), t + 0.1)
    assert v is not None and remote.restarts >= 1 and [s.reason for s in dm.stops] == ["stale"]
