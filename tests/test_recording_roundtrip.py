"""Round trips: what a run recorded, read back with the ``mcap`` library's own reader schema by
schema, equals the run's own values; the replay recomputes the run's summary."""

from __future__ import annotations

import base64
import io
import json
import logging
import math

import numpy as np
import pytest
from mcap.reader import make_reader
from recording_loop import deg, run_cell_in_process

from stereotrack.recording import (
    Recorder,
    RecorderOptions,
    check_replay,
    read_recording,
    run_metadata,
)
from stereotrack.recording.schemas import SCHEMAS
from stereotrack.recording.transforms import LinkTransforms

CYCLES = 300


@pytest.fixture(scope="module")
def cell_run(tmp_path_factory):
    path = tmp_path_factory.mktemp("rec") / "cell.mcap"
    with Recorder(path, metadata=run_metadata("test", {"cycles": CYCLES}),
                  options=RecorderOptions(tf_rate_hz=25.0)) as rec:
        server, own = run_cell_in_process(rec, CYCLES)
        logging.getLogger("stereotrack.test").warning("a warning from the run")
    return path, server, own, rec.report


def _by_topic(path):
    """Every message through mcap's seeking reader: topic -> [(schema, channel, log ns, obj)]."""
    out: dict[str, list] = {}
    with open(path, "rb") as f:
        reader = make_reader(f)
        assert reader.get_summary() is not None  # a finished file: summary and indexes
        for schema, channel, message in reader.iter_messages():
            out.setdefault(channel.topic, []).append(
                (schema, channel, message.log_time, json.loads(message.data)))
    return out


def test_every_cycle_of_both_robots_equals_the_runs_own(cell_run):
    path, server, own, report = cell_run
    topics = _by_topic(path)
    assert report.dropped == {"follower": 0, "leader": 0, "log": 0}
    for role in ("follower", "leader"):
        cycles = [m for *_, m in topics[f"/{role}/cycle"]]
        rsi = [m for *_, m in topics[f"/{role}/rsi"]]
        mine = own[role]
        assert len(cycles) == len(rsi) == len(mine) > 0.9 * CYCLES
        for m, t, (last, _used, ns) in zip(cycles, rsi, mine, strict=True):
            assert m["t_s"] == last.t_s and m["ipoc"] == last.ipoc == t["ipoc"]
            assert m["q_measured_rad"] == list(last.q_measured_rad)
            assert m["q_command_rad"] == list(last.q_command_rad)
            assert m["watchdog"] == last.watchdog.value
            assert m["pointing_error_deg"] == deg(last.angle_error_rad)
            assert set(m["clamps"]) == {f.name.lower() for f in type(last.clamped)
                                        if f and f in last.clamped}
            assert t["reply_latency_us"] == (None if ns is None else ns / 1e3)
            assert t["late"] == (ns is not None and ns > 2_000_000)
    follower_session = server.session
    assert [m["lost_total"] for *_, m in topics["/follower/rsi"]][-1] == \
        follower_session.link.lost


def test_the_target_and_the_log_and_the_metadata(cell_run):
    path, _server, own, _ = cell_run
    topics = _by_topic(path)
    targets = [m for *_, m in topics["/target"]]
    used = [u for _, u, _ in own["follower"] if u is not None]
    assert len(targets) == len(used) > 0
    for m, u in zip(targets, used, strict=True):
        assert m["p_estimated_world_m"] == list(np.asarray(u.p_m, dtype=float))
        if u.p_dot_m_s is not None:
            assert m["p_dot_estimated_world_m_s"] == list(np.asarray(u.p_dot_m_s, dtype=float))
    logs = [m for *_, m in topics["/log"]]
    assert any(m["message"] == "a warning from the run" and m["level"] == 3 for m in logs)
    rec = read_recording(path)
    assert rec.complete and rec.cut_reason is None
    assert json.loads(rec.metadata["config"]["json"]) == {"cycles": CYCLES}
    assert set(json.loads(rec.metadata["robots"]["leader"])) == {"name", "T_world_base"}
    assert rec.json_metadata("run_summary")["robots"]["follower"]["answered"] == \
        len(own["follower"])


