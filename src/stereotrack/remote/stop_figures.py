"""Each dead-man stop of a run against its braking bound, from the emulated leader's own axes.

A stop at t_stop (the dead-man's record) whose last on-time set-point was due at
t_cut = t_stop - t_dm (a stale stop: the newest set-point became older than the timeout t_dm;
for a release the same window is taken, which only widens the bound). The leader's tool speed
v0 and joint speeds qdot at t_cut give the bound of :mod:`stereotrack.cell.dry_run`:

    d_bound = v0 (t_dm + 2T + tau) + sum_i |Jv_i| qdot_i^2 / (2 a_i)

and the distance is the tool's path length from t_cut until its speed stays below 1 mm/s, or
until the leader follows again (a set-point came back before rest), whichever is first.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from stereotrack.cell.dry_run import SERVO_LAG_S

__all__ = ["StopFigure", "stop_figures"]

_STOPPED_M_S = 1e-3


@dataclass(frozen=True)
class StopFigure:
    t_stop_s: float
    reason: str
    speed_at_cut_m_s: float
    distance_m: float
    braking_bound_m: float
    came_to_rest: bool

    @property
    def within_bound(self) -> bool:
        return self.distance_m <= self.braking_bound_m

    def to_dict(self) -> dict[str, Any]:
        return {**asdict(self), "within_bound": self.within_bound}


def stop_figures(cell: Any, leader_robot: Any, trace: np.ndarray, stops: list[Any],
                 resumes_s: list[float]) -> list[StopFigure]:
    """Args: trace: the emulated leader's (t, q_actual, q_command) rows; stops: the dead-man's
    :class:`~stereotrack.cell.dead_man.StopEvent` (times on the trace's clock); resumes_s: when
    the leader followed again."""
    n = leader_robot.n_joints
    t, q, q_cmd = trace[:, 0], trace[:, 1:1 + n], trace[:, 1 + n:1 + 2 * n]
    if t.size < 3:
        return []
    point = np.array(cell.target_point_m, dtype=float)
    p = np.array([x + R @ point for x, R in (leader_robot.camera_pose(qi) for qi in q)])
    dt = np.maximum(np.diff(t), 1e-9)
    step = np.linalg.norm(np.diff(p, axis=0), axis=1)
    speed = step / dt
    t_dm = cell.operator.dead_man_s
    T = cell.leader.period_s
    a = cell.leader.accel_per_s * leader_robot.speed_limit_rad_s
    out = []
    for ev in stops:
        t_cut = max(float(t[0]), ev.t_s - t_dm)
        k_cut = min(int(np.searchsorted(t, t_cut)), speed.size - 1)
        k0 = max(0, k_cut - 1)
        v0 = float(speed[k0])
        qdot = (q_cmd[k_cut] - q_cmd[k0]) / dt[k0] if k_cut > k0 else np.zeros(n)
        J = leader_robot.camera_state(q_cmd[k_cut]).J_world[:3]
        braking = float(np.sum(np.linalg.norm(J, axis=0) * qdot**2 / (2.0 * a)))
        bound = v0 * (t_dm + 2 * T + SERVO_LAG_S) + braking
        k_stop = int(np.searchsorted(t, ev.t_s))
        moving = speed[k_stop:] >= _STOPPED_M_S
        rest = np.nonzero(~moving)[0]
        k_rest = k_stop + int(rest[0]) if rest.size else speed.size
        later = [r for r in resumes_s if r > ev.t_s]
        k_end = k_rest
        if later:
            k_end = min(k_end, int(np.searchsorted(t, later[0])))
        k_end = max(k_end, k_cut)
        out.append(StopFigure(float(ev.t_s), ev.reason, v0, float(step[k_cut:k_end].sum()),
                              bound, bool(rest.size) and k_rest <= k_end))
    return out


def worst(figs: list[StopFigure]) -> dict[str, Any]:
    """stops, the worst stop's distance and bound (the largest distance / bound), that ratio,
    whether all are within their bounds (None for the figures of no stop)."""
    if not figs:
        return {"stops": 0, "worst_distance_m": None, "braking_bound_m": None,
                "worst_ratio": None, "all_within_bound": True}
    ratios = [f.distance_m / f.braking_bound_m if f.braking_bound_m > 0
              else (0.0 if f.distance_m == 0 else math.inf) for f in figs]
    k = int(np.argmax(ratios))
    return {"stops": len(figs), "worst_distance_m": figs[k].distance_m,
            "braking_bound_m": figs[k].braking_bound_m, "worst_ratio": ratios[k],
            "all_within_bound": all(f.within_bound for f in figs)}
