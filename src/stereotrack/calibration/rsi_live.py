"""The live calibration over RSI: both robots of the cell file as KUKA RSI robots, commanded by
stereotrack's RSI server sessions, a picture at each planned pose once both stand at rest
(``stereotrack cell calibrate --live``; over the emulated robots with ``--simulated``).

    leader session    PoseDrive (the planned poses, minimum-jerk legs; on the real cell gated
                      by the operator's dead-man) -> safety layer -> the leader's RSI answers
    follower session  pointing controller (eq 8, compiled) on the marker's centre through
                      the believed leader at the leader's measured joints, shifted by the pose's
                      aim offset (MarkerAimTarget), the pose's planned follower joints as its
                      null-space goal (U = k/2 |q - q_f,j|^2) -> safety layer -> its answers

The sessions, safety layers, watchdog and server are those of ``stereotrack cell run``
(:func:`stereotrack.cell.assemble.serve_settings`, :func:`stereotrack.rsi.pc.factory.
build_session`, :class:`stereotrack.rsi.pc.server.RsiServer`: the follower answered in the
main loop, the leader in a thread); the emulated robots are ``stereotrack cell check``'s, each
in a process of its own on loopback (:func:`stereotrack.cell.dry_run.emulator_config`).

A coordinator thread (:mod:`stereotrack.calibration.live_coordinator`) releases the legs,
takes a picture at each pose once both robots stand at rest, with the joints of their last
datagrams (AIPos, not the commands), and stops the drive with :class:`LiveDriveError` on stale
or missing data, a fault, a lost enabling input or robots that do not come to rest; either way
the server then brakes both robots to rest and sends Stop (an emulated robot that has not
taken it :data:`REPORT_GRACE_S` after the server's end, its answers late on a loaded PC, is
ended by the drive: its Timeout is off). The poses are planned and checked
within the correction windows (:mod:`stereotrack.calibration.rsi_poses`). The emulated
controllers run without their Timeout unless ``emulated_timeout`` (a loaded machine's late
answers are counted, not fatal); the real ones keep theirs.
"""

from __future__ import annotations

import logging
import math
import time
from contextlib import ExitStack
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from stereotrack.calibration.errors import CalibrationError
from stereotrack.calibration.image_source import ImageSource
from stereotrack.calibration.live_coordinator import (
    Capture,
    Coordinator,
    InView,
    LiveDriveError,
    RsiLiveSettings,
)
from stereotrack.calibration.planning import PlannedPose
from stereotrack.calibration.procedure import Frame
from stereotrack.calibration.rsi_poses import (
    aim_offsets_m,
    check_poses,
    plan_rsi_poses,
    within_window,
)

__all__ = ["Capture", "LiveDriveError", "RsiLiveDrive", "RsiLiveSettings", "aim_offsets_m",
           "check_poses", "plan_rsi_poses", "run_live_rsi", "within_window"]

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class RsiLiveDrive:
    frames: tuple[Frame, ...]
    captures: tuple[Capture, ...]
    in_view_share: float
    duration_s: float
    """From the start of the server loop to its end (wall clock)."""
    max_reach_error_deg: float
    robots: dict[str, dict[str, Any]] = field(default_factory=dict)
    """Per robot: the server's and (emulated) the robot's own counts."""
    emulated: bool = True

    @property
    def late_packets(self) -> int:
        return sum(int(r.get("late_packets", 0)) for r in self.robots.values())

    def to_dict(self) -> dict[str, Any]:
        return {"over": "emulated RSI robots" if self.emulated else "RSI robots",
                "duration_s": self.duration_s, "in_view_share": self.in_view_share,
                "max_aim_error_deg": self.max_reach_error_deg,
                "pictures_taken": len(self.captures), "late_packets": self.late_packets,
                "robots": self.robots}


