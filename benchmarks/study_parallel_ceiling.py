"""The speed-up this machine allows a layout study, measured on the study's own work, no Dask.

The study's chunks (:func:`stereotrack.study.chunk.compute_chunk`, a few placements x every
path) run first in one process alone, then the same chunks twice over in two processes at once
(spawned, each given the whole list: the same work per process). Printed, as one JSON object:
each run's wall time, each process's CPU time and its cycles per CPU second, and

    ceiling = (cycles / wall, two processes) / (cycles / wall, one process)

the speed-up two workers can reach on this work here at best (2.0: the two cores do not slow
each other). A Dask study's speed-up (``study layout --workers 1`` against ``--workers 2``)
is judged against it: what falls short of the ceiling is the study's own overhead, what the
ceiling falls short of 2 is the machine's (two virtual CPUs sharing a host core's caches,
memory bandwidth or clock). Run, on a quiet machine:

    .venv/bin/python benchmarks/study_parallel_ceiling.py --placements 24 --paths 20
"""

from __future__ import annotations

import argparse
import json
import multiprocessing as mp
import time
from pathlib import Path


def _load() -> str:
    return " ".join(Path("/proc/loadavg").read_text().split()[:3])


def _chunks(args: argparse.Namespace) -> tuple[object, list]:
    from stereotrack.cli.study import settings_from_args
    from stereotrack.study.layout_study import prepare

    ns = argparse.Namespace(cell=None, region=None, yaw_deg=(-180.0, 180.0),
                            height_m=(0.0, 0.6), placements=args.placements, grid=None,
                            paths=args.paths, duration_s=args.duration_s, seed=0,
                            estimator="kalman", delay_ms=8.0, noise_mm=0.5,
                            workspace_points=32, chunk_placements=0)
    context, placements, _cell = prepare(None, settings_from_args(ns))
    size = 4
    return context, [placements[i:i + size] for i in range(0, len(placements), size)]


def _work(args: argparse.Namespace, go: object, conn: object) -> None:
    from stereotrack.study.chunk import compute_chunk

    context, chunks = _chunks(args)
    compute_chunk(context, chunks[0][:1])  # compiled, paths cached: not timed
    go.wait()  # type: ignore[attr-defined]
    t0, c0 = time.perf_counter(), time.process_time()
    cycles = sum(compute_chunk(context, c).cycles for c in chunks)
    conn.send({"wall_s": time.perf_counter() - t0, "cpu_s": time.process_time() - c0,  # type: ignore[attr-defined]
               "cycles": cycles})


def _run(args: argparse.Namespace, n: int) -> dict:
    ctx = mp.get_context("spawn")
    go = ctx.Event()
    pipes, procs = [], []
    for _ in range(n):
        parent, child = ctx.Pipe(duplex=False)
        p = ctx.Process(target=_work, args=(args, go, child))
        p.start()
        pipes.append(parent)
        procs.append(p)
    load = _load()
    _wait_compiled(procs)  # each has compiled and judged one placement, untimed
    t0 = time.perf_counter()
    go.set()
    each = [c.recv() for c in pipes]
    wall = time.perf_counter() - t0
    for p in procs:
        p.join()
    cycles = sum(e["cycles"] for e in each)
    return {"processes": n, "load_before": load, "wall_s": round(wall, 2),
            "cycles": cycles, "cycles_per_s": round(cycles / wall),
            "each": [{"wall_s": round(e["wall_s"], 2), "cpu_s": round(e["cpu_s"], 2),
                      "cycles_per_cpu_s": round(e["cycles"] / e["cpu_s"])} for e in each]}


def _wait_compiled(procs: list) -> None:
    """Until every process is waiting on the go (its CPU time no longer grows)."""
    import os

    def cpu(p: mp.Process) -> float:
        fields = Path(f"/proc/{p.pid}/stat").read_text().rsplit(")", 1)[1].split()
        return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")

    last = None
    while True:
        time.sleep(1.0)
        now = [cpu(p) for p in procs]
        if last is not None and all(b - a < 0.02 for a, b in zip(last, now, strict=True)):
            return
        last = now


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--placements", type=int, default=24)
    ap.add_argument("--paths", type=int, default=20)
    ap.add_argument("--duration-s", type=float, default=5.0)
    args = ap.parse_args()
    one = _run(args, 1)
    two = _run(args, 2)
    ceiling = two["cycles_per_s"] / one["cycles_per_s"]
    print(json.dumps({"one": one, "two": two, "ceiling": round(ceiling, 3)}, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
