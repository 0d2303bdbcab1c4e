"""``stereotrack station --demo --video synthetic``: the video through the link emulator with
the link's security on (its signalling over mutual TLS and access control), received at the
station: the ``video`` figures, and the rest of the demo unchanged."""

from __future__ import annotations

import importlib.util

import pytest

pytestmark = pytest.mark.skipif(
    any(importlib.util.find_spec(m) is None for m in ("zenoh", "jsonschema", "cryptography",
                                                      "aiortc", "av", "cv2")),
    reason="the remote and video extras are not installed")


def test_the_demo_with_video_through_the_secure_link():
    from stereotrack.cell import load_cell_file
    from stereotrack.remote.demo import DemoOptions, run_demo

    opts = DemoOptions(delay_ms=50.0, jitter_ms=5.0, loss=0.01, duration_s=4.0, local=False,
                       video="synthetic", video_size=(320, 240), rate_kbit=8000.0, seed=2)
    d = run_demo(load_cell_file(None), opts).to_dict()
    v = d["video"]
    assert d["secure"] and d["link"]["rate_mbit_s"] == 8.0
    assert v["eyes"] == 2 and v["frames"] >= 10 and v["size_px"][1] > 0, v
    assert v["lost_frames"] <= v["frames"], v
    assert 50.0 <= v["latency_ms"]["p50"] <= v["latency_ms"]["p99"], v
    assert v["recovery_s"] is None and v["bitrate_mbit_s"] > 0
    assert v["cell"]["offers"] == 1 and v["cell"]["refused"] == 0
    assert v["media_relay"]["delivered"]["down"] > 10
    assert d["setpoints"]["applied"] > 0 and d["dead_man"]["all_within_bound"]
