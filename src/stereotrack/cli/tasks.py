"""``stereotrack tasks``: the available view-direction parametrizations."""

from __future__ import annotations

import argparse
import json

__all__ = ["register"]


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("tasks", help="list the task parametrizations",
                       description="List the view-direction task parametrizations.")
    p.add_argument("--json", action="store_true", help="print a JSON list")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from stereotrack.tasks import TASKS

    rows = [{"name": n, "rows": c.dim, "equation": c.equation, "summary": c.summary}
            for n, c in TASKS.items()]
    if args.json:
        print(json.dumps(rows))
    else:
        for r in rows:
            print(f"{r['name']:24s} {r['rows']} rows  {r['equation']:10s} {r['summary']}")
    return 0
