"""The calibration driven live on the simulated cell: the leader moves through the planned
poses, the follower keeps the marker in view under its pointing controller, and a picture is
taken at each pose once both have come to rest.

Leg j, from the leader's joints q_l to the planned q_l,j: a minimum-jerk joint path

    q_l(t) = q_l + (q_l,j - q_l) s(t / T_j),   s(x) = 10 x^3 - 15 x^4 + 6 x^5,
    T_j = max_i 1.875 |q_l,j,i - q_l,i| / (f v_max,i)     (peak speed f v_max, f = speed_fraction)

then ``settle_s`` at rest. The follower runs the stereographic pointing controller (eq 8, the
believed cell, gain 4 1/s) every ``period_s`` on the marker's centre through the believed
leader, shifted by the aim offset of the planned pose (blended along the leg by s), with the
follower's planned joints as its null-space goal (U = k/2 |q - q_f,j|^2); its joints move within
their speed limits and range (:func:`stereotrack.sim.follower.run_follower`'s update). The
picture is rendered on the true cell at the joints actually reached, and the share of cycles in
which the marker (by the believed cell) lies inside the picture is reported.

This drives the simulator's robots in process, not the RSI emulators or a real cell.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from stereotrack.calibration.marker import CameraIntrinsics, MarkerSpec
from stereotrack.calibration.planning import PlannedPose
from stereotrack.calibration.procedure import Frame
from stereotrack.calibration.projection import project_points
from stereotrack.calibration.render import MarkerImageRenderer
from stereotrack.robot import Robot

__all__ = ["LiveDrive", "drive_poses"]


@dataclass(frozen=True)
class LiveDrive:
    frames: tuple[Frame, ...]
    in_view_share: float
    """Share of the cycles with the marker inside the picture (believed cell)."""
    duration_s: float
    """The drive's length (simulated time)."""
    max_reach_error_deg: float
    """Largest angle between the follower's view axis and its aim point when a picture was
    taken."""


def _T(robot: Robot, q: np.ndarray) -> np.ndarray:
    x, R = robot.camera_pose(q)
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = R, x
    return T


def _smooth(x: np.ndarray) -> np.ndarray:
    x = np.clip(x, 0.0, 1.0)
    return x**3 * (10.0 - 15.0 * x + 6.0 * x * x)


def drive_poses(poses: list[PlannedPose], follower: Robot, leader: Robot, marker: MarkerSpec,
                intrinsics: CameraIntrinsics, renderer: MarkerImageRenderer,
                q_follower_rad: np.ndarray, q_leader_rad: np.ndarray, period_s: float = 0.012,
                speed_fraction: float = 0.5, settle_s: float = 0.8, null_gain_per_s: float = 1.0
                ) -> LiveDrive:
    """Module docstring. ``follower`` and ``leader`` are the believed robots (the follower's
    camera frame its nominal camera, the leader's tool0)."""
    from stereotrack.controller import PointingController
    from stereotrack.objectives.user_gradient import UserGradient
    from stereotrack.tasks import make_task

    T_tool0_marker = marker.T_tool0_marker()
    T_co = intrinsics.T_camera_optical()
    corners = marker.corners_marker_m()
    q_f = follower.check_joints(q_follower_rad).copy()
    q_l = leader.check_joints(q_leader_rad).copy()
    offset = np.zeros(3)
    frames: list[Frame] = []
    in_view = cycles = 0
    worst_aim = 0.0
    v_f = follower.speed_limit_rad_s
    for j, pose in enumerate(poses):
        p_marker_j = (_T(leader, pose.q_leader_rad) @ T_tool0_marker)[:3, 3]
        x, R = follower.camera_pose(pose.q_follower_rad)
        aim_j = x + R[:, 2] * float(np.linalg.norm(p_marker_j - x))
        offset_j = aim_j - p_marker_j
        dq = pose.q_leader_rad - q_l
        T_leg = max(float(np.max(1.875 * np.abs(dq) / (speed_fraction *
                                                       leader.speed_limit_rad_s))), 0.3)
        K = int(math.ceil((T_leg + settle_s) / period_s))
        t = np.arange(K + 1) * period_s
        s = _smooth(t / T_leg)
        Q_l = q_l + np.outer(s, dq)
        target = np.array([(_T(leader, Q_l[k]) @ T_tool0_marker)[:3, 3] for k in range(K + 1)])
        target += offset + np.outer(s, offset_j - offset)
        target_dot = np.gradient(target, period_s, axis=0)
        goal = pose.q_follower_rad.copy()
        controller = PointingController(
            follower, make_task("stereographic"), gain_per_s=4.0, period_s=period_s,
            objectives=[UserGradient(lambda q, _los, g=goal: null_gain_per_s * (q - g))],
            speed_limit_fraction=speed_fraction)
        for k in range(K):
            step = controller.step_unchecked(q_f, target[k], target_dot[k])
            q_f = np.clip(q_f + np.clip(step.q_dot_rad_s, -v_f, v_f) * period_s,
                          follower.lower_rad, follower.upper_rad)
            T_om = np.linalg.inv(_T(follower, q_f) @ T_co) @ _T(leader, Q_l[k + 1]) @ \
                T_tool0_marker
            c = project_points(intrinsics, corners @ T_om[:3, :3].T + T_om[:3, 3])
            cycles += 1
            in_view += bool(np.all(np.isfinite(c)) and np.all(c >= 0)
                            and np.all(c[:, 0] <= intrinsics.width_px - 1)
                            and np.all(c[:, 1] <= intrinsics.height_px - 1))
        q_l = Q_l[-1].copy()
        offset = offset_j
        x, R = follower.camera_pose(q_f)
        z = target[-1] - x
        worst_aim = max(worst_aim, math.degrees(math.atan2(
            float(np.linalg.norm(np.cross(R[:, 2], z))), float(R[:, 2] @ z))))
        frames.append(Frame(f"live_{j:03d}", renderer.render(q_f, q_l).image, q_f.copy(),
                            q_l.copy()))
    duration = cycles * period_s
    return LiveDrive(tuple(frames), in_view / max(cycles, 1), duration, worst_aim)
