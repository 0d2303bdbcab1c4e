"""``stereotrack rsi matrix``: the server against every reading of the protocol, each cell run
to convergence (:mod:`stereotrack.rsi.field_matrix`)."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

__all__ = ["register_matrix"]


def register_matrix(rsi: argparse._SubParsersAction) -> None:
    m = rsi.add_parser(
        "matrix", help="the server against every reading of the protocol, to convergence",
        description="Run the field matrix (stereotrack.rsi.field_matrix): KR C4 4 ms / KR C2 "
        "12 ms x #ABSOLUTE / #RELATIVE x ASPos static / setpoint x Precision 4, 2, 1 x servo "
        "lag 0, 20, 60 ms x a static target / a scripted leader, each cell over loopback with "
        "emulated robots that round the correction to 2 decimals. Prints a row per cell; exit "
        "status 1 unless every cell converges.")
    m.add_argument("--small", action="store_true",
                   help="the covering subset of the tests (6 cells) instead of all 144")
    m.add_argument("--in-process", action="store_true",
                   help="on simulated time in one process (no sockets, no clocks)")
    m.add_argument("--target", choices=("static", "leader", "both"), default="both")
    m.add_argument("--duration-s", type=float, default=7.0, metavar="S",
                   help="robot time per cell (default 7)")
    m.add_argument("--settle-s", type=float, default=5.5, metavar="S",
                   help="figures after settling from this time on (default 5.5)")
    m.add_argument("--json", type=Path, default=None, metavar="PATH",
                   help="write every cell's figures as JSON")
    m.set_defaults(func=_matrix)


def _matrix(args: argparse.Namespace) -> int:
    from stereotrack.cli.arguments import output_file
    from stereotrack.errors import InvalidInputError
    from stereotrack.rsi.field_matrix import (
        full_matrix,
        run_in_process,
        run_loopback,
        small_matrix,
    )

    if args.json is not None:
        output_file(args.json, "--json")
    if not (args.duration_s > args.settle_s > 0):
        raise InvalidInputError("--settle-s", f"a time in (0, --duration-s = {args.duration_s})",
                                f"{args.settle_s}")
    targets = ("static", "leader") if args.target == "both" else (args.target,)
    cells = [c for c in (small_matrix() if args.small else full_matrix(targets))
             if c.target in targets]
    print(f"{'cell':52s} {'final':>7s} {'max':>7s} {'bound':>7s} {'step':>6s} {'rev':>4s} "
          f"{'late':>4s} {'ASPos':>9s} {'dec':>3s}  verdict   (pointing error [deg] after "
          f"{args.settle_s:g} s; step: largest / speed limit)", flush=True)

    def row(r) -> None:  # noqa: ANN001
        print(f"{r.cell.label():52s} {r.final_error_deg:7.4f} {r.max_error_after_settle_deg:7.4f}"
              f" {r.bound_deg:7.4f} {r.max_step_ratio:6.3f} {r.settled_reversals:4d} "
              f"{r.late_packets:4d} {r.aspos_reading:>9s} {r.robot_decimals!s:>3s}  "
              f"{'converged' if r.converged else 'FAILED'}"
              + (f"  faults: {'; '.join(r.faults)}" if r.faults else ""), flush=True)

    if args.in_process:
        results = []
        for c in cells:
            results.append(run_in_process(c, args.duration_s, args.settle_s))
            row(results[-1])
    else:
        results = run_loopback(cells, args.duration_s, args.settle_s, on_result=row)
    ok = sum(r.converged for r in results)
    worst = max(results, key=lambda r: r.final_error_deg - r.bound_deg)
    print(f"{ok} of {len(results)} cells converged; largest step / speed limit "
          f"{max(r.max_step_ratio for r in results):.3f}; faults "
          f"{sum(len(r.faults) for r in results)}; late packets "
          f"{sum(r.late_packets for r in results)}; closest to its bound: {worst.cell.label()} "
          f"({worst.final_error_deg:.4f} of {worst.bound_deg:.4f} deg)")
    if args.json is not None:
        args.json.write_text(json.dumps([r.to_dict() for r in results], indent=2))
    return 0 if ok == len(results) else 1
