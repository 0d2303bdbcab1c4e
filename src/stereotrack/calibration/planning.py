"""Planning the calibration's poses: where the leader holds the marker and how the follower
looks at it, so that the solve is well conditioned.

Candidates (seeded): the leader's tool0 at a random point of the operator's workspace box, the
marker's face turned toward the follower's camera (at its start pose) and then tilted by up
to ``tilt_deg`` about a random axis in its plane and spun by up to +-``spin_deg`` about its
normal, reached by damped least-squares inverse kinematics on the leader (6-D error, within the
joint range); the follower from a random start about its start pose (the wrist's A4 and A6 far
apart, so that the camera rolls about its view axis, and the arm's A1-A3, so that the flange
turns about two axes: the hand-eye condition, :mod:`stereotrack.calibration.conditioning`)
brought onto the marker's centre by the pointing controller (eq 8) with the nominal camera.
A candidate is kept when the marker, by the nominal cell, faces the camera, lies inside the
picture with a margin and spans at least ``min_side_px``.

Selection (D-optimal, greedy): from the candidates, the pose set that maximizes
log det(sum_i J_i^T J_i + eps I) one pose at a time, J_i the 8 x 12 Jacobian of picture i's
corners with respect to the unknowns at the nominal cell (:mod:`stereotrack.calibration.
solver`). (The determinant's maximizer does not depend on the parameters' units.)
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation

from stereotrack.calibration.errors import CalibrationError
from stereotrack.calibration.marker import CameraIntrinsics, MarkerSpec
from stereotrack.calibration.observations import Observation
from stereotrack.calibration.projection import project_points
from stereotrack.robot import Robot

__all__ = ["PlannedPose", "plan_poses", "solve_leader_ik"]

_FOLLOWER_SPREAD_DEG = np.array([80.0, 40.0, 40.0, 90.0, 40.0, 120.0])


@dataclass(frozen=True)
class PlannedPose:
    q_follower_rad: np.ndarray
    q_leader_rad: np.ndarray


_STALL_STEPS = 25
_STALL_RATIO = 0.9


def _T(robot: Robot, q: np.ndarray) -> np.ndarray:
    x, R = robot.camera_pose(q)
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = R, x
    return T


def solve_leader_ik(leader: Robot, T_world_tool0: np.ndarray, q0_rad: np.ndarray,
                    max_steps: int = 300, damping: float = 1e-2, give_up_stalled: bool = True
                    ) -> np.ndarray | None:
    """Joints putting the leader's tool0 (its camera frame) at a pose, None if not reached
    within 0.1 mm and 0.01 deg inside the joint range (damped least squares:
    dq = J^T (J J^T + lambda^2 I)^-1 [p_d - p; log(R_d R^T)]). Given up early once the error
    |p_d - p| [m] + |log(R_d R^T)| [rad] has fallen by less than a tenth over the last
    ``_STALL_STEPS`` steps (out of reach, or held at a joint limit: most candidate poses);
    ``give_up_stalled=False``: all ``max_steps`` (the same answer, slower to fail)."""
    q = np.clip(np.asarray(q0_rad, dtype=float), leader.lower_rad, leader.upper_rad)
    checkpoint = math.inf
    for k in range(max_steps):
        x, R, J = leader.camera_state(q)
        e = np.concatenate([T_world_tool0[:3, 3] - x,
                            Rotation.from_matrix(T_world_tool0[:3, :3] @ R.T).as_rotvec()])
        e_p, e_r = np.linalg.norm(e[:3]), np.linalg.norm(e[3:])
        if e_p < 1e-4 and e_r < math.radians(0.01):
            return q
        if give_up_stalled and k % _STALL_STEPS == 0:
            if e_p + e_r > _STALL_RATIO * checkpoint:
                return None
            checkpoint = e_p + e_r
        dq = J.T @ np.linalg.solve(J @ J.T + damping**2 * np.eye(6), e)
        q = np.clip(q + dq, leader.lower_rad, leader.upper_rad)
    return None


def _marker_rotation(normal_world: np.ndarray, rng: np.random.Generator, tilt_deg: float,
                     spin_deg: float) -> np.ndarray:
    """R_world_marker with its z along the normal, tilted and spun (module docstring)."""
    z = normal_world / np.linalg.norm(normal_world)
    up = np.array([0.0, 0.0, 1.0]) if abs(z[2]) < 0.9 else np.array([1.0, 0.0, 0.0])
    y = up - z * (up @ z)
    y /= np.linalg.norm(y)
    R = np.column_stack([np.cross(y, z), y, z])
    axis_in_plane = rng.normal(size=2)
    axis = R[:, :2] @ (axis_in_plane / np.linalg.norm(axis_in_plane))
    tilt = Rotation.from_rotvec(axis * math.radians(rng.uniform(0.0, tilt_deg))).as_matrix()
    spin = Rotation.from_rotvec([0, 0, math.radians(rng.uniform(-spin_deg, spin_deg))])
    return tilt @ R @ spin.as_matrix()


def _aim_point(p_marker: np.ndarray, x_camera: np.ndarray, rng: np.random.Generator,
               off_axis_rad: float) -> np.ndarray:
    """A point beside the marker, seen from x_camera at up to ``off_axis_rad`` from it (in a
    random direction): aimed at, it puts the marker off the picture's centre."""
    d = p_marker - x_camera
    dist = float(np.linalg.norm(d))
    u = rng.normal(size=3)
    u -= d * (u @ d) / dist**2
    u /= np.linalg.norm(u)
    return p_marker + u * dist * math.tan(rng.uniform(0.0, off_axis_rad))


