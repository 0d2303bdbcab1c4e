"""``stereotrack study layout``: one JSON object, and one-line errors with exit status 2."""

from __future__ import annotations

import json
import socket

import pytest

from stereotrack.cli.main import main


def test_help(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["study", "layout", "--help"])
    assert exc.value.code == 0 and "--placements" in capsys.readouterr().out


def test_a_small_study_prints_one_json_object(tmp_path, capsys):
    pytest.importorskip("distributed", reason="the 'study' extra is not installed")
    args = ["study", "layout", "--out", str(tmp_path), "--placements", "1", "--paths", "1",
            "--duration-s", "1.5", "--workspace-points", "4", "--workers", "1", "--json"]
    assert main(args) == 0
    captured = capsys.readouterr()
    data = json.loads(captured.out)
    for key in ("placements", "paths", "wall_s", "cycles", "cycles_per_s", "workers",
                "results_sha256", "best", "lab_rank", "dashboard"):
        assert key in data
    assert data["placements"] == 2 and data["workers"] == 1 and len(data["results_sha256"]) == 64
    assert {"x_m", "y_m", "yaw_deg", "height_m", "score", "max_deg"} <= data["best"].keys()
    sight = {"sight_blocked_share", "sight_blocked_share_max", "sight_blocker",
             "pedestal_clearance_m"}
    assert sight <= data["best"].keys()
    assert 0.0 <= data["best"]["sight_blocked_share"] <= data["best"]["sight_blocked_share_max"]
    assert "dashboard http://127.0.0.1:" in captured.err and "chunks (100%)" in captured.err
    assert (tmp_path / "placements.parquet").is_file() and (tmp_path / "runs.parquet").is_file()
    import pyarrow.parquet as pq

    assert sight <= set(pq.read_schema(tmp_path / "placements.parquet").names)
    assert {"sight_blocked_share", "pedestal_clearance_m"} <= set(
        pq.read_schema(tmp_path / "runs.parquet").names)


def _one_line_error(capsys, args: list[str], text: str) -> None:
    assert main(args) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and "Traceback" not in err
    assert err.startswith("stereotrack study layout: error:") and text in err


def test_a_region_inside_a_fixed_object(tmp_path, capsys):
    _one_line_error(capsys, ["study", "layout", "--out", str(tmp_path), "--region", "2.0", "2.4",
                             "-0.3", "0.3", "--placements", "4"], "table")


def test_an_unreachable_scheduler(tmp_path, capsys):
    pytest.importorskip("distributed", reason="the 'study' extra is not installed")
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    _one_line_error(capsys, ["study", "layout", "--out", str(tmp_path), "--placements", "1",
                             "--paths", "1", "--duration-s", "1.5", "--scheduler",
                             f"tcp://127.0.0.1:{port}", "--scheduler-timeout-s", "1"],
                    f"127.0.0.1:{port}")


def test_a_study_killed_after_its_second_chunk_resumes_computing_each_chunk_once(tmp_path,
                                                                                   capsys):
    """The command killed (SIGKILL, its workers with it) once its 2nd chunk file exists (waiting
    for the file, not for a time), then resumed: every chunk computed once in all."""
    pytest.importorskip("distributed", reason="the 'study' extra is not installed")
    import os
    import signal
    import subprocess
    import sys
    import time

    args = ["study", "layout", "--out", str(tmp_path), "--placements", "3", "--paths", "1",
            "--duration-s", "1.5", "--workspace-points", "4", "--workers", "1",
            "--chunk-placements", "1"]
    p = subprocess.Popen([sys.executable, "-m", "stereotrack.cli.main", *args],
                         stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                         start_new_session=True)
    chunks = tmp_path / "chunks"
    try:
        give_up = time.monotonic() + 300.0  # a guard against a hang, not the test's clock
        while len(list(chunks.glob("*.placements.parquet"))) < 2:
            assert p.poll() is None, "the study ended before its 2nd chunk"
            assert time.monotonic() < give_up
            time.sleep(0.05)
    finally:
        os.killpg(p.pid, signal.SIGKILL)
        p.wait()
    done = len(list(chunks.glob("*.placements.parquet")))
    assert main([*args, "--resume", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["chunks"] == 4 and data["chunks_reused"] == done >= 2
    assert data["chunks_computed"] == 4 - done and data["chunks_computed_twice"] == 0
    keys = (tmp_path / "computed.log").read_text().split()
    assert len(keys) == len(set(keys))  # no chunk computed twice over both runs
