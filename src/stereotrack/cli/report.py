"""``stereotrack report``: regenerate the report of the paper's claims."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

__all__ = ["register"]


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("report", help="regenerate the report of every claim of the paper",
                       description="Run every section with fixed seeds; write DIR/report.md "
                       "and its figures.")
    p.add_argument("--out", type=Path, default=Path("out/report"), help="output folder")
    p.add_argument("--small", action="store_true", help="reduced sizes (as in the tests)")
    p.add_argument("--only", nargs="+", default=None, metavar="SECTION",
                   help="run only these sections")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from stereotrack.cli.arguments import output_dir
    from stereotrack.errors import UnknownNameError
    from stereotrack.report import SECTIONS, build_report

    if args.only:
        for name in args.only:
            if name not in SECTIONS:
                raise UnknownNameError("report section", name, list(SECTIONS))
    output_dir(args.out, "--out")

    def progress(name: str, seconds: float) -> None:
        print(f"report: section {name} done in {seconds:.1f} s", file=sys.stderr)

    sections = build_report(args.out, "small" if args.small else "full", args.only, progress)
    for s in sections:
        print(f"{'agrees   ' if s.agrees else 'DISAGREES'} {s.title}")
    print(f"wrote {args.out / 'report.md'}")
    return 0
