"""The live drive's poses: planned inside what the RSI sessions may command, and checked.

Over RSI a robot's correction cannot leave its window (AXISCORR, ``correction_window_deg``
about the start position) and the safety layer keeps it ``joint_margin_deg`` inside the joint
range, so the calibration's poses (:func:`~stereotrack.calibration.planning.plan_poses`) are
planned on robots whose range is narrowed to both (:func:`within_window`), and every pose is
checked against them before the drive starts (:func:`check_poses`). The follower's aim point
of a pose, less the marker's centre, is its aim offset (:func:`aim_offsets_m`): the point at
the marker's distance on the planned follower's view axis, as in
:mod:`stereotrack.calibration.live`.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from stereotrack.calibration.errors import CalibrationError
from stereotrack.calibration.planning import PlannedPose

__all__ = ["WINDOW_SPARE_DEG", "aim_offsets_m", "check_poses", "plan_rsi_poses",
           "within_window"]

WINDOW_SPARE_DEG = 5.0
"""The poses are planned this far inside the correction window (its margin is the safety
layer's)."""


def within_window(robot: Any, spec: Any, spare_deg: float = WINDOW_SPARE_DEG) -> Any:
    """The robot (same model, base and camera) with its joint range narrowed to what the RSI
    session may command: the range less the joint margin, and the correction window
    (AXISCORR) about the start position, both less ``spare_deg`` more (``spec``: the robot's
    table of the cell file). What planning for the live drive may use."""
    q0 = np.radians(spec.start_deg)
    w = math.radians(spec.correction_window_deg - spare_deg)
    m = math.radians(spec.joint_margin_deg + spare_deg)
    out = robot.placed(robot.T_world_base)
    out.lower_rad = np.maximum(robot.lower_rad + m, q0 - w)
    out.upper_rad = np.minimum(robot.upper_rad - m, q0 + w)
    return out


def plan_rsi_poses(cell: Any, follower: Any, leader: Any, n_images: int, seed: int = 0
                   ) -> list[PlannedPose]:
    """The planned poses (:func:`~stereotrack.calibration.planning.plan_poses`, the believed
    robots) within what the RSI sessions may command (:func:`within_window`)."""
    from stereotrack.calibration.planning import plan_poses

    return plan_poses(within_window(follower, cell.follower), within_window(leader, cell.leader),
                      np.radians(cell.follower.start_deg), np.radians(cell.leader.start_deg),
                      cell.marker, cell.intrinsics, cell.intrinsics.T_camera_optical(),
                      np.array(cell.operator.workspace_min_m),
                      np.array(cell.operator.workspace_max_m), n_images, seed)


def check_poses(cell: Any, poses: list[PlannedPose]) -> None:
    """Every planned joint inside both robots' correction windows about their start (less the
    safety layer's margin) and their ranges; raises CalibrationError naming the first that is
    not."""
    for role, spec, robot, key in (("follower", cell.follower, cell.follower_robot(),
                                    "q_follower_rad"),
                                   ("leader", cell.leader, cell.leader_robot(), "q_leader_rad")):
        q0 = np.radians(spec.start_deg)
        w = math.radians(spec.correction_window_deg - 0.5)
        m = math.radians(spec.joint_margin_deg)
        lo = np.maximum(robot.lower_rad + m, q0 - w)
        hi = np.minimum(robot.upper_rad - m, q0 + w)
        for j, pose in enumerate(poses):
            q = getattr(pose, key)
            bad = np.flatnonzero((q < lo - 1e-9) | (q > hi + 1e-9))
            if bad.size:
                i = int(bad[0])
                raise CalibrationError(
                    f"pose {j}: the {role}'s A{i + 1} at {math.degrees(q[i]):.2f} deg is "
                    f"outside [{math.degrees(lo[i]):.2f}, {math.degrees(hi[i]):.2f}] deg (its "
                    f"range and its correction window of +-{spec.correction_window_deg:g} deg "
                    f"about the start, less the margins): plan within them (within_window)")


def aim_offsets_m(poses: list[PlannedPose], follower: Any, leader: Any,
                  T_tool0_marker: np.ndarray) -> np.ndarray:
    """(n, 3) each pose's aim point less the marker's centre: the point at the marker's
    distance on the planned follower's view axis (:mod:`stereotrack.calibration.live`)."""
    out = np.empty((len(poses), 3))
    for j, pose in enumerate(poses):
        x_l, R_l = leader.camera_pose(pose.q_leader_rad)
        p = x_l + R_l @ T_tool0_marker[:3, 3]
        x, R = follower.camera_pose(pose.q_follower_rad)
        out[j] = x + R[:, 2] * float(np.linalg.norm(p - x)) - p
    return out
