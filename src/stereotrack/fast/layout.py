"""A controller's settings packed into one flat float64 array, the compiled kernels' input.

One array (not a structure of many) keeps the cost of calling a compiled kernel from Python
low: the dispatcher checks each argument's type, about 50 ns an array. Layout of ``params``:

* ``params[0:8]``: header, integers stored as floats: n, task id, task rows m, number of
  objectives, objective stride, camera joint (-1: the base), fallback flag.
* ``params[8:24]``: scalars (``S_*``): Kp (1/s), period T (s), damping lambda_max, damping
  threshold, the line of sight's minimum distance (m), the pseudoinverse's rank tolerance, the
  task's undefined-below threshold, the roll lock's vertical-view threshold, the pseudoinverse's
  closed-form (Gram) tolerance.
* ``params[24:48]``: R_world_base (9, row major), p_world_base_m (3), R_joint_camera (9),
  p_joint_camera_m (3).
* ``params[48:48 + N_VECTORS n]``: per-joint vectors, each of length n (``VEC_*``).
* then, per joint i: R_parent_joint (9 n), p_parent_joint_m (3 n), axis_joint (3 n).
* then the objectives, ``stride`` values each: kind, then its parameters (``OBJ_*``).

Task ids follow ``TASK_IDS``; objective kinds ``OBJ_CENTRING`` (mid (n), gain/h^2 (n)),
``OBJ_STAND_OFF`` (min_m, max_m, gain), ``OBJ_ROLL_LOCK`` (gain, roll_ref_rad, up (3)).
"""

from __future__ import annotations

import numpy as np

from stereotrack.controller import PointingController
from stereotrack.fast.chain import KinematicChain, chain_from_robot
from stereotrack.line_of_sight import MIN_DISTANCE_M
from stereotrack.objectives import JointCentring, RollLock, StandOffBand
from stereotrack.pseudoinverse import GRAM_RTOL, RANK_RTOL
from stereotrack.tasks import pan_tilt, perspective, stereographic, stereographic_world
from stereotrack.tasks.registry import TASKS

__all__ = ["TASK_IDS", "pack_params", "supports_fast"]

# header
H_N, H_TASK, H_M, H_N_OBJ, H_OBJ_STRIDE, H_CAMERA_JOINT = 0, 1, 2, 3, 4, 5
# scalars
S_GAIN, S_PERIOD, S_DAMPING_MAX, S_DAMPING_THRESHOLD = 8, 9, 10, 11
S_MIN_DISTANCE, S_RANK_RTOL, S_TASK_EPS, S_ROLL_EPS, S_GRAM_RTOL = 12, 13, 14, 15, 16
# fixed blocks
B_R_WORLD_BASE, B_P_WORLD_BASE, B_R_JOINT_CAMERA, B_P_JOINT_CAMERA = 24, 33, 36, 45
# per-joint vectors: params[V0 + k n : V0 + (k + 1) n]
V0 = 48
VEC_SQRT_W_INV = 0
"""W^-1/2 diagonal."""
VEC_LOWER = 1
"""Controller's lower bound: the range less the margin (rad)."""
VEC_UPPER = 2
VEC_SPEED_LIMIT = 3
"""Controller's speed limit: the robot's times speed_limit_fraction (rad/s)."""
VEC_ROBOT_LOWER = 4
"""The robot's own range and speed limits (the simulator's clip)."""
VEC_ROBOT_UPPER = 5
VEC_ROBOT_SPEED = 6
VEC_PARENT = 7
VEC_MOVES_CAMERA = 8
VEC_AXIS = 9
"""k + 1 for a joint axis +e_k, -(k + 1) for -e_k (k = 0, 1, 2), 0 for any other axis."""
VEC_PLACEMENT_IS_IDENTITY = 10
"""1 where the joint's placement rotation is exactly the identity."""
N_VECTORS = 11

TASK_STEREOGRAPHIC, TASK_FACTORED, TASK_WORLD = 0, 1, 2
TASK_PERSPECTIVE, TASK_PAN_TILT, TASK_ORTHOGRAPHIC, TASK_DIRECTION = 3, 4, 5, 6
TASK_IDS: dict[str, int] = {
    "stereographic": TASK_STEREOGRAPHIC,
    "stereographic_factored": TASK_FACTORED,
    "stereographic_world": TASK_WORLD,
    "perspective": TASK_PERSPECTIVE,
    "pan_tilt": TASK_PAN_TILT,
    "orthographic": TASK_ORTHOGRAPHIC,
    "direction": TASK_DIRECTION,
}
"""Task name -> id in ``params[H_TASK]``; covers every task of TASKS."""

_TASK_EPS = {
    "stereographic": stereographic.UNDEFINED_BELOW,
    "stereographic_world": stereographic_world.UNDEFINED_BELOW,
    "perspective": perspective.UNDEFINED_BELOW,
    "pan_tilt": pan_tilt.UNDEFINED_BELOW,
}

OBJ_CENTRING, OBJ_STAND_OFF, OBJ_ROLL_LOCK = 1, 2, 3
ROLL_EPS = 1e-9
"""RollLock's threshold on a^2 + b^2 below which the roll is undefined (objectives/roll_lock)."""


def joint_block(n: int) -> int:
    """Offset of the per-joint placements."""
    return V0 + N_VECTORS * n


def objective_block(n: int) -> int:
    """Offset of the objectives."""
    return joint_block(n) + 15 * n