def _follower_controller(follower: Any, goal_rad: np.ndarray, spec: Any, period_s: float,
                         s: RsiLiveSettings) -> Any:
    """The follower's pointing controller (eq 8, compiled) with the null-space goal
    U = k/2 |q - q_goal|^2: joint centring on the range q_goal +- 1 rad (its gradient
    k (q - m) / h^2 with m = q_goal, h = 1 rad)."""
    from stereotrack.controller import PointingController
    from stereotrack.fast import FastPointingController
    from stereotrack.objectives.joint_centring import JointCentring
    from stereotrack.tasks import make_task

    goal = np.asarray(goal_rad, dtype=float)
    reference = PointingController(
        follower, make_task("stereographic"), gain_per_s=s.gain_per_s, period_s=period_s,
        speed_limit_fraction=spec.speed_fraction,
        joint_margin_rad=math.radians(spec.joint_margin_deg + 0.5),
        objectives=[JointCentring(goal - 1.0, goal + 1.0, gain_per_s=s.null_gain_per_s)])
    return FastPointingController.from_reference(reference)


def _robot_figures(summary: Any, report: Any) -> dict[str, Any]:
    out = {"datagrams": summary.datagrams, "lost_robot_packets": summary.lost_robot_packets,
           "robot_delay_max": summary.robot_delay_max, "late_replies": summary.late_replies,
           "clamps": dict(summary.clamps), "watchdog_hold_cycles": summary.watchdog_hold_cycles,
           "late_packets": summary.robot_delay_max}
    if report is not None:
        out.update({"robot_cycles": report.cycles, "late_packets": report.late,
                    "max_speed_ratio": report.max_speed_ratio, "fault": report.fault,
                    "stop_reason": report.stop_reason})
    return out


REPORT_GRACE_S = 2.0
"""After the server's loop, an emulated robot that took its Stop has ended within a few cycles;
one that has not reported by then is ended by the drive (its answers came late on a loaded PC,
the Stop among them, and its Timeout is off: it would run on for its hour)."""


def _emulated_reports(workers: list[Any]) -> dict[str, Any]:
    """The emulated robots' reports (module docstring), each within :data:`REPORT_GRACE_S` of
    the server's end or ended then; a robot without a report is said once (figures only)."""
    from stereotrack.errors import StereotrackError

    roles = dict(zip(("follower", "leader"), workers, strict=True))
    t_end = time.perf_counter() + REPORT_GRACE_S
    ended = []
    for role, w in roles.items():
        if not w.reported(max(0.0, t_end - time.perf_counter())):
            w.end_run()
            ended.append(role)
    reports: dict[str, Any] = {}
    for role, w in roles.items():
        try:
            reports[role] = w.result(30.0)
        except StereotrackError as exc:
            log.warning("the emulated %s gave no report: %s", role, exc)
            continue
        if role in ended:
            log.warning("the emulated %s had not taken the server's Stop (%d late answers): "
                        "ended by the drive", role, reports[role].late)
    return reports


