"""Each dead-man stop of a run against its braking bound, from the emulated leader's own axes.

A stop at t_stop (the dead-man's record) whose last on-time set-point was due at
t_cut = t_stop - t_dm (a stale stop: the newest set-point became older than the timeout t_dm;
for a release the same window is taken, which only widens the bound). Until the hold reaches
the robot, t_r = t_dm + 2T + tau after t_cut, the leader may still go where the last set-point
leads, its speed growing from v0 (at t_cut) by at most the dead-man's set-point acceleration
a_sp up to the top speed v_max; then the safety layer brakes each joint from its speed qdot_i
at t_stop within its acceleration bound a_i:

    d_bound = d_reach(v0, a_sp, v_max, t_r) + sum_i |Jv_i| qdot_i^2 / (2 a_i)
    d_reach = v0 t_r + a_sp t_r^2 / 2          (v0 + a_sp t_r <= v_max; else the speed stays
                                                at v_max once reached)

With the speed steady over the window (v0 = v_stop) this is the bound of the dry run
(:mod:`stereotrack.cell.dry_run`: its cut comes at the fastest moment); a stop soon after the
leader set off again (accelerating) needs the a_sp term. The distance is the tool's path
length from t_cut until its speed stays below 1 mm/s, or until the leader follows again (a
set-point came back before rest), whichever is first.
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


def reach_m(v0: float, accel: float, v_max: float, t: float) -> float:
    """Distance in t from speed v0 gaining at most ``accel`` up to ``v_max`` (docstring)."""
    if v0 >= v_max or accel <= 0:
        return v0 * t
    t1 = (v_max - v0) / accel
    if t1 >= t:
        return v0 * t + 0.5 * accel * t * t
    return v0 * t1 + 0.5 * accel * t1 * t1 + v_max * (t - t1)


def stop_figures(cell: Any, leader_robot: Any, trace: np.ndarray, stops: list[Any],
                 resumes_s: list[float]) -> list[StopFigure]:
    """Args: trace: the emulated leader's (t, q_actual, q_command) rows; stops: the dead-man's
    :class:`~stereotrack.cell.dead_man.StopEvent` (times on the trace's clock); resumes_s: when
    the leader followed again."""
    from stereotrack.cell.assemble import OPERATOR_ACCEL_M_S2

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
    v_max = cell.operator.max_speed_m_s
    out = []
    for ev in stops:
        t_cut = max(float(t[0]), ev.t_s - t_dm)
        k_cut = min(int(np.searchsorted(t, t_cut)), speed.size - 1)
        k0 = max(0, k_cut - 1)
        v0 = float(speed[k0])
        k_stop = min(int(np.searchsorted(t, ev.t_s)), speed.size - 1)
        ks0 = max(0, k_stop - 1)
        qdot = (q_cmd[k_stop] - q_cmd[ks0]) / dt[ks0] if k_stop > ks0 else np.zeros(n)
        J = leader_robot.camera_state(q_cmd[k_stop]).J_world[:3]
        braking = float(np.sum(np.linalg.norm(J, axis=0) * qdot**2 / (2.0 * a)))
        bound = reach_m(v0, OPERATOR_ACCEL_M_S2, v_max, t_dm + 2 * T + SERVO_LAG_S) + braking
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
