"""Both robots' sessions from one cell file: the follower pointing, the leader driven.

    leader session    LeaderDrive(operator) -> safety layer -> the leader's RSI answers
    follower session  pointing controller (eq 8) -> safety layer -> the follower's answers,
                      its target the leader's tool point from the leader session:
                        "commanded": measured position + commanded velocity (the feedforward)
                        "kalman":    measured positions through the Kalman filter (no command)
                        "none":      measured position, P = 0
                        "vision":    the marker measured in the follower's own camera
                                     (:mod:`stereotrack.cell.vision_target`)
                        "fused":     the camera and the leader's joints and commanded motion
                                     in one filter
                      and, unless the cell file's follower.camera.level is false, the null-space
                      roll lock that keeps the camera's picture level (world up is image up)

Both sessions take their RSI context from the robot's ethernet XML where one is given (the
generated controller files), else from the cell file's values; the sender filter is the cell
file's robot_ip unless ``local`` (a dry run on loopback).
"""

from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np

from stereotrack.cell.cell_file import CellFile, RobotSpec
from stereotrack.cell.dead_man import DeadMan
from stereotrack.cell.leader_drive import LeaderDrive
from stereotrack.cell.operator_input import OperatorInput
from stereotrack.errors import InvalidInputError
from stereotrack.objectives import LEVEL_GAIN_PER_S
from stereotrack.rsi.pc.driven_leader import DrivenLeaderTarget
from stereotrack.rsi.pc.estimated_target import EstimatedTarget
from stereotrack.rsi.pc.factory import ServeSettings, build_session
from stereotrack.rsi.protocol.codec import Mode

__all__ = ["ESTIMATES", "OPERATOR_ACCEL_M_S2", "CellSessions", "assemble", "emulated_camera",
           "serve_settings"]

ESTIMATES = ("commanded", "kalman", "none", "vision", "fused")
"""The follower's target estimates (module docstring); the last two need a camera."""
OPERATOR_ACCEL_M_S2 = 2.0
"""The set-points' change is limited to this (a jump is spread over cycles)."""


class CellSessions(NamedTuple):
    follower: Any
    leader: Any
    drive: LeaderDrive
    follower_robot: Any
    leader_robot: Any
    follower_settings: ServeSettings
    leader_settings: ServeSettings


def serve_settings(spec: RobotSpec, *, ethernet_config: Path | None = None, local: bool = False,
                   listen: tuple[str, int] | None = None,
                   duration_s: float | None = None) -> ServeSettings:
    """The server's settings for one robot of the cell file."""
    return ServeSettings(
        listen=listen if listen is not None else (spec.server_ip, spec.port),
        robot_address=None if local else spec.robot_ip,
        sentype=None if ethernet_config is not None else spec.sentype,
        mode=Mode(spec.mode), period_s=spec.period_s, robot=spec.model,
        ethernet_config=ethernet_config, stop_element=True, duration_s=duration_s,
        speed_fraction=spec.speed_fraction, accel_per_s=spec.accel_per_s,
        joint_margin_deg=spec.joint_margin_deg, window_deg=spec.correction_window_deg)


def assemble(cell: CellFile, operator: OperatorInput, *, estimate: str = "commanded",
             ethernet_configs: dict[str, Path] | None = None, local: bool = False,
             listen: dict[str, tuple[str, int]] | None = None, duration_s: float | None = None,
             t0_s: float = 0.0, camera: Any = None,
             lockstep_latency_s: float | None = None,
             target_source: Any = None) -> CellSessions:
    """Both sessions (module docstring), without sockets. ``vision`` and ``fused`` take the
    follower's ``camera`` (None: the emulated one, rendered from the robots' measured joints in
    a process of its own: :func:`emulated_camera`); ``lockstep_latency_s``: on simulated time
    (:class:`~stereotrack.cell.vision_target.VisionTarget`); ``target_source``: the follower's
    target source instead of the leader's point (an external target: ``--target ros2``; the
    leader is driven all the same)."""
    if estimate not in ESTIMATES:
        raise InvalidInputError("estimate", " or ".join(ESTIMATES), repr(estimate))
    eth = ethernet_configs or {}
    lis = listen or {}
    follower_robot = cell.follower_robot()
    leader_robot = cell.leader_robot()
    op = cell.operator
    drive = LeaderDrive(
        leader_robot, operator, cell.leader.period_s,
        DeadMan(op.dead_man_s, op.max_speed_m_s, OPERATOR_ACCEL_M_S2, cell.leader.period_s),
        workspace_world_m=(np.array(op.workspace_min_m), np.array(op.workspace_max_m)),
        speed_fraction=cell.leader.speed_fraction, t0_s=t0_s)
    ls = serve_settings(cell.leader, ethernet_config=eth.get("leader"), local=local,
                        listen=lis.get("leader"), duration_s=duration_s)
    leader, _ = build_session(ls, planner=drive)
    point = np.array(cell.target_point_m)
    measured = DrivenLeaderTarget(leader, leader_robot, point, feedforward=False)
    source: Any
    if target_source is not None:
        source = target_source
    elif estimate == "commanded":
        source = DrivenLeaderTarget(leader, leader_robot, point)
    elif estimate == "kalman":
        source = EstimatedTarget(measured, measurement_noise_m=_noise_m(cell.leader))
    elif estimate in ("vision", "fused"):
        from stereotrack.cell.vision_target import VisionTarget

        source = VisionTarget(camera if camera is not None else emulated_camera(cell), leader,
                              leader_robot, point, fused=estimate == "fused",
                              camera_period_s=1.0 / cell.camera.fps,
                              joints_noise_m=_noise_m(cell.leader),
                              lockstep_latency_s=lockstep_latency_s)
    else:
        source = measured
    fs = replace(serve_settings(cell.follower, ethernet_config=eth.get("follower"), local=local,
                                listen=lis.get("follower"), duration_s=duration_s),
                 level_camera_gain_per_s=LEVEL_GAIN_PER_S if cell.camera.level else 0.0,
                 level_roll_deg=cell.intrinsics.roll_deg)
    follower, _ = build_session(fs, source, robot=follower_robot)
    if hasattr(source, "attach"):
        source.attach(follower)
    # the follower's next answer is made again from each fresh leader datagram
    leader.after_finish = follower.replan
    return CellSessions(follower, leader, drive, follower_robot, leader_robot, fs, ls)


def emulated_camera(cell: CellFile, seed: int = 0) -> Any:
    """The follower's camera emulated (:class:`~stereotrack.vision.emulated_camera_process.
    EmulatedCameraProcess`): the cell file's rig scaled to 640 px wide, its marker, the tracked
    point its target point."""
    from stereotrack.video.simulated_source import simulated_rig
    from stereotrack.vision import tracked_point_in_marker_m
    from stereotrack.vision.emulated_camera_process import EmulatedCameraProcess

    return EmulatedCameraProcess(simulated_rig(cell), cell.marker,
                                 tracked_point_in_marker_m(cell.marker, cell.target_point_m),
                                 seed=seed)


def _noise_m(spec: RobotSpec) -> float:
    """The leader's measured tool point is quantised by its Precision: ~1.5 m of arm per
    half a quantum (the Kalman filter's measurement noise), at least 0.1 mm."""
    return max(1e-4, 1.5 * math.radians(0.5 * 10.0 ** -spec.precision))
