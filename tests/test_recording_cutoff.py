"""A recording cut off mid-run (the recording process and its writer killed with SIGKILL) is
still read up to its last complete chunk, and what is read is what the run recorded."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest

from stereotrack.cli.main import main
from stereotrack.recording import read_recording, summarize_recording

CHILD = textwrap.dedent("""
    import sys, time
    sys.path.insert(0, sys.argv[2])
    from recording_loop import run_cell_in_process
    from stereotrack.recording import Recorder, RecorderOptions
    rec = Recorder(sys.argv[1], options=RecorderOptions(chunk_bytes=16 * 1024, poll_s=0.01))
    class Slow:  # the run goes on until it is killed
        def __init__(self, rec): self.rec = rec
        def attach_server(self, server):
            self.rec.attach_server(server)
            print(" ".join(r.spec.name for r in self.rec._rings.values()), flush=True)
        def finish_server(self, *a): pass
    run_cell_in_process(Slow(rec), 10 ** 6)
""")


@pytest.mark.skipif(not hasattr(os, "killpg"), reason="needs POSIX process groups")
def test_a_killed_recording_reads_to_its_last_chunk(tmp_path, capsys):
    path = tmp_path / "cut.mcap"
    tests = str(Path(__file__).parent)
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(
        [str(Path(__file__).parents[1] / "src"), os.environ.get("PYTHONPATH", "")])}
    proc = subprocess.Popen([sys.executable, "-c", CHILD, str(path), tests], env=env,
                            stdout=subprocess.PIPE, text=True, start_new_session=True)
    rings = []
    try:
        rings = proc.stdout.readline().split()  # the writer runs
        deadline = time.monotonic() + 60.0
        while time.monotonic() < deadline and (not path.exists()
                                               or path.stat().st_size < 150_000):
            time.sleep(0.05)
        assert path.stat().st_size >= 150_000
    finally:
        os.killpg(proc.pid, signal.SIGKILL)  # the run and its writer, at once
        proc.wait(10.0)
        for name in rings:  # nobody left to free the shared memory
            Path("/dev/shm", name.lstrip("/")).unlink(missing_ok=True)
    rec = read_recording(path)
    assert not rec.complete and rec.cut_reason is not None
    for role in ("follower", "leader"):
        tr = rec.trace(role)
        assert tr.t_s.size > 100
        step = tr.ipoc[1] - tr.ipoc[0]
        assert (tr.ipoc[1:] - tr.ipoc[:-1] == step).all()  # every cycle up to the cut, in order
    assert read_recording(path).counts() == rec.counts()
    summary = summarize_recording(rec)
    assert not summary.complete and summary.cycles["follower"] > 100
    assert main(["inspect", str(path)]) == 0
    assert "CUT OFF" in capsys.readouterr().out
