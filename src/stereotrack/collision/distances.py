"""Distances, closest points and distance Jacobians of the collision pairs, each control cycle.

One call per cycle to :meth:`CellDistances.update` with q = [q_follower; q_leader] runs
Pinocchio's forward kinematics and joint Jacobians (``computeJointJacobians``), places the
geometry (``updateGeometryPlacements``) and lets coal compute every pair's signed distance and
witness points (``computeDistances``). Then, for a pair i with follower point a_i and obstacle
point b_i (world, m):

    n_i = (a_i - b_i) / |a_i - b_i|        unit normal from the obstacle to the follower
    d_i_dot = n_i . (v(a_i) - v(b_i)) = Jd_i q_dot_follower + d_obs_i
    Jd_i = n_i^T Jv_a + (a_i x n_i)^T Jw_a        (1 x n, m/rad: the distance Jacobian)
    d_obs_i = -(n_i^T Jv_b + (b_i x n_i)^T Jw_b) q_dot_leader     (m/s: the leader's share)

with [Jv; Jw] the WORLD-frame Jacobian of the joint carrying the geometry (the velocity of the
point at the world origin and the angular velocity, so v(a) = Jv q_dot + Jw q_dot x a).
A cell object does not move (d_obs = 0).

Degenerate cases (touching or overlapping geometry): with d_i <= ``CONTACT_M`` the witness points
coincide or cross, and n_i is coal's contact normal (reversed to point at the follower);
where coal gives none (concentric shapes), n_i is the direction from the obstacle's centre to
the follower geometry's centre, and world +z if those coincide too. The distance is signed
(negative: penetration depth), so the controller can tell "how deep" and push apart.
"""

from __future__ import annotations

import operator
from collections.abc import Sequence
from typing import NamedTuple

import numpy as np
import pinocchio as pin

from stereotrack.collision.model import CollisionModel

__all__ = ["CONTACT_M", "CellDistances", "PairDistance"]

CONTACT_M = 1e-6
"""A pair this close (or overlapping) counts as in contact: its normal is coal's contact normal."""
_UP = np.array([0.0, 0.0, 1.0])


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Row-wise a x b for (k, 3) arrays (np.cross costs tens of microseconds per call here)."""
    out = np.empty_like(a)
    out[:, 0] = a[:, 1] * b[:, 2] - a[:, 2] * b[:, 1]
    out[:, 1] = a[:, 2] * b[:, 0] - a[:, 0] * b[:, 2]
    out[:, 2] = a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]
    return out


class PairDistance(NamedTuple):
    """One collision pair's distance and its first-order model."""

    pair: int
    """Index into ``CollisionModel.pair_names``."""
    distance_m: float
    """Signed distance (negative: penetration depth)."""
    p_follower_world_m: np.ndarray
    p_obstacle_world_m: np.ndarray
    normal_world: np.ndarray
    """Unit vector from the obstacle to the follower (the direction that increases d)."""
    jacobian_m_rad: np.ndarray
    """Jd (n_follower,): dd/dq_follower."""
    obstacle_rate_m_s: float
    """d_obs: dd/dt due to the leader's joint speeds (0 for cell objects)."""


class CellDistances:
    """Per-cycle distance queries on a :class:`CollisionModel` (not thread-safe: owns its data)."""

    def __init__(self, model: CollisionModel) -> None:
        self.model = model
        self._results = list(model.geometry_data.distanceResults)  # live views, read each cycle
        self._get_distance = operator.attrgetter("min_distance")
        self._q = np.zeros(model.nq)
        self._argmin = 0
        self._nf = model.n_follower
        self._J = np.zeros((6, model.nq))
        # the columns of data.J that move each joint (its support), as a mask over q
        self._support = np.zeros((model.model.njoints, model.nq), dtype=bool)
        for j in range(1, model.model.njoints):
            for k in model.model.supports[j]:
                if k > 0:
                    self._support[j, model.model.idx_vs[k]] = True

    # -- the cycle -----------------------------------------------------------------------------
    def update(self, q_rad: np.ndarray) -> None:
        """FK, Jacobians, geometry placements and all pair distances at q (12 joints)."""
        m = self.model
        pin.computeJointJacobians(m.model, m.data, q_rad)
        pin.updateGeometryPlacements(m.model, m.data, m.geometry_model, m.geometry_data)
        self._argmin = int(pin.computeDistances(m.geometry_model, m.geometry_data))
        self._q = q_rad
        self._J = m.data.J  # world-frame columns of every joint, valid until the next update

    def distances_m(self) -> np.ndarray:
        """(P,) signed distances of every pair at the last update."""
        return np.fromiter(map(self._get_distance, self._results), float, len(self._results))

    def minimum(self) -> tuple[int, float]:
        """(pair index, distance) of the closest pair at the last update."""
        if not self._results:
            return -1, float("inf")
        return self._argmin, float(self._results[self._argmin].min_distance)

    def pair(self, i: int, q_dot_leader_rad_s: np.ndarray | None = None) -> PairDistance:
        """Pair i's witness points, normal, distance Jacobian, obstacle rate (module docstring)."""
        return self.pairs([i], q_dot_leader_rad_s)[0]

    def pairs(self, indices: Sequence[int], q_dot_leader_rad_s: np.ndarray | None = None
              ) -> list[PairDistance]:
        """:meth:`pair` for several pairs at once (the Jacobian rows in one array operation)."""
        m = self.model
        k = len(indices)
        if k == 0:
            return []
        d = np.empty(k)
        a = np.empty((k, 3))
        b = np.empty((k, 3))
        for j, i in enumerate(indices):
            res = self._results[i]
            d[j] = res.min_distance
            a[j] = res.getNearestPoint1()
            b[j] = res.getNearestPoint2()
        gap = a - b
        norm = np.sqrt(np.einsum("ij,ij->i", gap, gap))
        n = gap / np.maximum(norm, 1e-300)[:, None]
        for j in np.flatnonzero(d <= CONTACT_M):
            i = indices[j]
            n[j] = self._contact_normal(i, np.array(self._results[i].normal))
        idx = np.asarray(indices, dtype=int)
        ja, jb = m.pair_joints[idx, 0], m.pair_joints[idx, 1]
        J = self._J
        nf = self._nf
        Jd = (n @ J[:3, :nf] + _cross(a, n) @ J[3:, :nf]) * self._support[ja, :nf]
        rates = np.zeros(k)
        if q_dot_leader_rad_s is not None and m.n_leader:
            rows = (n @ J[:3, nf:] + _cross(b, n) @ J[3:, nf:]) * self._support[jb, nf:]
            rates = -(rows @ q_dot_leader_rad_s) * (jb != 0)
        return [PairDistance(int(idx[j]), float(d[j]), a[j], b[j], n[j], Jd[j], float(rates[j]))
                for j in range(k)]

    def _contact_normal(self, i: int, coal_normal: np.ndarray) -> np.ndarray:
        # coal's normal points from object 1 (the follower) to object 2 (the obstacle)
        norm = float(np.linalg.norm(coal_normal))
        if norm > 1e-9:
            return -coal_normal / norm
        m = self.model
        oMg = m.geometry_data.oMg
        ga, gb = int(m.pair_geometries[i, 0]), int(m.pair_geometries[i, 1])
        c = np.array(oMg[ga].translation) - np.array(oMg[gb].translation)
        norm = float(np.linalg.norm(c))
        return c / norm if norm > 1e-9 else _UP.copy()