def test_link_transforms_are_the_robots_forward_kinematics(cell_run):
    path, server, _own, _ = cell_run
    topics = _by_topic(path)
    tf = topics["/tf"]
    assert len(tf) > 10
    cycles = {m["t_s"]: m for *_, m in topics["/follower/cycle"]}
    robot = server.session.robot
    links = LinkTransforms("follower", robot.model, robot.T_world_base)
    schema, channel, log_ns, msg = tf[len(tf) // 2]
    assert schema.name == "foxglove.FrameTransforms" and schema.encoding == "jsonschema"
    assert channel.message_encoding == "json"
    stamp = msg["transforms"][0]["timestamp"]
    assert stamp["sec"] * 1_000_000_000 + stamp["nsec"] == log_ns
    # the follower's cycle at that time gives the same poses
    clock = int(read_recording(path).metadata["clock"]["clock_offset_ns"])
    t_s = (log_ns - clock) / 1e9
    q = min(cycles.values(), key=lambda m: abs(m["t_s"] - t_s))["q_measured_rad"]
    poses = links.poses(np.array(q))
    mine = {t["child_frame_id"]: t for t in msg["transforms"]
            if t["child_frame_id"].startswith("follower/")}
    assert set(mine) == {f"follower/{n}" for n in links.links}
    for name, T in poses.items():
        tr = mine[f"follower/{name}"]
        p = [tr["translation"][k] for k in "xyz"]
        np.testing.assert_allclose(p, T.translation, atol=1e-12)
        x, y, z, w = (tr["rotation"][k] for k in "xyzw")
        R = np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                      [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                      [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])
        np.testing.assert_allclose(R, T.rotation, atol=1e-9)


def test_every_message_fits_its_schema(cell_run):
    jsonschema = pytest.importorskip("jsonschema")
    path, *_ = cell_run
    for topic, msgs in _by_topic(path).items():
        schema = msgs[0][0]
        assert json.loads(schema.data) == SCHEMAS[schema.name], topic
        validator = jsonschema.Draft7Validator(SCHEMAS[schema.name])
        for *_, m in msgs[:: max(1, len(msgs) // 50)]:
            validator.validate(m)


def test_replay_reproduces_the_runs_summary(cell_run):
    path, *_ = cell_run
    checks = check_replay(read_recording(path))
    names = {c.name for c in checks}
    assert {"follower.answered", "follower.reply_latency.p99_us", "follower.late_replies",
            "follower.clamps", "leader.answered", "leader.reply_latency.max_us"} <= names
    assert all(c.agrees for c in checks), [c for c in checks if not c.agrees]


def test_a_simulator_run_round_trips_into_the_same_result(tmp_path):
    from stereotrack.recording.replay import rebuild_simulation
    from stereotrack.recording.simulation import write_simulation
    from stereotrack.sim import SimConfig, simulate, summarize

    result = simulate(SimConfig(scenario="tracking", duration_s=1.2, estimator="kalman",
                                delay_s=0.036, noise_m=5e-4))
    path = tmp_path / "sim.mcap"
    write_simulation(path, result, options=RecorderOptions(tf_rate_hz=10.0, image_rate_hz=1.0))
    rec = read_recording(path)
    again = rebuild_simulation(rec)
    for name in ("t_s", "q_rad", "q_dot_rad_s", "error", "status", "p_world_m",
                 "p_measured_world_m", "q_leader_rad", "speed_limit_rad_s"):
        np.testing.assert_array_equal(getattr(again, name), getattr(result, name), name)
    np.testing.assert_allclose(again.angle_error_rad, result.angle_error_rad, rtol=1e-14)
    np.testing.assert_array_equal(np.isnan(again.clearance_m), np.isnan(result.clearance_m))
    assert again.config == result.config
    checks = check_replay(rec)
    assert len(checks) == len(summarize(result).to_dict()) and all(c.agrees for c in checks)
    from PIL import Image

    images = [m for _, m in rec.messages["/follower/camera/image"]]
    assert len(images) == 2 and images[0]["format"] == "png"
    picture = Image.open(io.BytesIO(base64.b64decode(images[0]["data"])))
    assert picture.size == (320, 240)
    assert math.isclose(rec.trace("follower").t_s[-1], float(result.t_s[-1]))
