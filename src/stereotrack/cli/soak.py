"""``stereotrack soak [CELL] --duration-s S [--json] [--seed N]``: the whole cell on loopback
for S seconds on a seeded schedule of faults, checked throughout (docs/soak.md)."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from stereotrack.json_figures import dumps as json_dumps

__all__ = ["register"]


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "soak", help="the whole cell on a schedule of faults, checked throughout",
        description="Both emulated controllers (a process each), the cell's server with the "
        "recording on, the station over the link emulator, for --duration-s, with faults: "
        "a controller restarted, link cuts of 2 s and 10 s, malformed datagrams, the station "
        "restarted, the recorder's writer killed, its disk full, the station's clock jumping. "
        "After each fault the cell must be in its documented state; over the run no command "
        "beyond a limit, every dead-man stop within its braking bound, every recording "
        "readable. Exit status 0 only if all of that held; else 1 and one line per failure "
        "(docs/soak.md).")
    p.add_argument("cell", nargs="?", type=Path, default=None, metavar="CELL",
                   help="the cell file (default: the shipped example, paper_lab.toml)")
    p.add_argument("--duration-s", type=float, required=True, metavar="S",
                   help="how long the cell runs, from when it first follows (an hour: 3600; "
                   "at least 60)")
    p.add_argument("--seed", type=int, default=0, help="the schedule's and operator's seed")
    p.add_argument("--faults", default=None, metavar="KIND,...",
                   help="only these kinds (default all: controller_restart, link_cut_2s, "
                   "link_cut_10s, malformed_burst, station_restart, writer_killed, disk_full, "
                   "clock_jump)")
    p.add_argument("--out", type=Path, default=None, metavar="DIR",
                   help="the recordings' folder (default: a new one in the system's temp)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=_soak)


def _soak(args: argparse.Namespace) -> int:
    import math
    import tempfile

    from stereotrack.cell import load_cell_file
    from stereotrack.cli.arguments import output_dir
    from stereotrack.errors import InvalidInputError
    from stereotrack.soak import run_soak

    if not (math.isfinite(args.duration_s) and 60.0 <= args.duration_s <= 86400.0):
        raise InvalidInputError("--duration-s", "60..86400 s", f"{args.duration_s}")
    from stereotrack.soak.schedule import FAULT_KINDS

    kinds = (FAULT_KINDS if args.faults is None
             else tuple(k.strip() for k in args.faults.split(",") if k.strip()))
    cell = load_cell_file(args.cell)
    folder = (output_dir(args.out, "--out") if args.out is not None
              else Path(tempfile.mkdtemp(prefix="stereotrack-soak-")))
    report = run_soak(cell, args.duration_s, folder, seed=args.seed, kinds=kinds)
    if args.json:
        print(json_dumps(report.to_dict()))
    else:
        print(report.format_text())
    failures = report.failures()
    for line in failures:
        print(f"stereotrack soak: {line}", file=sys.stderr)
    return 1 if failures else 0
