"""The clearance of a run: the smallest distance between the follower and the leader or the cell.

    clearance(t_k) = min over pairs i of d_i(q_follower(t_k), q_leader(t_k))

over the pairs of a :class:`~stereotrack.collision.model.CollisionModel` (every follower capsule
against every leader capsule and cell object, signed: negative is a penetration depth). It is
computed after the fact from the recorded joints, for a run with or without avoidance alike:
one Pinocchio/coal ``computeDistances`` per sample (the minimum pair is its return value).

:func:`cell_collision_model` builds the model a simulator cell uses: its follower (with the
stereo camera) and leader, and the package's default cell file.
"""

from __future__ import annotations

from functools import lru_cache
from typing import NamedTuple

import numpy as np
import pinocchio as pin

from stereotrack.collision.cell_file import CellDescription, default_cell
from stereotrack.collision.model import CollisionModel
from stereotrack.errors import InvalidInputError
from stereotrack.robot import Robot

__all__ = ["Clearance", "cell_collision_model", "clearance_m", "joint_rows", "min_clearance"]


class Clearance(NamedTuple):
    min_m: float
    """The smallest clearance over the run (inf without pairs)."""
    index: int
    """The sample where it happens (-1 without samples or pairs)."""
    pair: tuple[str, str]
    """The geometry pair there."""


@lru_cache(maxsize=1)
def _default_cell() -> CellDescription:
    return default_cell()


def cell_collision_model(follower: Robot, leader: Robot | None,
                         cell: CellDescription | None = None) -> CollisionModel:
    """The collision model of a cell (default: the cell file shipped with the package)."""
    return CollisionModel(follower, leader, _default_cell() if cell is None else cell)


def joint_rows(model: CollisionModel, q_follower_rad: np.ndarray,
               q_leader_rad: np.ndarray | None) -> np.ndarray:
    """(K, nq) rows [q_follower; q_leader] (the leader at rest if None), validated."""
    Qf = np.asarray(q_follower_rad, dtype=float)
    if Qf.ndim != 2 or Qf.shape[1] != model.n_follower:
        raise InvalidInputError("q_follower_rad", f"(K, {model.n_follower})", f"{Qf.shape}")
    if model.n_leader == 0:
        return Qf
    if q_leader_rad is None:
        Ql = np.tile(model.q_leader_rest_rad, (Qf.shape[0], 1))
    else:
        Ql = np.asarray(q_leader_rad, dtype=float)
        if Ql.shape != (Qf.shape[0], model.n_leader):
            raise InvalidInputError("q_leader_rad", f"({Qf.shape[0]}, {model.n_leader})",
                                    f"{Ql.shape}")
    return np.hstack([Qf, Ql])


def clearance_m(model: CollisionModel, q_follower_rad: np.ndarray,
                q_leader_rad: np.ndarray | None = None) -> np.ndarray:
    """(K,) clearance at each sample (rows of q; the leader at rest if its joints are None)."""
    Q = joint_rows(model, q_follower_rad, q_leader_rad)
    out = np.full(Q.shape[0], np.inf)
    if model.n_pairs == 0:
        return out
    results = list(model.geometry_data.distanceResults)
    m, d, gm, gd = model.model, model.data, model.geometry_model, model.geometry_data
    for k in range(Q.shape[0]):
        i = pin.computeDistances(m, d, gm, gd, Q[k])
        out[k] = results[i].min_distance
    return out


def min_clearance(model: CollisionModel, q_follower_rad: np.ndarray,
                  q_leader_rad: np.ndarray | None = None) -> Clearance:
    """The smallest clearance of a run, where it happens and between which geometry."""
    c = clearance_m(model, q_follower_rad, q_leader_rad)
    if c.size == 0 or model.n_pairs == 0:
        return Clearance(float("inf"), -1, ("", ""))
    k = int(np.argmin(c))
    Q = joint_rows(model, q_follower_rad, q_leader_rad)
    i = pin.computeDistances(model.model, model.data, model.geometry_model,
                             model.geometry_data, Q[k])
    return Clearance(float(c[k]), k, model.pair_names[i])
