"""The camera's video in a recording: each eye's H.264 decodes with PyAV and every frame's pixel
stamp reads back in order, with no gap but the counted drops, and its capture time equal to the
message's log time; the calibration and the transforms Foxglove needs to place the picture, in
the field layout foxglove-sdk's messages take; through the recorder's process and its pipe, as a
cell records; bad input refused and counted, never raised."""

from __future__ import annotations

import base64
import math
import time

import numpy as np
import pytest

from stereotrack.recording import read_recording
from stereotrack.recording.cycle_record import CycleLayout
from stereotrack.recording.video_calibration import eyes_from_intrinsics
from stereotrack.recording.video_recording import VideoRecording
from stereotrack.recording.writer import RecorderOptions, RecordingWriter, StreamSpec
from stereotrack.video import read_stamp
from stereotrack.video.synthetic_source import SyntheticSource

av = pytest.importorskip("av")
pytest.importorskip("mcap")

OFFSET_NS = 10 ** 18
SIZE = (320, 240)


def _eyes(size=SIZE, eyes=2):
    from stereotrack.calibration.marker import CameraIntrinsics

    return eyes_from_intrinsics(CameraIntrinsics(), size, eyes, baseline_m=0.065)


def _follower():
    from stereotrack.sim import paper_cell

    return paper_cell().follower


def decode(rec, eye: str) -> list[tuple[int, tuple[int, float] | None, bool]]:
    """Each message of the eye's video topic: (log time, stamp read back, key frame)."""
    dec = av.CodecContext.create("h264", "r")
    out = []
    for t_ns, m in rec.messages[f"/follower/camera/{eye}/video"]:
        assert m["format"] == "h264" and m["frame_id"] == f"follower/camera/{eye}"
        data = base64.b64decode(m["data"])
        assert data.startswith(b"\x00\x00\x00\x01")  # Annex B
        key = any(nal & 0x1F == 5 for nal in _nal_types(data))
        pics = dec.decode(av.Packet(data))
        assert len(pics) == 1  # one frame per message, none held back (no B-frames)
        out.append((t_ns, read_stamp(pics[0].to_ndarray(format="rgb24")), key))
    return out


def _nal_types(data: bytes) -> list[int]:
    parts = data.split(b"\x00\x00\x01")
    return [p[0] for p in parts[1:] if p]


def write_run(path, n_frames, fps=30.0, split_s=0.0, eyes=2):
    """A follower's 4 ms cycles and ``n_frames`` of the test pattern, written in time order as
    the writer drains them."""
    robot = _follower()
    L = CycleLayout(robot.n_joints)
    spec = StreamSpec("follower", robot.n_joints, None, robot.model, robot.T_world_base.copy(),
                      target=False, rsi=False, camera_frame=str(
                          robot.model.frames[robot._frame_id].name))
    writer = RecordingWriter(path, (spec,), RecorderOptions(chunk_bytes=64 * 1024,
                                                            split_s=split_s), OFFSET_NS)
    video = VideoRecording(writer.video.receive, _eyes(eyes=eyes), fps, threaded=False)
    pattern = SyntheticSource(SIZE, eyes, stamp_both=True)
    t_end = (n_frames + 2) / fps
    t = np.arange(0.0, t_end, 0.004)
    rows = np.full((t.size, L.width), np.nan)
    rows[:, L.T_S], rows[:, L.IPOC] = t, np.arange(t.size)
    rows[:, L.Q_MEASURED] = np.linspace(0.0, 0.5, t.size)[:, None] * np.ones(robot.n_joints)
    frames = [pattern.frame(k + 1, 0.01 + k / fps) for k in range(n_frames)]
    k = 0
    for a in range(0, t.size, 12):  # 48 ms of cycles per drain
        writer.take("follower", rows[a:a + 12])
        while k < len(frames) and frames[k].t_capture_s <= t[min(a + 11, t.size - 1)]:
            video.add(frames[k])
            k += 1
        writer.drain()
    stats = video.close()
    return writer.close(), stats, frames, rows


