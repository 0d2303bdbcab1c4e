"""The commissioning dry run (``stereotrack cell check``): the cell file against two emulated
controllers, a scripted operator driving the leader, once per target estimate on the same motion.

A run: both robots emulated as the cell file says (KR C4 4 ms or KR C2 12 ms, mode, start
position, correction window, monitor, Timeout, Precision), the leader driven by a seeded
operator-like motion up to ``max_speed_m_s`` (:class:`~stereotrack.cell.operator_input.
ScriptedOperator`) whose input is cut at the fastest moment of its last part (the dead-man), the
follower pointing at the leader's tool point with one of the estimates of
:mod:`stereotrack.cell.assemble`. Either over loopback (:func:`run_loopback`: the server in this
process, the follower's answers in its main loop, the leader's in a thread, each emulated robot
in a worker process on its own clock) or in one process on simulated time (:func:`run_in_process`:
the same sessions and emulated robots, datagram by datagram; the tests').

Figures from the emulated robots' own axes (not what they send):

* pointing error [deg] after the first second: max and RMS, per estimate;
* the dead-man: the leader's tool speed v0 when the input was cut, its stopping time (until its
  speed stays below 1 mm/s) and distance, against the braking bound
      d_bound = v0 (t_dm + 2T + tau) + sum_i |Jv_i| qdot_i^2 / (2 a_i)
  (t_dm the dead-man timeout, 2T the cycles before a hold reaches the robot, tau its servo lag,
  a_i the safety layer's acceleration bound), and the follower's largest pointing error from the
  cut to 2 s after the stop;
* the smallest clearance between the follower and the leader or the cell (collision model);
* the largest commanded step over the speed limit (both robots), late packets, faults.
"""

from __future__ import annotations

import logging
import math
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np

from stereotrack.cell.assemble import CellSessions, assemble
from stereotrack.cell.cell_file import CellFile, RobotSpec
from stereotrack.cell.operator_input import ScriptedOperator
from stereotrack.errors import StereotrackError
from stereotrack.rsi.emulation.emulated_robot import EmulatorConfig, EmulatorReport
from stereotrack.rsi.protocol.codec import Mode

__all__ = ["DeadManFigures", "RunFigures", "emulator_config", "run_in_process", "run_loopback",
           "scripted_operator"]

log = logging.getLogger(__name__)

SETTLE_S = 1.0
_STOPPED_M_S = 1e-3
_TRACE_EVERY_S = 0.02
SERVO_LAG_S = 0.02
LOCKSTEP_LATENCY_S = 0.06
"""On simulated time (:func:`run_in_process`), an image's result is taken this long after its
capture (the emulated camera's process awaited then)."""


@dataclass(frozen=True)
class DeadManFigures:
    cut_at_s: float
    speed_at_cut_m_s: float
    stop_time_s: float
    stop_distance_m: float
    braking_bound_m: float
    max_pointing_error_deg: float

    def to_dict(self) -> dict[str, float]:
        return asdict(self)


@dataclass(frozen=True)
class RunFigures:
    estimate: str
    controller: str
    duration_s: float
    pointing_max_deg: float
    pointing_rms_deg: float
    dead_man: DeadManFigures | None
    min_clearance_m: float
    clearance_pair: tuple[str, str]
    max_joint_speed_ratio: float
    late_packets: int
    faults: tuple[str, ...]
    leader_travel_m: float
    """How far the leader's tool went (path length): the operator drove it."""
    extra: dict[str, Any] = field(default_factory=dict)
    """Further figures: ``camera_roll_drift_max_deg``, the largest turn of the follower
    camera's picture about its view axis from its roll at the start (the roll lock holds it
    near 0, the paper's free roll lets it drift)."""
    robots: dict[str, EmulatorReport] = field(default_factory=dict)
    """The emulated controllers' own reports (``follower``, ``leader``; without their traces):
    cycles, answers, late answers and their own overruns, why and when they stopped."""
    period_s: float = 0.0
    """The robots' RSI cycle."""
    cut_at_s: float | None = None
    """When the operator's input was to be cut (the dead-man), robot time."""
    vision: dict[str, Any] | None = None
    """An image target's figures (:meth:`~stereotrack.cell.vision_target.VisionTarget.
    figures`: images, accepted, refused, latency); None for the leader's estimates."""


