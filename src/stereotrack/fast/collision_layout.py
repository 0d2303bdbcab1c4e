"""A collision model packed into arrays for the compiled distances (:mod:`cell_distance`).

:func:`pack_collision` reads a :class:`~stereotrack.collision.model.CollisionModel` (Pinocchio
model of both arms, coal geometry) once, into

* ``joints`` (J, 19): per joint of the joined model, in configuration order (the follower's
  first): parent joint (-1: the world), placement in the parent's frame R (9, row major) and
  t (3), the unit axis (3), and its lever L (m): a bound, in every configuration, on the
  distance from the joint's origin of any point of the capsules it carries,

      L_j = max over the capsules g below j of  max(|a_g|, |b_g|) + sum |t_i|

  (a_g, b_g the segment's end points in its joint's frame, the sum over the joints from g's
  joint up to, not including, j: the triangle inequality along the chain). Turning joint j by
  dq moves such a point by at most |dq| L_j. Then the axis code (+-k where the axis is +-e_k,
  else 0) and 1 where the placement rotation is the identity (the forward kinematics' short
  cuts). Each arm's base pose is in its first joint's placement, as in the joined Pinocchio
  model;
* ``geoms`` (G, 20): per geometry object, ``G_KIND`` (``CAPSULE``, ``HALFSPACE``, ``BOX``),
  ``G_JOINT`` (the carrying joint, -1: fixed in the world), ``G_RADIUS``, ``G_OWNER`` (0
  follower, 1 leader, 2 cell); a capsule's segment end points in its joint's frame (``G_A``,
  ``G_B``: coal's capsule is centred on its placement, along the local z, +-halfLength); a
  half-space's world normal (``G_A``) and offset (``G_B``: n . x <= offset is solid); a box's
  world centre (``G_A``), half sides (``G_B``) and rotation (``G_R``, 9); a capsule's
  half length in ``G_HALF``;
* ``pairs`` (P, 2) int64: geometry indices; the first of a pair is always a capsule of an arm.

Only capsules on the arms and half-spaces and boxes fixed in the world are supported (the
package's cells); anything else is an InvalidInputError, and the caller keeps the reference.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import NamedTuple

import coal
import numpy as np

from stereotrack.collision.model import CollisionModel
from stereotrack.errors import InvalidInputError

__all__ = ["BOX", "CAPSULE", "HALFSPACE", "CollisionArrays", "pack_collision"]

CAPSULE, HALFSPACE, BOX = 0, 1, 2
G_KIND, G_JOINT, G_RADIUS, G_OWNER, G_A, G_B, G_R, G_HALF = 0, 1, 2, 3, 4, 7, 10, 19
G_SIZE = 20
OWNERS = {"follower": 0, "leader": 1, "cell": 2}


class CollisionArrays(NamedTuple):
    joints: np.ndarray
    """(J, 19) the joined kinematic tree (module docstring)."""
    geoms: np.ndarray
    """(G, 20) the geometry (module docstring)."""
    pairs: np.ndarray
    """(P, 2) int64 geometry indices."""
    n_follower: int
    """Joints of the follower (the first n_follower of q)."""


def _joint_rows(model: CollisionModel) -> np.ndarray:
    pm = model.model
    rows = np.zeros((pm.njoints - 1, 19))
    for jid in range(1, pm.njoints):
        joint = pm.joints[jid]
        if joint.nq != 1 or joint.nv != 1 or joint.idx_q != jid - 1:
            raise InvalidInputError("collision model", "one revolute joint per q, in order",
                                    f"joint {pm.names[jid]}")
        data = joint.createData()
        joint.calc(data, np.zeros(1))
        S = np.asarray(data.S, dtype=float).reshape(6)
        if np.linalg.norm(S[:3]) > 1e-12 or abs(np.linalg.norm(S[3:]) - 1.0) > 1e-12:
            raise InvalidInputError("collision model", "revolute joints", f"{pm.names[jid]}")
        placement = pm.jointPlacements[jid]
        rows[jid - 1, 0] = pm.parents[jid] - 1
        rows[jid - 1, 1:10] = np.asarray(placement.rotation).ravel()
        rows[jid - 1, 10:13] = np.asarray(placement.translation)
        rows[jid - 1, 13:16] = S[3:]
        for k in range(3):  # exactly +-e_k: the short cut gives the same numbers
            if abs(S[3 + k]) == 1.0 and np.count_nonzero(S[3:]) == 1:
                rows[jid - 1, 17] = np.copysign(k + 1, S[3 + k])
        rows[jid - 1, 18] = float(np.array_equal(np.asarray(placement.rotation), np.eye(3)))
    return rows


def _geometry_row(model: CollisionModel, index: int) -> np.ndarray:
    obj = model.geometry_model.geometryObjects[index]
    info = model.geometries[index]
    shape = obj.geometry
    M = obj.placement
    R = np.asarray(M.rotation)
    t = np.asarray(M.translation)
    row = np.zeros(G_SIZE)
    row[G_JOINT] = int(obj.parentJoint) - 1
    row[G_OWNER] = OWNERS[info.owner]
    if isinstance(shape, coal.Capsule):
        row[G_KIND] = CAPSULE
        row[G_RADIUS] = shape.radius
        half = R[:, 2] * shape.halfLength
        row[G_A:G_A + 3] = t - half
        row[G_B:G_B + 3] = t + half
        row[G_HALF] = shape.halfLength
        return row
    if obj.parentJoint != 0:
        raise InvalidInputError(f"geometry {info.name}", "a capsule on a moving link",
                                type(shape).__name__)
    if isinstance(shape, coal.Halfspace):
        n = R @ np.asarray(shape.n, dtype=float)
        row[G_KIND] = HALFSPACE
        row[G_A:G_A + 3] = n
        row[G_B] = float(shape.d) + float(n @ t)
    elif isinstance(shape, coal.Box):
        row[G_KIND] = BOX
        row[G_A:G_A + 3] = t
        row[G_B:G_B + 3] = np.asarray(shape.halfSide, dtype=float)
        row[G_R:G_R + 9] = R.ravel()
    else:
        raise InvalidInputError(f"geometry {info.name}", "a capsule, half-space or box",
                                type(shape).__name__)
    return row


def _levers_into(joints: np.ndarray, geoms: np.ndarray) -> None:
    """joints[:, 16] = L_j (module docstring)."""
    for g in geoms:
        if g[G_KIND] != CAPSULE or g[G_JOINT] < 0:
            continue
        reach = max(float(np.linalg.norm(g[G_A:G_A + 3])), float(np.linalg.norm(g[G_B:G_B + 3])))
        j = int(g[G_JOINT])
        while j >= 0:
            joints[j, 16] = max(joints[j, 16], reach)
            reach += float(np.linalg.norm(joints[j, 10:13]))
            j = int(joints[j, 0])


def pack_collision(model: CollisionModel,
                   pairs: Sequence[tuple[int, int]] | np.ndarray | None = None
                   ) -> CollisionArrays:
    """The arrays of ``model`` (see the module docstring); ``pairs``: default the model's."""
    joints = _joint_rows(model)
    geoms = np.array([_geometry_row(model, i) for i in range(len(model.geometries))]
                     ).reshape(-1, G_SIZE)
    _levers_into(joints, geoms)
    P = np.asarray(model.pair_geometries if pairs is None else pairs, dtype=np.int64
                   ).reshape(-1, 2)
    for a, b in P:
        if geoms[a, G_KIND] != CAPSULE:
            raise InvalidInputError("collision pair", "a capsule first",
                                    f"{model.geometries[a].name} / {model.geometries[b].name}")
    return CollisionArrays(np.ascontiguousarray(joints), np.ascontiguousarray(geoms),
                           np.ascontiguousarray(P), model.n_follower)