def test_every_frame_of_each_eye_decodes_in_order_at_its_capture_time(tmp_path):
    path = tmp_path / "video.mcap"
    report, stats, frames, rows = write_run(path, 60)
    rec = read_recording(path)
    assert rec.complete and stats.frames == 60 and stats.dropped == 0
    for eye in ("left", "right"):
        got = decode(rec, eye)
        assert [s[0] for _, s, _ in got] == list(range(1, 61))
        for (t_ns, (seq, t_s), _), f in zip(got, frames, strict=True):
            assert seq == f.seq
            assert abs(t_s - f.t_capture_s) < 1e-6  # the stamp: the frame's capture time
            assert t_ns == OFFSET_NS + round(f.t_capture_s * 1e9)  # = its log time
        assert [k for k, (_, _, key) in enumerate(got) if key] == [0, 30]  # 1 s key frames
    status = rec.messages["/follower/camera/status"][-1][1]
    assert status["frames"] == 60 and status["dropped"] == 0 and status["key_frames"] == 2


def test_calibration_and_transforms_place_the_picture(tmp_path):
    path = tmp_path / "video.mcap"
    _, _, frames, rows = write_run(path, 45)
    rec = read_recording(path)
    cal = {e: [m for _, m in rec.messages[f"/follower/camera/{e}/calibration"]]
           for e in ("left", "right")}
    assert len(cal["left"]) == 2  # at the start and a second later
    left, right = cal["left"][0], cal["right"][0]
    eyes = _eyes()
    assert (left["width"], left["height"]) == SIZE and left["distortion_model"] == "plumb_bob"
    assert left["K"] == [eyes[0].fx_px, 0, eyes[0].cx_px, 0, eyes[0].fy_px, eyes[0].cy_px, 0, 0, 1]
    assert left["P"][3] == 0.0 and right["P"][3] == pytest.approx(-eyes[1].fx_px * 0.065)
    tf = [m["transforms"] for _, m in rec.messages["/follower/camera/tf"]]
    static = [t for ts in tf for t in ts if t["parent_frame_id"] == "follower/camera"]
    assert {t["child_frame_id"] for t in static} == {"follower/camera/left",
                                                     "follower/camera/right"}
    moving = [(t_ns, ts[0]) for t_ns, m in rec.messages["/follower/camera/tf"]
              for ts in [m["transforms"]] if ts[0]["parent_frame_id"] == "world"]
    assert len(moving) == 45
    # the camera's pose at a frame's capture time: the robot's own, at the joints interpolated
    robot = _follower()
    L = CycleLayout(robot.n_joints)
    k = 20
    q = np.array([np.interp(frames[k].t_capture_s, rows[:, L.T_S], rows[:, L.Q_MEASURED][:, j])
                  for j in range(robot.n_joints)])
    x, _ = robot.camera_pose(q)
    p = moving[k][1]["translation"]
    assert np.allclose([p["x"], p["y"], p["z"]], x, atol=1e-9)
    assert moving[k][0] == OFFSET_NS + round(frames[k].t_capture_s * 1e9)


def test_the_messages_fit_foxglove_sdk(tmp_path):
    messages = pytest.importorskip("foxglove.messages")
    path = tmp_path / "video.mcap"
    write_run(path, 3)
    rec = read_recording(path)

    def ts(m):
        return messages.Timestamp(sec=m["sec"], nsec=m["nsec"])

    video = rec.messages["/follower/camera/left/video"][0][1]
    messages.CompressedVideo(timestamp=ts(video["timestamp"]), frame_id=video["frame_id"],
                             data=base64.b64decode(video["data"]), format=video["format"])
    cal = rec.messages["/follower/camera/right/calibration"][0][1]
    messages.CameraCalibration(**{**cal, "timestamp": ts(cal["timestamp"])})
    for _, m in rec.messages["/follower/camera/tf"][:3]:
        for t in m["transforms"]:
            messages.FrameTransform(
                timestamp=ts(t["timestamp"]), parent_frame_id=t["parent_frame_id"],
                child_frame_id=t["child_frame_id"],
                translation=messages.Vector3(**t["translation"]),
                rotation=messages.Quaternion(**t["rotation"]))
    assert rec.schemas["/follower/camera/left/video"] == ("foxglove.CompressedVideo",
                                                          "jsonschema")


