"""The live video recorded in the video process: every frame the camera gives goes into the
recording (each eye H.264, decodable, its pixel stamps in order), the packets forwarded by the
cell process to the recorder's writer; the video process closes before the recorder, its last
packet first."""

from __future__ import annotations

import socket
import time

import pytest

from stereotrack.recording import read_recording
from stereotrack.recording.recorder import Recorder
from stereotrack.video.video_spec import VideoSpec

pytest.importorskip("aiortc")
av = pytest.importorskip("av")
pytest.importorskip("mcap")


def _wait_for(pred, what: str, timeout_s: float = 120.0) -> None:
    """Wait for a state (generous: a loaded machine), never a fixed time."""
    t_end = time.monotonic() + timeout_s
    while not pred():
        assert time.monotonic() < t_end, f"no {what} within {timeout_s:.0f} s"
        time.sleep(0.05)


def test_the_video_process_records_every_frame_into_the_cells_recording(tmp_path) -> None:
    from test_recording_video import decode

    from stereotrack.video.sender_process import VideoSenderProcess

    path = tmp_path / "video.mcap"
    rec = Recorder(path)
    rec.start()
    proc = VideoSenderProcess(VideoSpec("synthetic", (320, 240), eyes=2, fps=30.0)).start()
    try:
        proc.record_into(rec)
        _wait_for(lambda: ((proc.figures().get("recording") or {}).get("frames", 0) >= 30),
                  "30 recorded frames")
    finally:
        proc.close()
    stats = proc.figures()["recording"]
    report = rec.close()
    assert report is not None and proc.recording_lost == 0
    assert proc.recording_forwarded >= stats["frames"] >= 30
    r = read_recording(path)
    for eye in ("left", "right"):
        frames = decode(r, eye)  # each message one decoded picture
        assert len(frames) == stats["frames"]
        assert frames[0][2]  # a key frame first
        if eye == "left":  # the synthetic pattern stamps the left eye
            seqs = [stamp[0] for _, stamp, _ in frames if stamp is not None]
            assert len(seqs) == len(frames) and seqs == sorted(set(seqs))  # every one, in order
        assert len(r.messages[f"/follower/camera/{eye}/calibration"]) >= 1


def test_cell_run_remote_records_the_video_with_the_robots(tmp_path, capsys) -> None:
    """``cell run --remote --video synthetic --record``: no robot comes (the run fails on that),
    the video is in the file all the same, at the cell file's camera size."""
    from importlib import resources

    from interrupting import free_port

    from stereotrack.cli.main import main

    text = resources.files("stereotrack.cell").joinpath("cells/paper_lab.toml").read_text()
    for a, b in {'server_ip = "192.168.1.1"': 'server_ip = "127.0.0.1"',
                 "port = 49152": f"port = {free_port()}", "port = 49153": f"port = {free_port()}",
                 "width_px = 1920": "width_px = 320", "height_px = 1440": "height_px = 240",
                 "fx_px = 2058.7": "fx_px = 343.1", "fy_px = 2058.7": "fy_px = 343.1",
                 "cx_px = 959.5": "cx_px = 159.5", "cy_px = 719.5": "cy_px = 119.5"}.items():
        assert a in text
        text = text.replace(a, b)
    cell = tmp_path / "cell.toml"
    cell.write_text(text)
    path = tmp_path / "run.mcap"
    endpoint = f"tcp/127.0.0.1:{free_port(socket.SOCK_STREAM)}"
    rc = main(["cell", "run", str(cell), "--remote", endpoint,
               "--insecure", "--local", "--video", "synthetic", "--record", str(path),
               "--duration-s", "3"])
    err = capsys.readouterr().err
    assert rc == 1 and "no robot connected" in err.splitlines()[-1]
    r = read_recording(path)
    for eye in ("left", "right"):
        msgs = r.messages[f"/follower/camera/{eye}/video"]
        assert len(msgs) >= 10
        cal = r.messages[f"/follower/camera/{eye}/calibration"][0][1]
        assert (cal["width"], cal["height"]) == (320, 240)


def test_the_simulated_cell_refuses_record(capsys) -> None:
    from stereotrack.cli.main import main

    assert main(["cell", "run", "--remote", "tcp/127.0.0.1:7447", "--insecure", "--simulated",
                 "--record", "x.mcap"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "--record: expected robots over RSI" in err