def plan_poses(follower: Robot, leader: Robot, q_follower_start_rad: np.ndarray,
               q_leader_start_rad: np.ndarray, marker: MarkerSpec, intrinsics: CameraIntrinsics,
               T_camera_optical: np.ndarray, workspace_min_m: np.ndarray,
               workspace_max_m: np.ndarray, n_images: int, seed: int = 0,
               candidates_per_image: int = 5, tilt_deg: float = 30.0, spin_deg: float = 60.0,
               min_side_px: float = 40.0, margin_px: float = 20.0, off_axis: float = 0.7
               ) -> list[PlannedPose]:
    """``n_images`` poses of both robots (module docstring), by the nominal models
    ``follower`` (its camera frame the nominal camera) and ``leader`` (camera frame tool0)."""
    from stereotrack.calibration.solver import _Problem
    from stereotrack.sim.simulator import SimConfig, align, make_controller

    if n_images < 1:
        raise CalibrationError(f"expected at least one picture to plan, got {n_images}")
    rng = np.random.default_rng(seed)
    controller = make_controller(follower, SimConfig(scenario="tracking"))
    x_cam0 = follower.camera_pose(q_follower_start_rad)[0]
    half_fov = math.atan(0.5 * min(intrinsics.width_px / intrinsics.fx_px,
                                   intrinsics.height_px / intrinsics.fy_px))
    off_axis = off_axis * half_fov
    T_tool0_marker = marker.T_tool0_marker()
    lo, hi = np.asarray(workspace_min_m, float), np.asarray(workspace_max_m, float)
    pool: list[tuple[PlannedPose, np.ndarray]] = []
    wanted = candidates_per_image * n_images
    for _ in range(40 * wanted):
        if len(pool) >= wanted:
            break
        p_marker = rng.uniform(lo, hi)
        R_wm = _marker_rotation(x_cam0 - p_marker, rng, tilt_deg, spin_deg)
        T_wm = np.eye(4)
        T_wm[:3, :3], T_wm[:3, 3] = R_wm, p_marker
        q_l = solve_leader_ik(leader, T_wm @ np.linalg.inv(T_tool0_marker), q_leader_start_rad)
        if q_l is None:
            continue
        T_wm = _T(leader, q_l) @ T_tool0_marker
        q0 = q_follower_start_rad + np.radians(_FOLLOWER_SPREAD_DEG) * rng.uniform(-1, 1, 6)
        margin = np.radians(5.0)
        q0 = np.clip(q0, follower.lower_rad + margin, follower.upper_rad - margin)
        q_f = align(controller, q0, _aim_point(T_wm[:3, 3], x_cam0, rng, off_axis),
                    tolerance_rad=1e-5, max_steps=400)
        T_wo = _T(follower, q_f) @ T_camera_optical
        T_om = np.linalg.inv(T_wo) @ T_wm
        P = marker.corners_marker_m() @ T_om[:3, :3].T + T_om[:3, 3]
        c = project_points(intrinsics, P)
        facing = float(T_om[:3, 2] @ T_om[:3, 3]) < 0
        inside = (np.all(np.isfinite(c)) and np.all(c >= margin_px)
                  and np.all(c[:, 0] <= intrinsics.width_px - 1 - margin_px)
                  and np.all(c[:, 1] <= intrinsics.height_px - 1 - margin_px))
        side = float(np.min(np.linalg.norm(c - np.roll(c, 1, axis=0), axis=1))) if inside else 0
        if not (facing and inside and side >= min_side_px):
            continue
        pool.append((PlannedPose(q_f, q_l), c))
    if len(pool) < n_images:
        raise CalibrationError(f"planned only {len(pool)} of {n_images} poses with the marker "
                               f"in view (workspace {lo.tolist()}..{hi.tolist()} m)")
    return _select(pool, follower, leader, marker, intrinsics, T_camera_optical, n_images,
                   _Problem)


def _select(pool, follower, leader, marker, intrinsics, T_camera_optical, n, problem_type):  # noqa: ANN001, ANN202
    """Greedy D-optimal choice of n poses from the pool (module docstring)."""
    obs = []
    for pose, c in pool:
        T_bf = np.linalg.inv(follower.T_world_base) @ _T(follower, pose.q_follower_rad)
        T_bl = np.linalg.inv(leader.T_world_base) @ _T(leader, pose.q_leader_rad)
        obs.append(Observation("", c, T_bf, T_bl))
    X = np.linalg.inv(follower.T_world_base) @ leader.T_world_base
    # the "flange" here is the follower's nominal camera frame (rigid to the flange: the
    # determinant's maximizer is the same), so Z is the optical frame in it
    Z = T_camera_optical
    blocks = []
    for o in obs:
        p = problem_type([o], marker, intrinsics)
        p.c = p.predicted(X, Z)
        blocks.append(p.jacobian(X, Z))
    info = [b.T @ b for b in blocks]
    eps = 1e-9 * float(np.mean([np.trace(i) for i in info]))
    A = eps * np.eye(12)
    chosen: list[int] = []
    for _ in range(n):
        best, best_val = -1, -math.inf
        for k in range(len(info)):
            if k in chosen:
                continue
            val = np.linalg.slogdet(A + info[k])[1]
            if val > best_val:
                best, best_val = k, val
        chosen.append(best)
        A = A + info[best]
    return [pool[k][0] for k in chosen]

