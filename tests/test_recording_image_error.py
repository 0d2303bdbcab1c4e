"""The pointing error the follower's picture shows, recorded beside the kinematic one: the
session tap takes an image target's newest picture once (on the cycle that took it), the cycle
message carries it, a simulation with ``--target vision`` records it at its captures and
``inspect`` gives its max / RMS."""

from __future__ import annotations

import json
import math
from types import SimpleNamespace

import numpy as np

from stereotrack.cli.main import main
from stereotrack.recording.cycle_record import CycleLayout
from stereotrack.recording.ring import SharedRing
from stereotrack.recording.taps import SessionTap
from stereotrack.rsi.pc.safety import Clamp
from stereotrack.rsi.pc.session_types import CycleRecord
from stereotrack.rsi.pc.watchdog import WatchdogState


def _session(source):
    return SimpleNamespace(
        last=None, source=source, target_used=None,
        stats=SimpleNamespace(answered=0, reply_last_ns=0, handler_last_ns=0),
        link=SimpleNamespace(delay_last=0, lost=0))


def test_the_tap_takes_each_picture_once():
    layout = CycleLayout(6)
    ring = SharedRing(8, layout.width)
    try:
        source = SimpleNamespace(image_status=(0, math.nan))
        session = _session(source)
        tap = SessionTap(ring, layout, target=True)
        q = (0.0,) * 6
        for k, status in enumerate([(0, math.nan), (1, 0.01), (1, 0.01), (2, math.nan),
                                    (3, 0.02)]):
            source.image_status = status
            session.last = CycleRecord(0.004 * k, k, q, q, Clamp.NONE, WatchdogState.FRESH,
                                       0.005)
            tap(session)
        rows = ring.drain()
        image = rows[:, layout.IMAGE_ERROR]
        assert rows.shape == (5, layout.width)
        assert np.isnan(image[[0, 2, 3]]).all() and list(image[[1, 4]]) == [0.01, 0.02]
        assert (rows[:, layout.ERROR] == 0.005).all()  # the kinematic one, every cycle
        m = layout.cycle_message(rows[1].tolist())
        assert m["image_pointing_error_deg"] == math.degrees(0.01)
        assert layout.cycle_message(rows[0].tolist())["image_pointing_error_deg"] is None
    finally:
        ring.close()


def test_a_vision_simulation_records_the_pictures_error(tmp_path, capsys):
    path = tmp_path / "vision.mcap"
    assert main(["simulate", "--scenario", "tracking", "--target", "vision", "--duration-s",
                 "1.0", "--json", "--record", str(path)]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert main(["inspect", str(path), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    image = out["image_pointing_error_deg"]
    assert 0 < image["rms"] <= image["max"] < 2.0
    assert out["pointing_error_deg"]["max"] is not None  # the kinematic one beside it
    from stereotrack.recording import read_recording

    trace = read_recording(path).trace("follower")
    recorded = np.isfinite(trace.image_pointing_error_deg)
    # one per capture (every third 12 ms cycle), none between
    assert summary["vision_frames"] - 1 <= recorded.sum() <= summary["vision_frames"]
    assert recorded.sum() < 0.5 * recorded.size
