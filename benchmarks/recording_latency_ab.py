"""The server's reply latency without (A) and with (B) recording, alternating in one sitting:
``python benchmarks/recording_latency_ab.py --runs 10 --duration-s 20 -- --rt-priority 50``.

Each run is the real command a user types, ``stereotrack rsi demo --duration-s S --stats-json
.. --reply-samples .. [--record run.mcap] <extra options>``, in the order ABBA BAAB ABBA BAAB
... (so that a drift of the machine's load falls on both kinds alike). Prints one row per run
(kind, the load average before it, p50 and p99 of its reply latency, late replies, samples the
recorder dropped), then per kind the median of the runs' p50 and p99 and the p99 of all runs'
samples pooled, with the ratio B / A and a 95 % interval for it from resampling the runs of
each kind (a bootstrap over runs, seeded). Needs the extra ``record``. ``--summarize DIR ...``
prints the summary of runs kept before (``--keep DIR``), pooled over the folders given.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import re
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

_ORDER = "ABBABAAB"
_DROPPED = re.compile(r"recorded (\d+) messages to .* \((\d+) samples dropped; (.*)\)")


def _command() -> list[str]:
    exe = Path(sys.executable).with_name("stereotrack")
    return [str(exe)] if exe.exists() else [sys.executable, "-m", "stereotrack.cli.main"]


def run_one(kind: str, k: int, folder: Path, duration_s: float, extra: list[str]) -> dict:
    stats, samples = folder / f"run{k:02d}{kind}.json", folder / f"run{k:02d}{kind}.npy"
    argv = [*_command(), "rsi", "demo", "--duration-s", f"{duration_s:g}",
            "--stats-json", str(stats), "--reply-samples", str(samples), *extra]
    if kind == "B":
        argv += ["--record", str(folder / f"run{k:02d}B.mcap")]
    load = os.getloadavg()[0]
    done = subprocess.run(argv, capture_output=True, text=True, check=False)
    if not stats.exists():
        raise SystemExit(f"run {k} ({kind}) wrote no figures (exit {done.returncode}):\n"
                         + done.stderr[-2000:])
    server = json.loads(stats.read_text())["server"]
    found = _DROPPED.search(done.stderr)
    if found is not None:
        stats.with_suffix(".txt").write_text(found.group(0) + "\n")
    return {"k": k, "kind": kind, "load": load, "exit": done.returncode,
            "p50": server["reply_latency"]["p50_us"], "p99": server["reply_latency"]["p99_us"],
            "late": server["late_replies"], "samples": np.load(samples),
            "dropped": None if found is None else int(found.group(2)),
            "messages": None if found is None else int(found.group(1)),
            "writer": None if found is None else found.group(3)}


def _ratios(a: list[np.ndarray], b: list[np.ndarray], rng: np.random.Generator,
            n: int = 2000) -> tuple[np.ndarray, np.ndarray]:
    """Bootstrap over runs: (median p99 ratio, pooled p99 ratio) of n resamples."""
    p99_a = np.array([np.percentile(x, 99) for x in a])
    p99_b = np.array([np.percentile(x, 99) for x in b])
    med, pooled = np.empty(n), np.empty(n)
    for i in range(n):
        ia, ib = rng.integers(0, len(a), len(a)), rng.integers(0, len(b), len(b))
        med[i] = np.median(p99_b[ib]) / np.median(p99_a[ia])
        pooled[i] = (np.percentile(np.concatenate([b[j] for j in ib]), 99)
                     / np.percentile(np.concatenate([a[j] for j in ia]), 99))
    return med, pooled


def load_kept(folder: Path) -> list[dict]:
    """The runs a ``--keep`` folder holds (their figures and samples)."""
    runs = []
    for stats in sorted(folder.glob("run*.json")):
        kind = stats.stem[-1]
        server = json.loads(stats.read_text())["server"]
        note = stats.with_suffix(".txt")
        found = _DROPPED.search(note.read_text()) if note.exists() else None
        runs.append({"k": int(stats.stem[3:-1]), "kind": kind, "load": math.nan, "exit": 0,
                     "p50": server["reply_latency"]["p50_us"],
                     "p99": server["reply_latency"]["p99_us"], "late": server["late_replies"],
                     "samples": np.load(stats.with_suffix(".npy")),
                     "dropped": None if found is None else int(found.group(2)),
                     "messages": None, "writer": None if found is None else found.group(3)})
    return runs


def summarize(runs: list[dict]) -> None:
    by = {kind: [r for r in runs if r["kind"] == kind] for kind in "AB"}
    print(f"\n{'':12} {'runs':>4} {'median p50':>10} {'median p99':>10} {'pooled p99':>10} "
          f"{'samples':>8}")
    figures = {}
    for kind, name in (("A", "A without"), ("B", "B with")):
        rs = by[kind]
        pooled = np.concatenate([r["samples"] for r in rs])
        figures[kind] = (np.median([r["p99"] for r in rs]), np.percentile(pooled, 99))
        print(f"{name:12} {len(rs):>4} {np.median([r['p50'] for r in rs]):>10.1f} "
              f"{figures[kind][0]:>10.1f} {figures[kind][1]:>10.1f} {pooled.size:>8}")
    med, pooled = _ratios([r["samples"] for r in by["A"]], [r["samples"] for r in by["B"]],
                          np.random.default_rng(17))
    for label, i, boot in (("median of p99", 0, med), ("pooled p99", 1, pooled)):
        lo, hi = np.percentile(boot, [2.5, 97.5])
        print(f"B / A, {label}: {figures['B'][i] / figures['A'][i]:.3f} "
              f"(95 % over resampled runs {lo:.3f} .. {hi:.3f})")
    dropped = [r["dropped"] for r in by["B"]]
    print(f"recorded runs: samples dropped {dropped}; exit status of the runs "
          f"{sorted({r['exit'] for r in runs})}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=8, help="runs of each kind (default 8)")
    ap.add_argument("--duration-s", type=float, default=20.0)
    ap.add_argument("--keep", type=Path, default=None, help="keep the runs' files here")
    ap.add_argument("--summarize", type=Path, nargs="+", default=None, metavar="DIR",
                    help="no runs: the summary of the runs kept in these folders")
    ap.add_argument("extra", nargs="*", help="further options of rsi demo (after --)")
    args = ap.parse_args()
    if args.summarize is not None:
        summarize([r for d in args.summarize for r in load_kept(d)])
        return
    order = (_ORDER * (args.runs // 4 + 1))[:2 * args.runs]
    with tempfile.TemporaryDirectory() as tmp:
        folder = args.keep or Path(tmp)
        folder.mkdir(parents=True, exist_ok=True)
        print(f"rsi demo --duration-s {args.duration_s:g} {' '.join(args.extra)}; order {order}")
        print(f"{'run':>3} {'kind':>4} {'load':>5} {'p50 us':>7} {'p99 us':>7} {'late':>4} "
              f"{'dropped':>7}  writer", flush=True)
        runs = []
        for k, kind in enumerate(order):
            r = run_one(kind, k, folder, args.duration_s, args.extra)
            runs.append(r)
            print(f"{k:>3} {kind:>4} {r['load']:>5.2f} {r['p50']:>7.1f} {r['p99']:>7.1f} "
                  f"{r['late']:>4} {'-' if r['dropped'] is None else r['dropped']:>7}  "
                  f"{r['writer'] or '-'}", flush=True)
    summarize(runs)


if __name__ == "__main__":
    main()
