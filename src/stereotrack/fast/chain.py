"""The robot's kinematic chain as plain arrays, read from its Pinocchio model.

The compiled forward kinematics (:mod:`stereotrack.fast.kinematics`) needs only, for every
joint i (0-based, in configuration order):

* ``parent[i]``: the joint it hangs from (-1: the robot's base);
* ``R_parent_joint[i]``, ``p_parent_joint_m[i]``: its placement in the parent joint's frame
  (Pinocchio's ``jointPlacements``), before the joint's own motion;
* ``axis_joint[i]``: the unit rotation axis in its own frame (revolute joints only);

and for the camera: the joint carrying it (``camera_joint``, -1 for the base) and its placement
in that joint's frame (``R_joint_camera``, ``p_joint_camera_m``), plus the base's pose in the
cell ``T_world_base``. With these, as in Pinocchio,

    T_world_joint[i] = T_world_joint[parent[i]] * T_parent_joint[i] * Rot(axis_i, q_i).

Only chains (or trees) of single-axis revolute joints with one configuration value each, in
joint order, are supported; anything else raises InvalidInputError.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from stereotrack.errors import InvalidInputError
from stereotrack.robot import Robot

__all__ = ["KinematicChain", "chain_from_robot"]


class KinematicChain(NamedTuple):
    """A revolute chain and its camera frame, as arrays (see the module docstring)."""

    parent: np.ndarray
    """(n,) int, -1 for the base."""
    R_parent_joint: np.ndarray
    """(n, 3, 3)."""
    p_parent_joint_m: np.ndarray
    """(n, 3)."""
    axis_joint: np.ndarray
    """(n, 3) unit axes."""
    camera_joint: int
    """The joint carrying the camera (-1: the base)."""
    R_joint_camera: np.ndarray
    """(3, 3)."""
    p_joint_camera_m: np.ndarray
    """(3,)."""
    T_world_base: np.ndarray
    """(4, 4)."""
    moves_camera: np.ndarray
    """(n,) bool: the joint lies between the base and the camera (its Jacobian column is
    nonzero)."""


def chain_from_robot(robot: Robot) -> KinematicChain:
    """Extract the chain of ``robot`` (its Pinocchio model, camera frame and base pose)."""
    model = robot.model
    n = robot.n_joints
    parent = np.empty(n, dtype=np.int64)
    R = np.empty((n, 3, 3))
    p = np.empty((n, 3))
    axis = np.empty((n, 3))
    for i in range(n):
        jid = i + 1
        joint = model.joints[jid]
        name = str(model.names[jid])
        if joint.nq != 1 or joint.nv != 1 or joint.idx_q != i or joint.idx_v != i:
            raise InvalidInputError("robot", "one configuration value per joint, in joint order",
                                    f"joint {name!r} ({joint.shortname()})")
        data = joint.createData()
        joint.calc(data, np.zeros(1))
        S = np.asarray(data.S, dtype=float).reshape(6)
        if np.linalg.norm(S[:3]) > 1e-12 or abs(np.linalg.norm(S[3:]) - 1.0) > 1e-12:
            raise InvalidInputError("robot", "revolute joints (the fast path)",
                                    f"joint {name!r} ({joint.shortname()})")
        parent[i] = int(model.parents[jid]) - 1
        placement = model.jointPlacements[jid]
        R[i] = placement.rotation
        p[i] = placement.translation
        axis[i] = S[3:]
    frame = model.frames[robot._frame_id]
    camera_joint = int(frame.parentJoint) - 1
    moves = np.zeros(n, dtype=bool)
    j = camera_joint
    while j >= 0:
        moves[j] = True
        j = int(parent[j])
    return KinematicChain(parent, R, p, axis, camera_joint,
                          np.array(frame.placement.rotation, dtype=float),
                          np.array(frame.placement.translation, dtype=float),
                          np.array(robot.T_world_base, dtype=float), moves)
