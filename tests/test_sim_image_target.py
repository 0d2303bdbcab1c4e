"""The simulator with the follower's target from its camera: vision alone, fused with the
leader's joints and commanded motion; a base 2 cm / 2 deg off; the marker covered 1 s; bad
input."""

from __future__ import annotations

import numpy as np
import pytest

from stereotrack.errors import InvalidInputError, UnknownNameError
from stereotrack.estimation import FusedStatus
from stereotrack.sim import SimConfig, simulate, summarize
from stereotrack.sim.image_target_run import STATUS_CODES

REPORT = dict(scenario="tracking", delay_s=0.036, noise_m=0.0005)


def _run(**kw):
    r = simulate(SimConfig(**{**REPORT, **kw}))
    return r, summarize(r)


def test_base_2cm_2deg_off_biases_the_joints_not_the_fused_target() -> None:
    """The leader's base believed 20 mm along x and 2 deg about z off: the joints alone
    (Kalman) point a degree or more off; fused with the images, within 0.3 deg after the
    first second (the base error learnt), and the picture agrees with the kinematics."""
    kw = dict(duration_s=3.0, leader_base_error=(20.0, 2.0))
    _, joints = _run(target="leader", estimator="kalman", **kw)
    r, fused = _run(target="fused", **kw)
    assert joints.max_error_deg_after_settle > 1.0
    assert fused.max_error_deg_after_settle < 0.3
    assert fused.image_rms_error_deg_after_settle == pytest.approx(
        fused.rms_error_deg_after_settle, abs=0.05)
    # the estimate is the correction from the believed base to the true one: -20 mm, -2 deg
    assert r.image.base_error_m[0] == pytest.approx(-0.02, abs=0.01)
    assert np.degrees(r.image.base_error_rad[2]) == pytest.approx(-2.0, abs=0.5)
    assert fused.vision_accepted >= fused.vision_frames - 2


def test_marker_covered_1s_vision_holds_and_reacquires_fused_stays() -> None:
    """The marker covered from 1.0 s to 2.0 s. Images alone: the estimate coasts, then holds,
    then tracks again within 0.2 s of the cover's end; fused: the joints carry it (no
    coasting), its error in the gap as before it."""
    kw = dict(duration_s=3.2, marker_covered_s=(1.0, 2.0))
    r, vision = _run(target="vision", **kw)
    t = r.t_s[:-1]
    st = r.image.estimate_status
    assert vision.coasting_s > 0.1 and vision.holding_s > 0.3
    back = t[(t > 2.0) & (st == STATUS_CODES[FusedStatus.TRACKING])]
    assert back[0] - 2.0 < 0.2
    assert np.all(st[(t > 2.5)] == STATUS_CODES[FusedStatus.TRACKING])
    r, fused = _run(target="fused", **kw)
    assert fused.coasting_s == 0.0 and fused.holding_s == 0.0
    deg = np.degrees(r.angle_error_rad)
    gap = (r.t_s > 1.0) & (r.t_s < 2.0)
    assert deg[gap].max() < 0.3
    assert np.all(np.isnan(r.image.image_error_rad[gap]))


def test_bad_input() -> None:
    with pytest.raises(UnknownNameError):
        SimConfig(target="radar")
    with pytest.raises(InvalidInputError):
        simulate(SimConfig(scenario="static", target="vision", duration_s=0.1))
    with pytest.raises(InvalidInputError):
        simulate(SimConfig(scenario="tracking", target="fused", avoid=True, duration_s=0.1))
    with pytest.raises(InvalidInputError):
        SimConfig(target="fused", camera_period_s=0.0)
    with pytest.raises(InvalidInputError):
        simulate(SimConfig(scenario="tracking", target="leader", duration_s=0.1,
                           leader_base_error=(float("nan"), 0.0)))


def test_leader_data_cut_the_images_carry_the_fused_target() -> None:
    """The leader's joints and commands cut from 1.0 s to 2.5 s: the fused estimate keeps
    tracking on the images (no coasting), the error stays that of the images alone."""
    r, s = _run(target="fused", duration_s=3.0, leader_data_cut_s=(1.0, 2.5))
    assert s.coasting_s == 0.0 and s.holding_s == 0.0
    deg = np.degrees(r.angle_error_rad)
    assert deg[(r.t_s > 1.0) & (r.t_s < 2.5)].max() < 0.6


def test_cli_json_keeps_its_names_for_each_target(capsys) -> None:
    import json

    from stereotrack.cli import main

    assert main(["simulate", "--scenario", "tracking", "--target", "fused", "--duration-s",
                 "1.5", "--leader-base-error", "20", "2", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["target"] == "fused" and d["max_error_deg_after_settle"] < 1.0
    assert d["rms_error_deg_after_settle"] is not None
    assert d["image_max_error_deg_after_settle"] is not None and d["vision_accepted"] > 0
    # capture to the first target that includes it, on simulated time: the drawn 40-80 ms
    # rounded up to the 12 ms cycle
    assert d["vision_latency_clock"] == "simulated" and d["vision_rejected"] >= 0
    assert 40.0 <= d["vision_latency_median_ms"] <= d["vision_latency_p99_ms"] <= 80.0 + 12.0
