"""A layout study killed half-way and resumed: chunks computed twice, time against a whole run.

Runs ``stereotrack study layout`` (the settings given after ``--``), kills it (SIGKILL to its
process group: the command and its Dask workers) once half of its chunk files exist (waiting
for the files, not for a time), runs it again with ``--resume``, and prints one JSON object:
the chunks at the kill, the resumed run's counts (``chunks_computed_twice`` from computed.log:
must be 0), both wall times and their sum, the load average at each step, ``results_sha256``.
Compare the sum with an uninterrupted run of the same settings (its ``wall_s``). Run:

    .venv/bin/python benchmarks/study_kill_resume.py OUT -- --placements 1000 --paths 50 \\
        --duration-s 5 --workers 2
"""

from __future__ import annotations

import json
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path


def _load() -> str:
    return " ".join(Path("/proc/loadavg").read_text().split()[:3])


def main(argv: list[str]) -> int:
    out = Path(argv[0])
    settings = argv[argv.index("--") + 1:] if "--" in argv else []
    command = [sys.executable, "-m", "stereotrack.cli.main", "study", "layout", "--out",
               str(out), *settings, "--json"]
    log = out.with_name(out.name + ".killed.err")
    report: dict[str, object] = {"load_start": _load()}
    started = time.perf_counter()
    with open(log, "w") as err:
        p = subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=err,
                             start_new_session=True)
    total = None
    while True:
        found = re.search(r" in (\d+) chunks of ", log.read_text())
        total = int(found.group(1)) if found else None
        done = len(list((out / "chunks").glob("*.placements.parquet")))
        if total is not None and done >= total // 2:
            break
        if p.poll() is not None:
            print(f"the study ended before half-way (exit {p.returncode}, see {log})")
            return 1
        time.sleep(0.2)
    os.killpg(p.pid, signal.SIGKILL)
    p.wait()
    report["killed_s"] = time.perf_counter() - started
    report["chunks_at_kill"] = len(list((out / "chunks").glob("*.placements.parquet")))
    report["chunks"] = total
    report["load_at_kill"] = _load()
    resumed = subprocess.run([*command, "--resume"], capture_output=True, text=True, check=True)
    summary = json.loads(resumed.stdout)
    for key in ("chunks_computed", "chunks_reused", "chunks_computed_twice", "wall_s",
                "results_sha256", "workers"):
        report[key] = summary[key]
    report["killed_plus_resumed_s"] = report["killed_s"] + summary["wall_s"]
    report["load_end"] = _load()
    print(json.dumps(report))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
