"""The whole chain on loopback through the link emulator: the station's scripted set-points in,
the simulated cell's leader moving, status, state and image back; under one run, a cut, a 2 s
freeze and a burst of 30 % loss, duplicates, a station clock 5 s off, and malformed and foreign
set-points; every dead-man stop within its braking bound. With the link's security on (mutual
TLS over QUIC datagrams and access control: the demo's default) and off (``--insecure``).

The safety figures are asserted alike. The flow is not: QUIC's congestion control takes the
cut and the freeze for congestion (its window at the minimum, its round-trip estimate inflated
by the 2 s freeze, the sender paced down) and lets set-points through again only slowly, so
that over QUIC fewer set-points reach the leader in this run, the cut and the freeze may run
into one stop, and the images come later. (The long runs are the CLI's: ``stereotrack station
--demo``.)"""

from __future__ import annotations

import importlib.util

import pytest

pytestmark = pytest.mark.skipif(
    any(importlib.util.find_spec(m) is None for m in ("zenoh", "jsonschema", "cryptography")),
    reason="the remote extra is not installed")

DELAY_MS = 100.0
JITTER_MS = 10.0


@pytest.mark.parametrize("secure", [True, False], ids=["secure", "insecure"])
def test_the_chain_through_a_bad_link(secure):
    from stereotrack.cell import load_cell_file
    from stereotrack.remote.demo import DemoOptions, run_demo

    opts = DemoOptions(delay_ms=DELAY_MS, jitter_ms=JITTER_MS, loss=0.03, cut=(2.0, 1.0),
                       freeze=(4.0, 2.0), loss_windows=((6.5, 1.0, 0.3),), duplicate=0.02,
                       duration_s=8.0, station_clock_offset_s=5.0, local=False,
                       bad_messages=5, seed=1, secure=secure)
    d = run_demo(load_cell_file(None), opts).to_dict()
    sp = d["setpoints"]
    assert d["secure"] == secure
    assert d["cell"]["peers"] == (
        {"admitted": 1, "refused": 0, "unauthenticated": 0, "handshakes_refused": {}} if secure
        else {"admitted": 0, "refused": 0, "unauthenticated": 1, "handshakes_refused": None})
    # operator input in, leader motion out
    assert sp["applied"] > (30 if secure else 100) and d["cell"]["leader_travel_m"] > 0.2, {
        k: d[k] for k in ("setpoints", "dropped_messages", "cell", "relay", "dead_man")}
    lat = d["command_latency_ms"]
    assert DELAY_MS - JITTER_MS <= lat["p50"] <= DELAY_MS + JITTER_MS + 40.0
    # the station's own estimate (offset 5 s taken out from the messages alone) agrees
    est = d["station_estimates"]["command_latency_ms"]
    assert abs(est["p50"] - lat["p50"]) < 20.0
    # image and status back (how many in the 8 s depends on the machine's load: some came)
    assert d["image_fps"] > 0.0 and d["cell"]["images_sent"] >= 3, d["cell"]
    assert DELAY_MS - JITTER_MS <= d["image_age_ms"]["p50"] <= DELAY_MS + (500.0 if secure
                                                                           else 150.0)
    # the cut and the freeze stop the leader, each within its braking bound
    dm = d["dead_man"]
    reasons = [s["reason"] for s in dm["each"]]
    assert dm["stops"] >= (1 if secure else 2) and set(reasons) == {"stale"}, dm
    assert dm["all_within_bound"], dm["each"]
    # the freeze's flood is stale; the duplicated datagrams Zenoh's transport drops itself
    # (its sequence numbers; ours are the unit tests'); bad messages counted
    cell = d["dropped_messages"]["cell"]
    assert cell["stale"] > (20 if secure else 50)  # QUIC's congestion control paces the flood
    up = d["relay"]["delivered"]["up"]
    assert d["relay"]["duplicated"]["up"] > 0 or up < 300, d["relay"]  # 2 %: >= 1 of 300 at 99.8 %
    assert sp["applied"] <= sp["accepted"] <= sp["received"]
    assert 1 <= cell["malformed"] <= 5 and 1 <= cell["foreign"] <= 5
    # the follower kept pointing throughout
    assert d["pointing_error_deg"]["max"] < 0.5
    assert d["cell"]["faults"] == []
