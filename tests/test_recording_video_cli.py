"""``simulate --record PATH --record-video``: the run and the stereo test pattern's video in one
file, end to end through the command line (encoding, messages, inspect); bad settings refused in
one line."""

from __future__ import annotations

import json

import pytest
from test_recording_video import decode

from stereotrack.cli.main import main
from stereotrack.recording import read_recording

pytest.importorskip("av")
pytest.importorskip("mcap")


def test_simulate_records_the_video_and_inspect_lists_it(tmp_path, capsys):
    path = tmp_path / "sim.mcap"
    assert main(["simulate", "--duration-s", "2", "--record", str(path), "--record-video",
                 "--record-video-size", "320x240", "--record-video-fps", "20",
                 "--record-image-hz", "0", "--json"]) == 0
    capsys.readouterr()
    rec = read_recording(path)
    frames = [s for _, s, _ in decode(rec, "left")]
    assert [s[0] for s in frames] == list(range(1, len(frames) + 1)) and len(frames) >= 40
    t0 = frames[0][1]
    assert all(abs(t - (t0 + (k / 20))) < 1e-6 for k, (_, t) in enumerate(frames))
    assert len(rec.messages["/follower/camera/tf"]) > len(frames)  # the camera, and the eyes
    assert main(["inspect", "--json", str(path)]) == 0
    video = json.loads(capsys.readouterr().out)["video"]
    assert video["eyes"]["right"]["size_px"] == [320, 240]
    assert video["eyes"]["right"]["fps"] == pytest.approx(20.0)


@pytest.mark.parametrize("args", [["--record-video-size", "641x480"],
                                  ["--record-video-size", "big"],
                                  ["--record-video-fps", "0"]])
def test_bad_video_settings_are_refused(tmp_path, capsys, args):
    with pytest.raises(SystemExit) as exit_:
        main(["simulate", "--duration-s", "0.5", "--record", str(tmp_path / "x.mcap"),
              "--record-video", *args])
    assert exit_.value.code == 2 and "--record-video-" in capsys.readouterr().err
    assert not (tmp_path / "x.mcap").exists()
