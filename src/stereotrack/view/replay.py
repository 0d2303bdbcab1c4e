"""A finished simulator run played back frame by frame (``simulate --view``).

Frame k of a :class:`~stereotrack.sim.SimResult` is t_k, q_k, the leader's q_k, the true p_k,
its angle error theta_k, |q_dot_k| / v_max (the speed commanded from t_k; zero at the last
sample) and the leader's speed |p_{k+1} - p_k| / T.
"""

from __future__ import annotations

import numpy as np

from stereotrack.sim.cell import LEADER_HOME_DEG
from stereotrack.sim.simulator import SimResult
from stereotrack.view.frame import ViewFrame

__all__ = ["ReplayRun"]


class ReplayRun:
    """Steps through a SimResult (same interface as :class:`~stereotrack.view.LiveRun`)."""

    def __init__(self, result: SimResult) -> None:
        self.result = result
        self.period_s = float(result.config.period_s)
        self.duration_s = float(result.t_s[-1])
        p = result.p_world_m
        speeds = np.linalg.norm(np.diff(p, axis=0), axis=1) / self.period_s
        self._leader_speed = np.append(speeds, speeds[-1] if speeds.size else 0.0)
        ratio = np.abs(result.q_dot_rad_s) / result.speed_limit_rad_s
        self._ratio = np.vstack([ratio, np.zeros((1, ratio.shape[1]))])
        self._leader_home = np.radians(LEADER_HOME_DEG)
        self.reset()

    def reset(self) -> None:
        self._k = 0

    @property
    def finished(self) -> bool:
        return self._k >= self.result.t_s.size

    @property
    def t_s(self) -> float:
        return float(self.result.t_s[min(self._k, self.result.t_s.size - 1)])

    def step(self) -> ViewFrame:
        k = min(self._k, self.result.t_s.size - 1)
        r = self.result
        q_leader = r.q_leader_rad[k] if r.q_leader_rad is not None else self._leader_home
        seen = r.p_measured_world_m[k] if k < r.p_measured_world_m.shape[0] else None
        self._k += 1
        return ViewFrame(float(r.t_s[k]), r.q_rad[k].copy(), np.array(q_leader, dtype=float),
                         r.p_world_m[k].copy(), float(r.angle_error_rad[k]),
                         self._ratio[k].copy(), float(self._leader_speed[k]), "ok",
                         None if seen is None else np.array(seen, dtype=float))
