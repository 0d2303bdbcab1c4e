"""A run as CSV: one row per control cycle.

Columns: t_s, q1_rad..qn_rad, p_x_m, p_y_m, p_z_m (true target), pm_x_m.. (measured),
angle_error_deg, psi1..psim (the task error the controller saw), qdot1_rad_s..qdotn_rad_s,
clearance_m (the smallest follower-to-leader-or-cell distance; nan in the rows between
clearance samples, absent where the robot has no capsules), status (the ControlStatus value).
The last sample (t_K, q_K) has no command and is not written.
"""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np

from stereotrack.controller import ControlStatus
from stereotrack.sim.follower import STATUS_CODES
from stereotrack.sim.simulator import SimResult

__all__ = ["write_csv"]

_STATUS_NAMES = {code: status.value for status, code in STATUS_CODES.items()}


def write_csv(result: SimResult, path: Path) -> Path:
    """Write the run to ``path`` (parent directories created); returns the path."""
    path.parent.mkdir(parents=True, exist_ok=True)
    K, n = result.q_dot_rad_s.shape
    m = result.error.shape[1]
    header = (
        ["t_s"] + [f"q{i + 1}_rad" for i in range(n)]
        + ["p_x_m", "p_y_m", "p_z_m", "pm_x_m", "pm_y_m", "pm_z_m", "angle_error_deg"]
        + [f"psi{i + 1}" for i in range(m)] + [f"qdot{i + 1}_rad_s" for i in range(n)]
        + ([] if result.clearance_m is None else ["clearance_m"])
        + ["status"]
    )
    columns = [
        result.t_s[:K], result.q_rad[:K], result.p_world_m[:K], result.p_measured_world_m,
        np.degrees(result.angle_error_rad[:K]), result.error, result.q_dot_rad_s,
    ]
    if result.clearance_m is not None:
        columns.append(result.clearance_m[:K])
    numeric = np.column_stack(columns)
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(header)
        for k in range(K):
            w.writerow([f"{v:.9g}" for v in numeric[k]]
                       + [_STATUS_NAMES.get(int(result.status[k]), ControlStatus.OK.value)])
    return path
