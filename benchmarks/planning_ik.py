"""The calibration planner with its leader IK as it is (giving up on a stalled solve) and with
the full 300 steps on every candidate, side by side: ``python benchmarks/planning_ik.py``.

Prints per seed whether both plan the same poses (bit for bit) and the wall time of each
(``plan_poses`` as ``cell calibrate --simulate`` calls it, and ``plan_rsi_poses`` as the live
drive over RSI does). Needs the extra ``calibrate``.
"""

from __future__ import annotations

import time

import numpy as np

import stereotrack.calibration.planning as planning
from stereotrack.calibration.cell_model import CellModel
from stereotrack.calibration.rsi_poses import plan_rsi_poses
from stereotrack.cell import default_cell_file

CASES = ((0, 20, False), (1, 20, True), (3, 8, True), (7, 12, False), (2, 20, True))
"""(seed, pictures, over RSI)."""
early_ik = planning.solve_leader_ik


def full_ik(leader, T, q0):  # noqa: ANN001, ANN201
    """The IK without the early exit (as before it)."""
    return early_ik(leader, T, q0, give_up_stalled=False)


def main() -> None:
    cell = default_cell_file()
    model = CellModel(cell)
    follower, leader = model.follower(model.Z_nominal), model.leader(model.X_nominal)

    def plan(ik, seed: int, n: int, rsi: bool) -> tuple[list, float]:
        planning.solve_leader_ik = ik
        t0 = time.perf_counter()
        try:
            if rsi:
                poses = plan_rsi_poses(cell, follower, leader, n, seed)
            else:
                poses = planning.plan_poses(
                    follower, leader, np.radians(cell.follower.start_deg),
                    np.radians(cell.leader.start_deg), cell.marker, cell.intrinsics,
                    cell.intrinsics.T_camera_optical(), np.array(cell.operator.workspace_min_m),
                    np.array(cell.operator.workspace_max_m), n, seed)
        finally:
            planning.solve_leader_ik = early_ik
        return poses, time.perf_counter() - t0

    print(f"{'seed':>4} {'pictures':>8} {'over':>6} {'same poses':>10} {'full IK s':>9} "
          f"{'early exit s':>12} {'ratio':>6}")
    for seed, n, rsi in CASES:
        a, t_full = plan(full_ik, seed, n, rsi)
        b, t_early = plan(early_ik, seed, n, rsi)
        same = len(a) == len(b) and all(
            np.array_equal(x.q_follower_rad, y.q_follower_rad)
            and np.array_equal(x.q_leader_rad, y.q_leader_rad) for x, y in zip(a, b, strict=True))
        print(f"{seed:>4} {n:>8} {'RSI' if rsi else 'sim':>6} {str(same):>10} {t_full:>9.2f} "
              f"{t_early:>12.2f} {t_full / t_early:>6.2f}", flush=True)


if __name__ == "__main__":
    main()
