"""A recording's video split into pieces, and cut off mid-run, still reads back: the pieces in
order decode as one stream with every frame in order, each piece carries the calibration and the
eyes' transforms (readable alone), and a last piece cut mid-chunk reads to its last complete
chunk with no gap in the frames before the cut; ``inspect`` lists the video topics."""

from __future__ import annotations

import json

import pytest
from test_recording_video import decode, write_run

from stereotrack.cli.main import main
from stereotrack.recording import read_recording, summarize_recording
from stereotrack.recording.pieces import list_pieces

pytest.importorskip("av")


def test_the_pieces_decode_as_one_stream_and_each_carries_its_calibration(tmp_path):
    folder = tmp_path / "split"
    report, stats, frames, _ = write_run(folder, 75, split_s=0.8)
    pieces = list_pieces(folder)
    assert report.pieces == len(pieces) >= 3
    rec = read_recording(folder)
    assert rec.complete
    for eye in ("left", "right"):
        assert [s[0] for _, s, _ in decode(rec, eye)] == list(range(1, 76))
    for _, p in pieces:
        piece = read_recording(p)
        assert piece.complete and piece.messages["/follower/camera/left/video"]
        first_video = piece.messages["/follower/camera/left/video"][0][0]
        for eye in ("left", "right"):  # before the piece's first frame: Foxglove places it
            assert piece.messages[f"/follower/camera/{eye}/calibration"][0][0] <= first_video
        assert any(t["parent_frame_id"] == "follower/camera"
                   for _, m in piece.messages["/follower/camera/tf"] for t in m["transforms"])


def test_a_last_piece_cut_mid_chunk_reads_to_its_last_chunk_without_gaps(tmp_path):
    folder = tmp_path / "cut"
    write_run(folder, 75, split_s=0.8)
    last = list_pieces(folder)[-1][1]
    data = last.read_bytes()
    last.write_bytes(data[: len(data) * 2 // 3])  # a kill: the summary and the last chunk cut
    rec = read_recording(folder)
    assert not rec.complete and rec.cut_reason is not None
    seqs = [s[0] for _, s, _ in decode(rec, "left")]
    assert seqs == list(range(1, len(seqs) + 1)) and 20 < len(seqs) < 75
    assert main(["inspect", str(folder)]) == 0


def test_inspect_lists_the_video_topics(tmp_path, capsys):
    path = tmp_path / "video.mcap"
    write_run(path, 61, fps=30.0)
    rec = read_recording(path)
    rec.messages["/follower/camera/latency"] = [(0, {"latency_ms": v}) for v in (40.0, 60.0)]
    video = summarize_recording(rec).video
    left = video["eyes"]["left"]
    assert left["frames"] == 61 and left["key_frames"] == 3 and left["size_px"] == [320, 240]
    assert left["fps"] == pytest.approx(30.0, rel=1e-6) and left["mbit_s"] > 0
    assert video["dropped"] == 0 and video["latency_ms"]["p50"] == pytest.approx(50.0)
    assert main(["inspect", str(path)]) == 0
    out = capsys.readouterr().out
    assert "left  61 frames (3 key), 30.00 fps, 320x240" in out
    assert "right 61 frames (3 key)" in out
    assert main(["inspect", "--json", str(path)]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["video"]["eyes"]["right"]["frames"] == 61
