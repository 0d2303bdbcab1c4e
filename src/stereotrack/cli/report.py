"""``stereotrack report``: regenerate the report of the paper's claims."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from stereotrack.cli.robot_arguments import add_robot_arguments

__all__ = ["EXIT_DISAGREES", "EXIT_SKIPPED", "register"]

EXIT_DISAGREES = 1
"""A section's measurement disagrees with its claim."""
EXIT_SKIPPED = 3
"""No section disagrees, but some could not check their claim here (skipped): not everything
was verified."""


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("report", help="regenerate the report of every claim of the paper",
                       description="Run every section with fixed seeds; write DIR/report.md "
                       "and its figures. Exit status: 0 every section agrees, 1 a section "
                       "disagrees, 3 none disagrees but some were skipped (a peer not "
                       "installed, or a section about the KR 16-2 cell with another --robot).")
    p.add_argument("--out", type=Path, default=Path("out/report"), help="output folder")
    p.add_argument("--small", action="store_true", help="reduced sizes (as in the tests)")
    p.add_argument("--only", nargs="+", default=None, metavar="SECTION",
                   help="run only these sections")
    add_robot_arguments(p)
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

    robot = None
    if args.robot != "kr16_2" or args.camera_frame or args.camera_link or args.lock_joints:
        from stereotrack.cli.robot_arguments import robot_from_args

        robot = robot_from_args(args)
    sections = build_report(args.out, "small" if args.small else "full", args.only, progress,
                            robot=robot)
    for s in sections:
        print(f"{s.mark:9s} {s.title}")
    counts = {mark: sum(s.mark == mark for s in sections)
              for mark in ("agrees", "DISAGREES", "skipped")}
    print(f"{counts['agrees']} agree, {counts['DISAGREES']} disagree, {counts['skipped']} "
          f"skipped; wrote {args.out / 'report.md'}")
    if counts["DISAGREES"]:
        return EXIT_DISAGREES
    return EXIT_SKIPPED if counts["skipped"] else 0