def emulator_config(spec: RobotSpec, *, sentype: str | None = None,
                    correction_tag: str = "AK", stop_tag: str | None = "Stop",
                    cycle_ms: int | None = None) -> EmulatorConfig:
    """The emulated controller of one robot, as the cell file (or its generated files) says."""
    T = (cycle_ms or spec.cycle_ms) / 1e3
    return EmulatorConfig(
        cycle_ms=cycle_ms or spec.cycle_ms, mode=Mode(spec.mode), q0_deg=spec.start_deg,
        sentype=sentype or spec.sentype, correction_tag=correction_tag, stop_tag=stop_tag,
        timeout_packets=spec.timeout_packets, window_deg=spec.correction_window_deg,
        monitor_deg=spec.monitor_deg, precision=spec.precision, apply_decimals=2,
        servo_lag_s=SERVO_LAG_S, trace_every=max(1, round(_TRACE_EVERY_S / T)))


def scripted_operator(cell: CellFile, duration_s: float, seed: int = 0) -> ScriptedOperator:
    """The dry run's operator: from the leader's start, up to the cell's max speed, cut at the
    fastest moment of the run's last third (at least 3 s before the end)."""
    leader = cell.leader_robot()
    r0 = leader.camera_pose(np.radians(cell.leader.start_deg))[0]
    T = cell.leader.period_s
    op = ScriptedOperator(r0, duration_s, T, seed=seed, max_speed_m_s=cell.operator.max_speed_m_s)
    lo = max(SETTLE_S + 1.0, 0.6 * duration_s)
    hi = max(lo, duration_s - 3.0)
    op.cut_at_s = op.fastest_time_s(lo, hi)
    return op