def _axis_code(axis: np.ndarray) -> int:
    for k in range(3):
        if np.array_equal(np.abs(axis), np.eye(3)[k]):
            return (k + 1) * int(np.sign(axis[k]))
    return 0


def _fast_objective(objective: object) -> bool:
    return type(objective) in (JointCentring, StandOffBand, RollLock)


def supports_fast(controller: PointingController) -> bool:
    """Whether the compiled path computes exactly what ``controller`` does.

    Every task of TASKS and the objectives JointCentring, StandOffBand and RollLock are
    compiled; a UserGradient (or any other objective) or secondary velocity tasks need the
    reference path.
    """
    task_cls = TASKS.get(getattr(controller.task, "name", ""))
    return (task_cls is not None and type(controller.task) is task_cls
            and not getattr(controller, "secondary", ())
            and all(_fast_objective(o) for o in controller.objectives))


def _objective_row(objective: object, n: int, stride: int) -> np.ndarray:
    row = np.zeros(stride)
    if isinstance(objective, JointCentring):
        lo = np.asarray(objective.lower_rad, dtype=float)
        hi = np.asarray(objective.upper_rad, dtype=float)
        w = (np.ones_like(lo) if objective.weights is None
             else np.asarray(objective.weights, dtype=float))
        h = (hi - lo) / 2.0
        row[0] = OBJ_CENTRING
        row[1:1 + n] = (hi + lo) / 2.0
        row[1 + n:1 + 2 * n] = objective.gain_per_s * w / (h * h)
    elif isinstance(objective, StandOffBand):
        row[0:4] = (OBJ_STAND_OFF, objective.min_m, objective.max_m, objective.gain_per_s)
    elif isinstance(objective, RollLock):
        row[0:3] = (OBJ_ROLL_LOCK, objective.gain_per_s, objective.roll_ref_rad)
        row[3:6] = np.asarray(objective.up_world, dtype=float)
    return row


def pack_params(controller: PointingController, chain: KinematicChain | None = None) -> np.ndarray:
    """The flat parameter array of ``controller`` (see the module docstring).

    Raises InvalidInputError for a robot the compiled kinematics cannot represent. Call
    :func:`supports_fast` first: unsupported objectives are packed as nothing.
    """
    robot = controller.robot
    chain = chain_from_robot(robot) if chain is None else chain
    n = robot.n_joints
    name = controller.task.name
    objectives = [o for o in controller.objectives if _fast_objective(o)]
    stride = 1 + max(2 * n, 5)
    params = np.zeros(objective_block(n) + stride * len(objectives))
    params[H_N] = n
    params[H_TASK] = TASK_IDS[name]
    params[H_M] = controller.task.dim
    params[H_N_OBJ] = len(objectives)
    params[H_OBJ_STRIDE] = stride
    params[H_CAMERA_JOINT] = chain.camera_joint
    params[S_GAIN] = controller.gain_per_s
    params[S_PERIOD] = controller.period_s
    params[S_DAMPING_MAX] = controller.damping_max
    params[S_DAMPING_THRESHOLD] = controller.damping_threshold
    params[S_MIN_DISTANCE] = MIN_DISTANCE_M
    params[S_RANK_RTOL] = RANK_RTOL
    params[S_TASK_EPS] = _TASK_EPS.get(name, 0.0)
    params[S_ROLL_EPS] = ROLL_EPS
    params[S_GRAM_RTOL] = GRAM_RTOL
    T = chain.T_world_base
    params[B_R_WORLD_BASE:B_R_WORLD_BASE + 9] = T[:3, :3].ravel()
    params[B_P_WORLD_BASE:B_P_WORLD_BASE + 3] = T[:3, 3]
    params[B_R_JOINT_CAMERA:B_R_JOINT_CAMERA + 9] = chain.R_joint_camera.ravel()
    params[B_P_JOINT_CAMERA:B_P_JOINT_CAMERA + 3] = chain.p_joint_camera_m
    margin = controller.joint_margin_rad
    vectors = {
        VEC_SQRT_W_INV: 1.0 / np.sqrt(controller.joint_weights),
        VEC_LOWER: robot.lower_rad + margin,
        VEC_UPPER: robot.upper_rad - margin,
        VEC_SPEED_LIMIT: controller.speed_limit_rad_s,
        VEC_ROBOT_LOWER: robot.lower_rad,
        VEC_ROBOT_UPPER: robot.upper_rad,
        VEC_ROBOT_SPEED: robot.speed_limit_rad_s,
        VEC_PARENT: chain.parent,
        VEC_MOVES_CAMERA: chain.moves_camera,
        VEC_AXIS: [_axis_code(a) for a in chain.axis_joint],
        VEC_PLACEMENT_IS_IDENTITY: [np.array_equal(R, np.eye(3)) for R in chain.R_parent_joint],
    }
    for k, v in vectors.items():
        params[V0 + k * n:V0 + (k + 1) * n] = v
    j0 = joint_block(n)
    params[j0:j0 + 9 * n] = chain.R_parent_joint.reshape(-1)
    params[j0 + 9 * n:j0 + 12 * n] = chain.p_parent_joint_m.reshape(-1)
    params[j0 + 12 * n:j0 + 15 * n] = chain.axis_joint.reshape(-1)
    o0 = objective_block(n)
    for k, objective in enumerate(objectives):
        params[o0 + k * stride:o0 + (k + 1) * stride] = _objective_row(objective, n, stride)
    return params
