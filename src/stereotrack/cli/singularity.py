"""``stereotrack singularity``: the singular view point of Proposition 1 at a configuration.

    stereotrack singularity --q-deg 0 -90 -2.990344975 0 45 0 --json
    {"rank_J": 5, "view_point_m": [x, y, z], "sigma_min_Jt_at_view_point": 1e-16}

``view_point_m`` is p_s of eq 26 when rank J = 5 and nu1 is orthogonal to nu2 (else null);
``sigma_min_Jt_at_view_point`` is the smallest singular value of the stereographic task
Jacobian there (null without p_s, or when p_s is straight behind the camera, where Jt is
undefined). ``--search N`` lists configurations found by the seeded search instead.
"""

from __future__ import annotations

import argparse
import json
import math
from typing import TYPE_CHECKING

from stereotrack.cli.arguments import seed
from stereotrack.cli.robot_arguments import add_robot_arguments

if TYPE_CHECKING:
    from stereotrack.robot import Robot

__all__ = ["register"]


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "singularity", help="singular view point of a rank-5 configuration (Proposition 1)",
        description="Rank of the camera Jacobian at a configuration and, when it is 5 and the "
        "left null vector [nu1; nu2] has nu1 orthogonal to nu2, the unique view point p_s "
        "(eq 26) at which the stereographic task Jacobian loses rank. World = robot base.")
    what = p.add_mutually_exclusive_group(required=True)
    what.add_argument("--q-deg", type=float, nargs="+", metavar="A",
                      help="joint values in degrees, one per joint of the robot")
    what.add_argument("--search", type=int, metavar="N",
                      help="search N seeded random configurations and list what is found")
    p.add_argument("--seed", type=seed, default=0, help="seed of --search (default 0)")
    add_robot_arguments(p)
    p.add_argument("--rank-tol", type=float, default=None,
                   help="relative singular-value tolerance for rank J (default 1e-8)")
    p.add_argument("--orthogonality-tol", type=float, default=None,
                   help="|cos angle(nu1, nu2)| below this counts as orthogonal (default 1e-6)")
    p.add_argument("--json", action="store_true", help="print JSON")
    p.set_defaults(func=run)


def _finite_or_none(value: float) -> float | None:
    return value if math.isfinite(value) else None


def run(args: argparse.Namespace) -> int:
    import numpy as np

    from stereotrack.analysis import singularity as sing
    from stereotrack.cli.robot_arguments import joints_deg_to_rad, robot_from_args
    from stereotrack.errors import InvalidInputError

    rank_tol = sing.DEFAULT_RANK_TOL if args.rank_tol is None else args.rank_tol
    orth_tol = (sing.DEFAULT_ORTHOGONALITY_TOL if args.orthogonality_tol is None
                else args.orthogonality_tol)
    for name, value in (("--rank-tol", rank_tol), ("--orthogonality-tol", orth_tol)):
        if not (math.isfinite(value) and 0.0 < value < 1.0):
            raise InvalidInputError(name, "a value in (0, 1)", f"{value}")
    robot = robot_from_args(args)
    if args.search is not None:
        return _run_search(args, robot, orth_tol)
    q = joints_deg_to_rad(robot, args.q_deg, "--q-deg")
    sv = sing.singular_view_point(robot, q, rank_tol=rank_tol, orthogonality_tol=orth_tol)
    sigma = None
    if sv.view_point_m is not None:
        s = sing.task_jacobian_singular_values(robot, q, sv.view_point_m)
        sigma = None if s is None else float(s[-1])
    out = {
        "rank_J": sv.jacobian_rank,
        "view_point_m": None if sv.view_point_m is None else sv.view_point_m.tolist(),
        "sigma_min_Jt_at_view_point": sigma,
    }
    if args.json:
        print(json.dumps(out))
        return 0
    s_text = np.array2string(sv.jacobian_singular_values, precision=4)
    print(f"rank J: {sv.jacobian_rank}  (singular values {s_text})")
    if sv.view_point_m is None:
        print(f"no singular view point: {sv.reason}")
        return 0
    p = sv.view_point_m
    print(f"cos angle(nu1, nu2): {sv.cos_nu1_nu2:.3g}")
    print(f"view point p_s [m]: {p[0]: .6f} {p[1]: .6f} {p[2]: .6f}  "
          f"(distance {sv.distance_m:.6f} m)")
    if sigma is None:
        print("Jt is undefined at p_s: it lies straight behind the camera (the projection point)")
    else:
        print(f"sigma_min(Jt) at p_s: {sigma:.3g}")
    return 0


def _run_search(args: argparse.Namespace, robot: Robot, orth_tol: float) -> int:
    import numpy as np

    from stereotrack.analysis.singularity_search import find_singular_configurations

    found = find_singular_configurations(robot, n_samples=args.search, seed=args.seed,
                                         orthogonality_tol=orth_tol)
    rows = [{
        "q_deg": np.degrees(c.q_rad).tolist(),
        "kind": c.kind,
        "view_point_m": c.view_point_m.tolist(),
        "distance_m": c.distance_m,
        "y3_at_view_point": c.y3_at_view_point,
        "sigma_min_Jt_at_view_point": _finite_or_none(c.sigma_min_at_view_point),
        "sigma_min_Jt_perturbed_p_min": _finite_or_none(c.sigma_min_perturbed_p_min),
    } for c in found]
    if args.json:
        print(json.dumps(rows))
        return 0
    _print_summary(rows, args.search)
    for r in rows:
        q = " ".join(f"{v:9.4f}" for v in r["q_deg"])
        p = " ".join(f"{v: .4f}" for v in r["view_point_m"])
        s = r["sigma_min_Jt_at_view_point"]
        s_text = "undefined (behind)" if s is None else f"{s:.2e}"
        print(f"{r['kind']:16s} q [deg] {q}  p_s [m] {p}  sigma_min {s_text}")
    return 0


def _print_summary(rows: list[dict], samples: int) -> None:
    """One line per kind first (count, distance of p_s, where it lies), then the rows."""
    kinds = sorted({r["kind"] for r in rows})
    print(f"{len(rows)} singular configurations with a view point p_s from {samples} seeded "
          "samples")
    print(f"{'kind':16s} {'count':>6s} {'|p_s - x| min':>14s} {'max [m]':>8s} "
          f"{'in front':>9s} {'behind':>7s} {'at the projection point':>24s}")
    for kind in kinds:
        mine = [r for r in rows if r["kind"] == kind]
        d = [r["distance_m"] for r in mine]
        front = sum(r["y3_at_view_point"] > 0 for r in mine)
        at_pp = sum(r["sigma_min_Jt_at_view_point"] is None for r in mine)
        print(f"{kind:16s} {len(mine):6d} {min(d):14.4f} {max(d):8.4f} {front:9d} "
              f"{len(mine) - front:7d} {at_pp:24d}")
    if rows:
        print()