def test_presented_frame_reports_are_the_latency_topic(tmp_path):
    writer = RecordingWriter(tmp_path / "lat.mcap", (), RecorderOptions(), OFFSET_NS)
    video = VideoRecording(writer.video.receive, _eyes(), 30.0, threaded=False)
    reports = [(k, 1.0 + k / 30, 1.0 + k / 30 + 0.05 + 0.001 * k, 50.0 + k) for k in range(1, 11)]
    for r in reports:
        assert video.add_presented(*r)
    assert not video.add_presented(11, 2.0, math.nan, 5.0)  # refused, counted
    assert not video.add_presented(-1, 2.0, 2.1, 5.0)
    stats = video.close()
    writer.close()
    assert stats.presented == 10 and sum(stats.rejected.values()) == 2
    got = read_recording(tmp_path / "lat.mcap").messages["/follower/camera/latency"]
    assert [(m["seq"], m["t_capture_s"], m["t_presented_s"], m["latency_ms"])
            for _, m in got] == reports
    assert [t for t, _ in got] == [OFFSET_NS + round(r[2] * 1e9) for r in reports]


def test_bad_frames_are_refused_and_counted_not_raised(tmp_path, caplog):
    from types import SimpleNamespace

    from stereotrack.errors import InvalidInputError
    from stereotrack.video import VideoFrame

    writer = RecordingWriter(tmp_path / "bad.mcap", (), RecorderOptions(), OFFSET_NS)
    video = VideoRecording(writer.video.receive, _eyes(), 30.0, threaded=False)
    good = SyntheticSource(SIZE).frame(1, 1.0)
    assert video.add(good)
    assert not video.add(SyntheticSource((640, 480)).frame(2, 1.1))  # not the calibration's size
    assert not video.add(SyntheticSource(SIZE, eyes=1).frame(3, 1.2))  # one eye of two
    assert not video.add(SyntheticSource(SIZE).frame(4, 0.5))  # before the last frame
    with pytest.raises(InvalidInputError):  # a source cannot make a frame without a time
        VideoFrame(5, math.nan, good.eyes)
    assert not video.add(SimpleNamespace(seq=5, t_capture_s=math.nan, eyes=good.eyes,
                                         size_px=SIZE))
    assert video.add(SyntheticSource(SIZE).frame(6, 1.3))
    stats = video.close()
    writer.close()
    assert stats.frames == 2 and sum(stats.rejected.values()) == 4 and len(stats.rejected) == 4
    assert "not the calibration's 2 of 320x240" in caplog.text
    rec = read_recording(tmp_path / "bad.mcap")
    assert [s[0] for _, s, _ in decode(rec, "left")] == [1, 6]
    assert rec.messages["/follower/camera/status"][-1][1]["rejected"] == 4


def test_a_cell_records_the_video_through_the_writer_process_and_drops_are_counted(tmp_path):
    from recording_loop import run_cell_in_process

    from stereotrack.recording import Recorder

    path = tmp_path / "cell.mcap"
    with Recorder(path, options=RecorderOptions(poll_s=0.01)) as rec:
        _, own = run_cell_in_process(rec, 400)
        t = [c.t_s for c, _, _ in own["follower"]]
        video = rec.add_video(_eyes(), 30.0, queue_frames=2)
        pattern = SyntheticSource(SIZE, stamp_both=True)
        frames = [pattern.frame(k + 1, t[0] + 0.01 + k / 30.0)
                  for k in range(int((t[-1] - t[0]) * 30) - 1)]
        offered = 0
        for f in frames:  # as fast as the loop can: the queue of 2 overflows
            offered += 1
            video.add(f)
        deadline = time.monotonic() + 120.0
        while video.stats.frames + video.stats.dropped < offered:  # all taken or dropped
            assert time.monotonic() < deadline, video.stats
            time.sleep(0.01)
    stats = rec.video_stats
    assert stats.frames + stats.dropped == offered and stats.frames >= 2
    got = read_recording(path)
    for eye in ("left", "right"):
        seqs = [s[0] for _, s, _ in decode(got, eye)]
        assert seqs == sorted(seqs) and len(seqs) == stats.frames
        assert offered - len(seqs) == stats.dropped  # no gap but the counted drops
    assert got.messages["/follower/camera/status"][-1][1]["dropped"] == stats.dropped
    moving = [m for _, m in got.messages["/follower/camera/tf"]
              if m["transforms"][0]["parent_frame_id"] == "world"]
    assert len(moving) == stats.frames
