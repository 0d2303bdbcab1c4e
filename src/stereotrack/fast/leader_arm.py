"""The leader arm's resolved-rate tracking loop (:mod:`stereotrack.sim.leader_arm`), compiled.

The same law, step for step, as :func:`stereotrack.sim.leader_arm.track_reference`:

    q_dot = Jv^T (Jv Jv^T + lambda^2 I)^-1 v_cmd - (I - Jp Jv) c,   v_cmd = r_dot + K (r - p),
    c = centring_gain (q - mid) / h^2,

scaled as a whole to the speed limits, q clipped to the range, with the forward kinematics of
:func:`stereotrack.fast.kinematics.camera_state_into` (the leader's tool0 frame). Tested against
the Python loop to 1e-9.
"""

from __future__ import annotations

import numpy as np

from stereotrack.controller import PointingController
from stereotrack.errors import InvalidInputError
from stereotrack.fast.compile_cache import warm
from stereotrack.fast.jit import kernel
from stereotrack.fast.kinematics import camera_state_into
from stereotrack.fast.layout import pack_params
from stereotrack.robot import Robot
from stereotrack.tasks import StereographicTask

__all__ = ["LeaderArmLoop", "track_reference_fast"]


@kernel
def leader_kernel(params, q, dt, r, r_dot, gain, damping2, mid, inv_h2, v_max, lower, upper,
                  Q, P, V):
    """Rows 0 .. K-1 of the slices given, from the joints q (n,), which end as the next row's."""
    n = q.shape[0]
    K = r.shape[0]
    x = np.empty(3)
    R = np.empty((3, 3))
    J = np.empty((6, n))
    Rj = np.empty((3 * n, 3))
    pj = np.empty((n, 3))
    aj = np.empty((n, 3))
    G = np.empty((3, 3))
    Ginv = np.empty((3, 3))
    Jp = np.empty((n, 3))
    v_cmd = np.empty(3)
    c = np.empty(n)
    Jvc = np.empty(3)
    q_dot = np.empty(n)
    for k in range(K):
        camera_state_into(params, q, x, R, J, Rj, pj, aj)
        for a in range(3):
            v_cmd[a] = r_dot[k, a] + gain * (r[k, a] - x[a])
            for b in range(3):
                s = 0.0
                for i in range(n):
                    s += J[a, i] * J[b, i]
                G[a, b] = s + (damping2 if a == b else 0.0)
        # 3x3 inverse by cofactors (G is symmetric positive definite)
        c00 = G[1, 1] * G[2, 2] - G[1, 2] * G[2, 1]
        c01 = G[1, 2] * G[2, 0] - G[1, 0] * G[2, 2]
        c02 = G[1, 0] * G[2, 1] - G[1, 1] * G[2, 0]
        det = G[0, 0] * c00 + G[0, 1] * c01 + G[0, 2] * c02
        Ginv[0, 0] = c00 / det
        Ginv[1, 0] = c01 / det
        Ginv[2, 0] = c02 / det
        Ginv[0, 1] = (G[0, 2] * G[2, 1] - G[0, 1] * G[2, 2]) / det
        Ginv[1, 1] = (G[0, 0] * G[2, 2] - G[0, 2] * G[2, 0]) / det
        Ginv[2, 1] = (G[0, 1] * G[2, 0] - G[0, 0] * G[2, 1]) / det
        Ginv[0, 2] = (G[0, 1] * G[1, 2] - G[0, 2] * G[1, 1]) / det
        Ginv[1, 2] = (G[0, 2] * G[1, 0] - G[0, 0] * G[1, 2]) / det
        Ginv[2, 2] = (G[0, 0] * G[1, 1] - G[0, 1] * G[1, 0]) / det
        for i in range(n):
            for b in range(3):
                s = 0.0
                for a in range(3):
                    s += J[a, i] * Ginv[a, b]
                Jp[i, b] = s
            c[i] = inv_h2[i] * (q[i] - mid[i])
        for a in range(3):
            s = 0.0
            for i in range(n):
                s += J[a, i] * c[i]
            Jvc[a] = s
        ratio = 0.0
        for i in range(n):
            s = -c[i]
            for b in range(3):
                s += Jp[i, b] * (v_cmd[b] + Jvc[b])
            q_dot[i] = s
            ratio = max(ratio, abs(s) / v_max[i])
        if ratio > 1.0:
            for i in range(n):
                q_dot[i] /= ratio
        for a in range(3):
            P[k, a] = x[a]
            s = 0.0
            for i in range(n):
                s += J[a, i] * q_dot[i]
            V[k, a] = s
        for i in range(n):
            Q[k, i] = q[i]
            q[i] = min(max(q[i] + q_dot[i] * dt[k], lower[i]), upper[i])


class LeaderArmLoop:
    """The loop over a run's samples, a block of rows at a time (the joints carried from one
    block to the next: the blocks together compute the whole run's numbers)."""

    def __init__(self, leader: Robot, q0_rad: np.ndarray, t_s: np.ndarray, r_world_m: np.ndarray,
                 r_dot_world_m_s: np.ndarray, *, gain_per_s: float, centring_gain_per_s: float,
                 damping: float) -> None:
        params = pack_params(PointingController(leader, StereographicTask()))
        K, n = t_s.size, leader.n_joints
        dt = np.diff(t_s, append=t_s[-1]) if K else np.zeros(0)
        mid = 0.5 * (leader.upper_rad + leader.lower_rad)
        inv_h2 = centring_gain_per_s / (0.5 * (leader.upper_rad - leader.lower_rad)) ** 2
        self.q_rad, self.p_world_m, self.v_world_m_s = (np.empty((K, n)), np.empty((K, 3)),
                                                        np.empty((K, 3)))
        self._q = np.array(q0_rad, dtype=float)
        self._r = np.ascontiguousarray(r_world_m, dtype=float)
        self._r_dot = np.ascontiguousarray(r_dot_world_m_s, dtype=float)
        self._dt = dt
        self._params = params
        self._settings = (float(gain_per_s), float(damping) ** 2, mid, inv_h2,
                          leader.speed_limit_rad_s, leader.lower_rad, leader.upper_rad)
        self._next = 0
        warm(leader_kernel, (params, self._q.copy(), dt[:0], self._r[:0], self._r_dot[:0],
                             *self._settings, self.q_rad[:0], self.p_world_m[:0],
                             self.v_world_m_s[:0]), "leader arm kernel")

    def run(self, k0: int, k1: int) -> None:
        """Rows k0 .. k1 - 1 (k0: the row after the last block's)."""
        if k0 != self._next:
            raise InvalidInputError("leader block", f"rows from {self._next}", f"from {k0}")
        leader_kernel(self._params, self._q, self._dt[k0:k1], self._r[k0:k1],
                      self._r_dot[k0:k1], *self._settings, self.q_rad[k0:k1],
                      self.p_world_m[k0:k1], self.v_world_m_s[k0:k1])
        self._next = k1


def track_reference_fast(
    leader: Robot, q0_rad: np.ndarray, t_s: np.ndarray, r_world_m: np.ndarray,
    r_dot_world_m_s: np.ndarray, *, gain_per_s: float, centring_gain_per_s: float,
    damping: float,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(q (K, n), p (K, 3), v (K, 3)); arguments as the reference (q0 already validated)."""
    loop = LeaderArmLoop(leader, q0_rad, t_s, r_world_m, r_dot_world_m_s, gain_per_s=gain_per_s,
                         centring_gain_per_s=centring_gain_per_s, damping=damping)
    loop.run(0, t_s.size)
    return loop.q_rad, loop.p_world_m, loop.v_world_m_s
