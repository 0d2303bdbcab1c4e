"""The compiled twin of :class:`stereotrack.collision.distances.CellDistances`.

:class:`FastCellDistances` has the reference's interface (``update``, ``distances_m``,
``minimum``, ``pair``, ``pairs``) and its results (tested against Pinocchio + coal: capsule
pairs to 1e-9 m), computed by :mod:`stereotrack.fast.cell_distance` on the model's packed
arrays; :func:`fast_clearance_m` is :func:`stereotrack.collision.clearance.clearance_m` over a
whole run in one kernel call. A model the compiled path cannot represent (a mesh, a shape
other than capsule / half-space / box) raises InvalidInputError from :func:`pack_collision`.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from stereotrack.collision.distances import PairDistance
from stereotrack.collision.model import CollisionModel
from stereotrack.errors import InvalidInputError
from stereotrack.fast.cell_distance import (
    FRAME_WIDTH,
    SCRATCH_SIZE,
    cell_distances_into,
    clearance_batch,
    clearance_batch_parallel,
    pair_extremes_batch,
    pair_rate_into,
)
from stereotrack.fast.collision_layout import CollisionArrays, pack_collision
from stereotrack.fast.compile_cache import warm

__all__ = ["FastCellDistances", "fast_clearance", "fast_clearance_m", "pair_extremes"]


class FastCellDistances:
    """Per-cycle distance queries, compiled (not thread-safe: owns its scratch)."""

    def __init__(self, model: CollisionModel,
                 pairs: Sequence[tuple[int, int]] | np.ndarray | None = None) -> None:
        self.model = model
        self.arrays: CollisionArrays = pack_collision(model, pairs)
        a = self.arrays
        self.frames = np.zeros((a.joints.shape[0], FRAME_WIDTH))
        self.ends = np.zeros((a.geoms.shape[0], 10))
        self.out = np.zeros((a.pairs.shape[0], 11))
        self.scratch = np.zeros(SCRATCH_SIZE)
        self._argmin = -1
        self._jd = np.zeros(a.n_follower)
        self._zero_leader = np.zeros(max(model.n_leader, 1))
        q = np.zeros(a.joints.shape[0])
        warm(cell_distances_into, (a.joints, a.geoms, a.pairs, q, self.frames, self.ends,
                                   self.out, self.scratch, np.inf), "compiled collision distances")

    @property
    def n_pairs(self) -> int:
        return int(self.arrays.pairs.shape[0])

    def update(self, q_rad: np.ndarray, cutoff_m: float = np.inf) -> None:
        """FK, capsule placements and every pair's distance at q (all joints of the model).

        With a finite ``cutoff_m`` only the pairs that may be closer than it (and the closest
        pair) are exact; the others hold a lower bound (:func:`cell_distances_into`).
        """
        a = self.arrays
        self._argmin = int(cell_distances_into(a.joints, a.geoms, a.pairs,
                                               np.ascontiguousarray(q_rad, dtype=np.float64),
                                               self.frames, self.ends, self.out, self.scratch,
                                               float(cutoff_m)))

    def distances_m(self) -> np.ndarray:
        """(P,) signed distances at the last update."""
        return self.out[:, 0].copy()

    def minimum(self) -> tuple[int, float]:
        """(pair index, distance) of the closest pair at the last update."""
        if self._argmin < 0:
            return -1, float("inf")
        return self._argmin, float(self.out[self._argmin, 0])

    def pair(self, i: int, q_dot_leader_rad_s: np.ndarray | None = None) -> PairDistance:
        """Pair i's witness points, normal, distance Jacobian and obstacle rate."""
        a = self.arrays
        q_dot = (self._zero_leader if q_dot_leader_rad_s is None
                 else np.ascontiguousarray(q_dot_leader_rad_s, dtype=np.float64))
        rate = pair_rate_into(a.joints, a.geoms, a.pairs, self.frames, self.out, int(i),
                              a.n_follower, q_dot, self._jd)
        row = self.out[i]
        return PairDistance(int(i), float(row[0]), row[1:4].copy(), row[4:7].copy(),
                            row[7:10].copy(), self._jd.copy(), float(rate))

    def pairs(self, indices: Sequence[int], q_dot_leader_rad_s: np.ndarray | None = None
              ) -> list[PairDistance]:
        return [self.pair(int(i), q_dot_leader_rad_s) for i in indices]


PARALLEL_FROM_ROWS = 2000
"""From this many rows on, :func:`fast_clearance` runs over numba's threads."""


def fast_clearance(distances: FastCellDistances, q_rad: np.ndarray, threads: bool = True
                   ) -> tuple[np.ndarray, np.ndarray]:
    """(clearance (K,), closest pair (K,) int64) for the rows of q (K, all joints); with
    ``threads``, from ``PARALLEL_FROM_ROWS`` rows on in chunks over numba's threads (the same
    numbers; not from two threads at once: numba's thread pool is not reentrant)."""
    a = distances.arrays
    Q = np.ascontiguousarray(q_rad, dtype=np.float64)
    if Q.ndim != 2 or Q.shape[1] != a.joints.shape[0]:
        raise InvalidInputError("q_rad", f"(K, {a.joints.shape[0]})", f"{Q.shape}")
    clearance = np.empty(Q.shape[0])
    closest = np.empty(Q.shape[0], dtype=np.int64)
    args = (a.joints, a.geoms, a.pairs)
    scratch = (distances.frames, distances.ends, distances.out, distances.scratch)
    if threads and Q.shape[0] >= PARALLEL_FROM_ROWS:
        import numba

        chunk = max(256, Q.shape[0] // (4 * numba.get_num_threads()))
        warm(clearance_batch_parallel, (*args, Q[:0], chunk, clearance[:0], closest[:0]),
             "compiled clearance (threads)")
        clearance_batch_parallel(*args, Q, chunk, clearance, closest)
        return clearance, closest
    warm(clearance_batch, (*args, Q[:0], *scratch, clearance[:0], closest[:0]),
         "compiled clearance")
    clearance_batch(*args, Q, *scratch, clearance, closest)
    return clearance, closest


def fast_clearance_m(model: CollisionModel, q_follower_rad: np.ndarray,
                     q_leader_rad: np.ndarray | None = None) -> np.ndarray:
    """:func:`stereotrack.collision.clearance.clearance_m`, compiled."""
    from stereotrack.collision.clearance import joint_rows

    return fast_clearance(FastCellDistances(model), joint_rows(model, q_follower_rad,
                                                               q_leader_rad))[0]


def pair_extremes(distances: FastCellDistances, q_rad: np.ndarray
                  ) -> tuple[np.ndarray, np.ndarray]:
    """(lowest (P,), highest (P,)) distance of every pair over the rows of q (K, all joints)."""
    a = distances.arrays
    Q = np.ascontiguousarray(q_rad, dtype=np.float64)
    if Q.ndim != 2 or Q.shape[1] != a.joints.shape[0]:
        raise InvalidInputError("q_rad", f"(K, {a.joints.shape[0]})", f"{Q.shape}")
    P = a.pairs.shape[0]
    lowest, highest = np.empty(P), np.empty(P)
    args = (a.joints, a.geoms, a.pairs)
    scratch = (distances.frames, distances.ends, distances.out, distances.scratch)
    warm(pair_extremes_batch, (*args, Q[:0], *scratch, lowest, highest),
         "compiled pair extremes")
    pair_extremes_batch(*args, Q, *scratch, lowest, highest)
    return lowest, highest