def _placed(robot: Any, trace: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(t, q_actual, q_command) of an emulated robot's trace."""
    n = robot.n_joints
    return trace[:, 0], trace[:, 1:1 + n], trace[:, 1 + n:1 + 2 * n]


def figures(cell: CellFile, sessions: CellSessions, estimate: str, controller: str,
            follower: EmulatorReport, leader: EmulatorReport, cut_at_s: float | None,
            duration_s: float, offset_s: float = 0.0, faults: tuple[str, ...] = ()) -> RunFigures:
    """The run's figures (module docstring). Times on the follower's robot clock: ``offset_s``
    the leader's clock minus the follower's, ``cut_at_s`` when the operator's input was cut."""
    import dataclasses

    from stereotrack.collision.clearance import cell_collision_model, min_clearance
    from stereotrack.sim.simulator import angle_errors_rad

    fr, lr = sessions.follower_robot, sessions.leader_robot
    if not follower.trace or not leader.trace:
        raise StereotrackError("the emulated robots recorded no trace")
    tf, qf, _ = _placed(fr, np.array(follower.trace))
    tl, ql, qlc = _placed(lr, np.array(leader.trace))
    tl = tl + offset_s
    ql_at_f = np.column_stack([np.interp(tf, tl, ql[:, j]) for j in range(ql.shape[1])])
    point = np.array(cell.target_point_m)
    p = np.array([_tool_point(lr, q, point) for q in ql_at_f])
    err = np.degrees(angle_errors_rad(fr, qf, p))
    after = err[tf >= SETTLE_S]
    p_leader = np.array([_tool_point(lr, q, point) for q in ql])
    travel = float(np.linalg.norm(np.diff(p_leader, axis=0), axis=1).sum())
    dead = _dead_man(cell, lr, tl, ql, qlc, p_leader, cut_at_s, tf, err)
    model = cell_collision_model(fr, lr, cell.collision)
    stride = max(1, len(tf) // 1500)
    clear = min_clearance(model, qf[::stride], ql_at_f[::stride])
    all_faults = tuple(x for x in (follower.fault, leader.fault, *faults) if x)
    robots = {"follower": dataclasses.replace(follower, trace=()),
              "leader": dataclasses.replace(leader, trace=())}
    return RunFigures(
        estimate, controller, duration_s,
        float(after.max()) if after.size else math.nan,
        float(np.sqrt(np.mean(after**2))) if after.size else math.nan,
        dead, float(clear.min_m), tuple(clear.pair),  # type: ignore[arg-type]
        float(max(follower.max_speed_ratio, leader.max_speed_ratio)),
        int(follower.late + leader.late), all_faults, travel,
        {"camera_roll_drift_max_deg": _roll_drift_max_deg(fr, qf)}, robots=robots,
        period_s=cell.follower.period_s, cut_at_s=cut_at_s, vision=_vision_figures(sessions))


def _vision_figures(sessions: CellSessions) -> dict[str, Any] | None:
    source = sessions.follower.source
    return source.figures(SETTLE_S) if hasattr(source, "figures") else None


def _roll_drift_max_deg(robot: Any, q: np.ndarray) -> float:
    """max_k |wrap(phi_k - phi_0)| of the picture's roll (objectives.camera_roll_rad), in
    degrees; nan where the view axis is vertical throughout."""
    from stereotrack.objectives import camera_roll_rad

    phi = np.array([camera_roll_rad(robot.camera_pose(qk)[1]) for qk in q])
    phi = phi[np.isfinite(phi)]
    if phi.size == 0:
        return math.nan
    drift = np.remainder(phi - phi[0] + math.pi, 2 * math.pi) - math.pi
    return float(np.degrees(np.abs(drift).max()))


def _tool_point(robot: Any, q: np.ndarray, point: np.ndarray) -> np.ndarray:
    x, R = robot.camera_pose(q)
    return x + R @ point


def _dead_man(cell: CellFile, robot: Any, t: np.ndarray, q: np.ndarray, q_cmd: np.ndarray,
              p: np.ndarray, cut: float | None, t_follower: np.ndarray,
              err: np.ndarray) -> DeadManFigures | None:
    if cut is None or t.size < 3 or cut >= t[-1]:
        return None
    dt = np.diff(t)
    speed = np.linalg.norm(np.diff(p, axis=0), axis=1) / dt
    k_cut = int(np.searchsorted(t, cut))
    if k_cut >= speed.size:
        return None
    v0 = float(speed[max(0, k_cut - 1)])
    moving = np.nonzero(speed[k_cut:] >= _STOPPED_M_S)[0]
    k_stop = k_cut + (int(moving[-1]) + 1 if moving.size else 0)
    k_stop = min(k_stop, len(t) - 1)
    T = cell.leader.period_s
    qdot = (q_cmd[k_cut] - q_cmd[max(0, k_cut - 1)]) / max(dt[max(0, k_cut - 1)], 1e-9)
    a = cell.leader.accel_per_s * robot.speed_limit_rad_s
    J = robot.camera_state(q_cmd[k_cut]).J_world[:3]
    braking = float(np.sum(np.linalg.norm(J, axis=0) * qdot**2 / (2.0 * a)))
    bound = v0 * (cell.operator.dead_man_s + 2 * T + SERVO_LAG_S) + braking
    window = (t_follower >= cut) & (t_follower <= t[k_stop] + 2.0)
    return DeadManFigures(
        float(cut), v0, float(t[k_stop] - cut), float(np.linalg.norm(p[k_stop] - p[k_cut])),
        bound, float(err[window].max()) if np.any(window) else math.nan)


# -- in one process, on simulated time ------------------------------------------------------------
def run_in_process(cell: CellFile, duration_s: float = 20.0, estimate: str = "commanded",
                   seed: int = 0, controller: str | None = None) -> RunFigures:
    """One run datagram by datagram (no sockets, no clocks): the leader answered first, the
    follower half a cycle later, as on loopback. Both robots must share the cycle."""
    cell = _with_controller(cell, controller)
    if cell.follower.cycle_ms != cell.leader.cycle_ms:
        raise StereotrackError("run_in_process: the two robots must share the RSI cycle")
    operator = scripted_operator(cell, duration_s, seed)
    sessions = assemble(cell, operator, estimate=estimate, local=True,
                        lockstep_latency_s=LOCKSTEP_LATENCY_S)
    try:
        return _in_process(cell, sessions, operator, duration_s, estimate)
    finally:
        sessions.follower.source.close()


def _in_process(cell: CellFile, sessions: CellSessions, operator: ScriptedOperator,
                duration_s: float, estimate: str) -> RunFigures:
    import dataclasses

    from stereotrack.rsi.emulation.emulator import build_emulated_robot

    f_emu = build_emulated_robot(emulator_config(cell.follower), cell.follower.model)
    l_emu = build_emulated_robot(dataclasses.replace(emulator_config(cell.leader),
                                                     ipoc_start=7_000_000), cell.leader.model)
    T = cell.follower.period_s
    f_at, l_at = ("127.0.0.1", 40001), ("127.0.0.1", 40003)
    for _ in range(round(duration_s / T)):
        for emu, session, at, dt in ((l_emu, sessions.leader, l_at, -T / 2),
                                     (f_emu, sessions.follower, f_at, 0.0)):
            reply = session.answer(emu.datagram(), at, emu.t_s + dt)
            if reply is not None:
                emu.receive(reply)
            session.finish()
            emu.end_cycle()
        if f_emu.stopped or l_emu.stopped:
            break
    faults = tuple(x for x in (sessions.follower.fault, sessions.leader.fault,
                               sessions.drive.lost) if x)
    cut = None if operator.cut_at_s is None else operator.cut_at_s + T / 2  # operator clock
    return figures(cell, sessions, estimate, cell.follower.controller, f_emu.report(),
                   l_emu.report(), cut, duration_s, offset_s=0.0, faults=faults)


# -- over loopback, on the robots' clocks ---------------------------------------------------------
def run_loopback(cell: CellFile, duration_s: float = 60.0,
                 estimates: tuple[str, ...] = ("commanded", "kalman", "none"), seed: int = 0,
                 controller: str | None = None, ethernet_configs: dict[str, Any] | None = None,
                 emulated: dict[str, EmulatorConfig] | None = None,
                 on_live: Any = None, record: Any = None,
                 realtime: Any = None) -> list[RunFigures]:
    """One run per estimate on the same scripted motion (module docstring): a fresh server and
    fresh emulated robots each time, in two worker processes started once. ``emulated``: the
    emulated controllers' settings (default: from the cell file); ``record``: called with the
    estimate, a context manager giving the run's :class:`stereotrack.recording.Recorder` (or
    None); ``realtime`` (:class:`~stereotrack.rsi.timing.realtime.RealtimeSettings`): the
    server's real-time settings, and the priority and CPU of both emulated controllers (as in
    ``rsi demo``)."""
    import contextlib
    import dataclasses
    import time

    from stereotrack.rsi.emulation.workers import emulator_workers
    from stereotrack.rsi.pc.server import RsiServer, server_options
    from stereotrack.rsi.protocol.udp import UdpEndpoint
    from stereotrack.rsi.timing.realtime import RealtimeSettings
    from stereotrack.stopping import raise_if_stopped

    cell = _with_controller(cell, controller)
    rt = realtime or RealtimeSettings()
    emu = emulated or {}
    f_cfg = emu.get("follower") or emulator_config(cell.follower)
    l_cfg = dataclasses.replace(emu.get("leader") or emulator_config(cell.leader),
                                ipoc_start=7_000_000)
    T_f = cell.follower.period_s
    results = []
    with emulator_workers(2, "rsi-cell") as (w_follower, w_leader):
        for estimate in estimates:
            operator = scripted_operator(cell, duration_s, seed)
            sessions = assemble(cell, operator, estimate=estimate, local=True,
                                ethernet_configs=ethernet_configs, duration_s=duration_s)
            t0 = [0.0]
            # closing: the source's own resources (an image target's camera process)
            with contextlib.closing(sessions.follower.source), UdpEndpoint(
                    "127.0.0.1", 0) as ep_f, UdpEndpoint("127.0.0.1", 0) as ep_l, (
                    record(estimate) if record is not None else contextlib.nullcontext()) as rec:
                server = RsiServer(sessions.follower, ep_f, server_options(duration_s, rt),
                                   others=((sessions.leader, ep_l),))
                if rec is not None:
                    rec.attach_server(server)

                def start(ep_f: Any = ep_f, ep_l: Any = ep_l, sessions: Any = sessions,
                          t0: list = t0) -> None:
                    t0[0] = time.perf_counter()
                    sessions.drive.t0_s = t0[0]
                    w_leader.start(l_cfg, ep_l.address, duration_s + 1.0, 0.0,
                                   cell.leader.model, rt_priority=rt.rt_priority, cpu=rt.cpu)
                    w_follower.start(f_cfg, ep_f.address, duration_s + 1.0, T_f / 2,
                                     cell.follower.model, rt_priority=rt.rt_priority, cpu=rt.cpu)

                summary = server.run(on_start=start, on_live=on_live,
                                     live_interval_s=0.05 if on_live is not None else 1.0)
                if rec is not None:
                    rec.finish_server(server, summary)
            f_rep = w_follower.result(30.0)
            l_rep = w_leader.result(30.0)
            raise_if_stopped()  # Ctrl-C: this run braked to rest; no further run, no verdict
            if f_rep.clock_start_s is None or l_rep.clock_start_s is None:
                raise StereotrackError("the emulated robots did not report their clocks")
            offset = l_rep.clock_start_s - f_rep.clock_start_s
            cut = (None if operator.cut_at_s is None
                   else operator.cut_at_s + t0[0] - f_rep.clock_start_s)
            faults = tuple(x for x in (sessions.follower.fault, sessions.leader.fault,
                                       sessions.drive.lost) if x)
            results.append(figures(cell, sessions, estimate, cell.follower.controller, f_rep,
                                   l_rep, cut, duration_s, offset, faults))
    return results


def _with_controller(cell: CellFile, controller: str | None) -> CellFile:
    """``--controller krc4|krc2``: both robots of a dry run as that kind."""
    import dataclasses

    if controller is None:
        return cell
    return dataclasses.replace(cell, follower=dataclasses.replace(cell.follower,
                                                                  controller=controller),
                               leader=dataclasses.replace(cell.leader, controller=controller))
