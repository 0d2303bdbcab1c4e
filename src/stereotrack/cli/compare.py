"""``stereotrack compare``: the Monte Carlo table of the parametrizations (report section 3)."""

from __future__ import annotations

import argparse
import json

from stereotrack.cli.arguments import seed
from stereotrack.cli.robot_arguments import add_robot_arguments

__all__ = ["register"]


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("compare", help="Monte Carlo of every parametrization from random starts",
                       description="Fractions of seeded random trials that converge, settle "
                       "wrong, get stuck or hit an undefined point, per task.")
    p.add_argument("--trials", type=int, default=1000, help="trials per task (default 1000)")
    p.add_argument("--seed", type=seed, default=0)
    p.add_argument("--tasks", nargs="+", default=None, help="default: every task")
    p.add_argument("--objectives", choices=("on", "off"), default="on",
                   help="null-space joint centring and stand-off band (default on)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    add_robot_arguments(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from stereotrack.cli.robot_arguments import robot_from_args
    from stereotrack.report.monte_carlo import OUTCOMES, compare, compare_json
    from stereotrack.tasks import make_task

    for name in args.tasks or ():
        make_task(name)  # unknown names: a clear error, exit 2
    robot = robot_from_args(args)
    result = compare(args.trials, args.seed, args.tasks, objectives=args.objectives == "on",
                     robot=robot)
    if args.json:
        print(json.dumps(compare_json(result)))
        return 0
    print(f"{'task':24s} " + " ".join(f"{o:>13s}" for o in OUTCOMES))
    for name, f in result.fractions.items():
        print(f"{name:24s} " + " ".join(f"{f[o]:13.4f}" for o in OUTCOMES))
    print(f"{result.cycles} cycles in {result.wall_time_s:.1f} s")
    return 0