def run_live_rsi(cell: Any, poses: list[PlannedPose], source: ImageSource, *,
                 follower: Any, leader: Any, emulated: bool = True, operator: Any = None,
                 local: bool = False, settings: RsiLiveSettings | None = None) -> RsiLiveDrive:
    """The drive (module docstring). ``follower``, ``leader``: the believed robots (the
    follower's camera frame its nominal camera, the leader's tool0). ``emulated``: both robots
    emulated on loopback (no dead-man); else the cell file's addresses, ``operator`` the
    enabling input (required), ``local`` accepting any sender."""
    from stereotrack.calibration.marker_target import MarkerAimTarget
    from stereotrack.calibration.pose_drive import PoseDrive
    from stereotrack.cell.assemble import OPERATOR_ACCEL_M_S2, serve_settings
    from stereotrack.cell.dead_man import DeadMan
    from stereotrack.rsi.pc.driven_leader import DrivenLeaderTarget
    from stereotrack.rsi.pc.factory import build_session
    from stereotrack.rsi.pc.server import RsiServer, ServerOptions
    from stereotrack.rsi.protocol.udp import UdpEndpoint
    from stereotrack.stopping import raise_if_stopped

    s = settings or RsiLiveSettings()
    if not poses:
        raise CalibrationError("no poses to drive to")
    check_poses(cell, poses)
    if not emulated and operator is None:
        raise CalibrationError("the live calibration on the real cell needs the operator's "
                               "enabling input (the dead-man)")
    listen = {"follower": ("127.0.0.1", 0), "leader": ("127.0.0.1", 0)} if emulated else {}
    fs = serve_settings(cell.follower, local=local or emulated, listen=listen.get("follower"))
    ls = serve_settings(cell.leader, local=local or emulated, listen=listen.get("leader"))
    leader_robot = cell.leader_robot()
    v_max = cell.leader.speed_fraction * leader_robot.speed_limit_rad_s
    op = cell.operator
    dead_man = None if emulated else DeadMan(op.dead_man_s, op.max_speed_m_s,
                                             OPERATOR_ACCEL_M_S2, cell.leader.period_s)
    T_tool0_marker = cell.marker.T_tool0_marker()
    drive = PoseDrive(leader_robot, ls.period_s, np.array([p.q_leader_rad for p in poses]),
                      np.array([p.q_follower_rad for p in poses]),
                      aim_offsets_m(poses, follower, leader, T_tool0_marker),
                      speed_limit_rad_s=v_max,
                      accel_limit_rad_s2=cell.leader.accel_per_s * leader_robot.speed_limit_rad_s,
                      speed_fraction=s.speed_fraction, operator=None if emulated else operator,
                      dead_man=dead_man)
    leader_session, _ = build_session(ls, planner=drive)
    drive.session = leader_session
    target = MarkerAimTarget(DrivenLeaderTarget(leader_session, leader, T_tool0_marker[:3, 3]),
                             drive)
    follower_session, _ = build_session(fs, target, robot=follower)

    def retarget(j: int) -> None:
        # a new controller per pose, swapped whole (the session reads one or the other)
        follower_session.controller = _follower_controller(
            follower, drive.goals_q[j], cell.follower, fs.period_s, s)

    retarget(0)
    leader_session.after_finish = follower_session.replan
    sessions = {"follower": follower_session, "leader": leader_session}
    coordinator = Coordinator(sessions, drive, source,
                               InView(follower, leader, cell.marker, cell.intrinsics), s,
                               len(poses), retarget)
    reports: dict[str, Any] = {}
    with ExitStack() as stack:
        ep_f = stack.enter_context(UdpEndpoint(*fs.listen))
        ep_l = stack.enter_context(UdpEndpoint(*ls.listen))
        server = RsiServer(follower_session, ep_f, ServerOptions(),
                           others=((leader_session, ep_l),))
        workers = None
        if emulated:
            from stereotrack.cell.dry_run import emulator_config
            from stereotrack.rsi.emulation.workers import emulator_workers

            workers = stack.enter_context(emulator_workers(2, "calibration-rsi"))
        stack.callback(coordinator.halt)
        log.info("live calibration: follower on %s:%d, leader on %s:%d, %d poses",
                 *ep_f.address, *ep_l.address, len(poses))

        def start() -> None:
            if workers is not None:
                run_s = 3600.0
                timeout = {} if s.emulated_timeout else {"timeout_packets": None}
                workers[1].start(replace(emulator_config(cell.leader), ipoc_start=7_000_000,
                                         **timeout),
                                 ep_l.address, s.leader_run_s or run_s, 0.0, cell.leader.model)
                workers[0].start(replace(emulator_config(cell.follower), **timeout),
                                 ep_f.address, run_s, fs.period_s / 2, cell.follower.model)
            coordinator.start()

        t_start = time.perf_counter()
        server.run(on_start=start, should_stop=lambda: coordinator.done)
        duration = time.perf_counter() - t_start
        coordinator.halt()
        coordinator.join(5.0)
        if workers is not None:
            reports = _emulated_reports(workers)
    raise_if_stopped()  # Ctrl-C: both robots braked to rest; no solve on part of the poses
    robots = {role: _robot_figures(sess.stats.summary(sess.link), reports.get(role))
              for role, sess in sessions.items()}
    if coordinator.error is not None:
        said = [f"the emulated {role}: {r.stop_reason or 'running'}"
                + (f", fault {r.fault}" if r.fault else "") + f", {r.late} late"
                for role, r in reports.items() if r.stop_reason or r.fault]
        raise LiveDriveError(coordinator.error + (f" ({'; '.join(said)})" if said else ""))
    if len(coordinator.captures) != len(poses):
        raise LiveDriveError(f"the drive ended after {len(coordinator.captures)} of "
                             f"{len(poses)} pictures (stopped from outside)")
    frames = tuple(source.frames())
    return RsiLiveDrive(frames, tuple(coordinator.captures),
                        coordinator.inside / max(coordinator.samples, 1), duration,
                        coordinator.worst_aim_deg, robots, emulated)
