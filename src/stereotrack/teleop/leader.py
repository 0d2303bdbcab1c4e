"""The leader arm, one control period at a time: a Cartesian velocity resolved on its joints.

The same resolved-rate law as the batch simulator (:mod:`stereotrack.sim.leader_arm`), with
the end-effector velocity command coming from an input device (teleoperation) or from a
reference r(t):

    v_cmd = v_operator                                  (teleoperation)
    v_cmd = r_dot + K (r - p)                           (a reference motion)
    q_dot = Jv^T (Jv Jv^T + lambda^2 I)^-1 v_cmd + (I - Jv+ Jv) F_centre,

in the leader's base frame, with joint-range centring F_centre = -k (q - q_mid) / h^2 in the
null space. Limits, every period T:

* workspace: a command component that would push p out of the box ``workspace_world_m``
  (world frame) is dropped, so the operator can slide along a wall of the box;
* joint range: a joint whose increment would pass its range is held at the boundary and the
  velocity is resolved again on the other joints (as the follower's controller does);
* joint speed: the whole q_dot is scaled down to ``speed_limit_fraction`` of the limits.

p is the end effector (the leader's ``tool0`` origin), the point the follower looks at.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from stereotrack.errors import InvalidInputError
from stereotrack.robot import Robot

__all__ = ["LeaderState", "ResolvedRateLeader"]

_DAMPING = 1e-2


class LeaderState(NamedTuple):
    q_rad: np.ndarray
    """(n,) joints."""
    p_world_m: np.ndarray
    """(3,) end effector: the target."""
    v_world_m_s: np.ndarray
    """(3,) end-effector velocity over the last period (Jv q_dot)."""


class ResolvedRateLeader:
    """A leader arm advanced by :meth:`step` (see module docstring).

    Args:
        leader: the leader robot (its base placed in the cell).
        q0_rad: start joints (validated).
        gain_per_s: K, for reference tracking.
        centring_gain_per_s: k of the joint-range centring.
        speed_limit_fraction: share of the joint speed limits used.
        workspace_world_m: optional (lower (3,), upper (3,)) box for the end effector.
    """

    def __init__(
        self,
        leader: Robot,
        q0_rad: np.ndarray,
        *,
        gain_per_s: float = 20.0,
        centring_gain_per_s: float = 0.2,
        speed_limit_fraction: float = 1.0,
        workspace_world_m: tuple[np.ndarray, np.ndarray] | None = None,
    ) -> None:
        if not (0.0 < speed_limit_fraction <= 1.0):
            raise InvalidInputError("speed_limit_fraction", "a value in (0, 1]",
                                    f"{speed_limit_fraction}")
        for name, v in (("gain_per_s", gain_per_s), ("centring_gain_per_s", centring_gain_per_s)):
            if not (np.isfinite(v) and v >= 0):
                raise InvalidInputError(name, "a finite value >= 0", f"{v}")
        self.leader = leader
        self._arm = leader.placed(np.eye(4))  # base frame: no transform in the loop
        self._R_wb = leader.T_world_base[:3, :3].copy()
        self._t_wb = leader.T_world_base[:3, 3].copy()
        self.gain_per_s = float(gain_per_s)
        self._mid = 0.5 * (leader.upper_rad + leader.lower_rad)
        self._inv_h2 = centring_gain_per_s / (0.5 * (leader.upper_rad - leader.lower_rad)) ** 2
        self._v_max = leader.speed_limit_rad_s * speed_limit_fraction
        self._box = None
        if workspace_world_m is not None:
            lo, hi = (np.asarray(b, dtype=float).reshape(3) for b in workspace_world_m)
            if not (np.all(np.isfinite(lo)) and np.all(np.isfinite(hi)) and np.all(lo < hi)):
                raise InvalidInputError("workspace_world_m", "finite lower < upper corners",
                                        f"{lo.tolist()}, {hi.tolist()}")
            self._box = (lo, hi)
        self.reset(q0_rad)

    def reset(self, q0_rad: np.ndarray) -> LeaderState:
        q = self.leader.check_joints(q0_rad, "leader q0_rad").copy()
        self._q = q
        self._state = LeaderState(q.copy(), self._ee_world(q), np.zeros(3))
        return self._state

    @property
    def state(self) -> LeaderState:
        return self._state

    def _ee_world(self, q: np.ndarray) -> np.ndarray:
        return self._R_wb @ self._arm.camera_pose(q)[0] + self._t_wb

    def step(self, period_s: float, v_world_m_s: np.ndarray | None = None,
             r_world_m: np.ndarray | None = None) -> LeaderState:
        """Advance one period: velocity command v (and, if given, track the reference r)."""
        q = self._q
        x_base, _, J = self._arm.camera_state(q)
        p_world = self._R_wb @ x_base + self._t_wb
        v = np.zeros(3) if v_world_m_s is None else np.asarray(v_world_m_s, dtype=float)
        if r_world_m is not None:
            v = v + self.gain_per_s * (np.asarray(r_world_m, dtype=float) - p_world)
        if self._box is not None:
            lo, hi = self._box
            v = np.where(((p_world >= hi) & (v > 0)) | ((p_world <= lo) & (v < 0)), 0.0, v)
        Jv = J[:3]
        q_dot = self._resolve(q, Jv, self._R_wb.T @ v, period_s)
        ratio = float(np.max(np.abs(q_dot) / self._v_max))
        if ratio > 1.0:
            q_dot = q_dot / ratio
        q_next = np.clip(q + q_dot * period_s, self.leader.lower_rad, self.leader.upper_rad)
        self._q = q_next
        self._state = LeaderState(q_next.copy(), self._ee_world(q_next),
                                  self._R_wb @ (Jv @ q_dot))
        return self._state

    def _resolve(self, q: np.ndarray, Jv: np.ndarray, v_base: np.ndarray, T: float
                 ) -> np.ndarray:
        """Damped resolved rate with centring; joints that would leave their range held."""
        n = q.shape[0]
        lo = np.minimum((self.leader.lower_rad - q) / T, 0.0)
        hi = np.maximum((self.leader.upper_rad - q) / T, 0.0)
        free = np.ones(n, dtype=bool)
        fixed = np.zeros(n)
        centring = -self._inv_h2 * (q - self._mid)
        damping = np.eye(3) * _DAMPING**2
        q_dot = fixed
        for _ in range(n):
            Jf = Jv[:, free]
            Jp = Jf.T @ np.linalg.inv(Jf @ Jf.T + damping)
            sol = Jp @ (v_base - Jv @ fixed)
            sol += centring[free] - Jp @ (Jf @ centring[free])
            q_dot = fixed.copy()
            q_dot[free] = sol
            over = np.where(free, np.maximum(q_dot - hi, lo - q_dot), 0.0)
            worst = int(np.argmax(over))
            if over[worst] <= 1e-12:
                break
            free[worst] = False
            fixed[worst] = hi[worst] if q_dot[worst] > hi[worst] else lo[worst]
        return q_dot
