"""``stereotrack surface run CELL --emulated``: a tool path on the cell file's follower over RSI,
against its emulated controller (the dry run before the real robot).

The follower's session (:func:`~stereotrack.rsi.pc.factory.build_session` from the cell file's
follower, as ``cell run`` serves it) with the surface planner
(:class:`~stereotrack.cell.surface_planner.SurfacePathPlanner`): every step through its safety
layer into the RSI answer. The controller is an emulated KR C4 (or KR C2) set up as the cell
file says (:func:`~stereotrack.cell.dry_run.emulator_config`: its start position, mode,
correction window, monitor, Timeout, Precision), recording its own axes every cycle. Either over
loopback (the server in this process, the robot in a worker process on its own clock, as ``cell
check``) or in one process on simulated time (``in_process``: datagram by datagram, the tests').

With an ``operator`` (a person's gamepad or keyboard), the robot moves only while the enabling
input is held (the planner's dead-man, the cell file's ``dead_man_s``); without one the path
runs by itself, which is for the emulated robot only.

Before any socket: the part must be reachable from the cell's start position (the simulated
approach, :func:`~stereotrack.sim.surface_path_run.approach`, gets there, within the correction
window), else :class:`~stereotrack.errors.InvalidInputError`.

Figures, from the emulated robot's own axes over the path (from the reference's release):
those of the simulated run (:func:`~stereotrack.sim.surface_path_run.path_figures`), the
commands beyond the safety layer's limits (what the robot applied, against them, with the wire's
rounding: :mod:`stereotrack.sim.command_limits`), the safety layer's clamps, the robot's own
report (cycles, late answers, fault, largest step against its speed limit), the server's reply
latency, and the planner's cycle (controller with the mesh query) and the mesh query alone,
against the RSI cycle and against the pointing cycle: the stereographic controller of ``cell
run``'s follower in the same (numpy) implementation, timed at the run's joints (its compiled
form, :class:`~stereotrack.fast.FastPointingController`, which ``cell run`` serves, takes a
few microseconds).
"""

from __future__ import annotations

import dataclasses
import logging
import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from stereotrack.cell.cell_file import CellFile
from stereotrack.cell.surface_planner import SurfacePathPlanner
from stereotrack.errors import InvalidInputError, StereotrackError
from stereotrack.rsi.emulation.emulated_robot import EmulatorReport
from stereotrack.sim.command_limits import commands_beyond_limits, rounding_tolerance_rad
from stereotrack.sim.surface_path_run import (
    SurfacePathRun,
    SurfacePathSettings,
    approach,
    path_figures,
)
from stereotrack.surfaces import Surface
from stereotrack.tool_path import ToolPath

__all__ = ["APPROACH_LIMIT_S", "SurfaceCellRun", "check_reachable", "percentiles_us",
           "run_surface_cell"]

log = logging.getLogger(__name__)

APPROACH_LIMIT_S = 30.0
_ADDRESS = ("127.0.0.1", 40001)


@dataclass(frozen=True)
class SurfaceCellRun:
    run: SurfacePathRun
    """The path's figures from the robot's axes (``commands_beyond_limits`` over the whole run,
    approach included)."""
    robot: EmulatorReport
    """The emulated controller's report (without its trace)."""
    clamps: dict[str, int]
    """Cycles the safety layer changed the command, by kind (the whole run)."""
    reply_us: dict[str, float]
    """The server's reply latency (p50, p99, max; in-process: none)."""
    cycle_us: dict[str, float]
    """The planner's cycle over the path: controller with the mesh query (median, p99)."""
    mesh_query_us: dict[str, float]
    """The mesh query alone, over the path (median, p99)."""
    pointing_cycle_us: dict[str, float]
    """The stereographic pointing cycle at the same joints (median, p99; module docstring)."""
    approach_s: float
    period_s: float
    over: str
    """``loopback`` or ``in-process``."""
    failure: str | None
    stops: tuple[Any, ...] = ()
    """The dead-man's stops (with an operator): when, why."""

    def summary(self) -> dict[str, Any]:
        """The ``--json`` figures: the simulated run's and the RSI's."""
        out = self.run.summary()
        r = self.robot
        out.update({
            "cycle_us": self.cycle_us, "mesh_query_us": self.mesh_query_us,
            "pointing_cycle_us": self.pointing_cycle_us,
            "rsi_cycle_us": 1e6 * self.period_s,
            "cycle_share_of_rsi_cycle": self.cycle_us["p99"] / (1e6 * self.period_s),
            "reply_latency_us": self.reply_us, "safety_clamps": self.clamps,
            "approach_s": self.approach_s, "over": self.over,
            "robot": {"cycles": r.cycles, "late": r.late, "stop": r.stop_reason,
                      "fault": r.fault, "max_speed_ratio": r.max_speed_ratio,
                      "max_accel_ratio": r.max_accel_ratio,
                      "window_saturations": r.window_saturations},
            "dead_man_stops": [{"t_s": x.t_s, "reason": x.reason} for x in self.stops],
            "failure": self.failure,
        })
        out.pop("clamped_cycles", None)
        out.pop("cycles_per_s", None)
        return out


def percentiles_us(values_s: np.ndarray) -> dict[str, float]:
    """Median and p99 of times in seconds, in microseconds (nan for none)."""
    us = 1e6 * np.asarray(values_s, dtype=float)
    if us.size == 0:
        return {"median": math.nan, "p99": math.nan}
    return {"median": float(np.median(us)), "p99": float(np.percentile(us, 99))}


def check_reachable(cell: CellFile, surface: Surface, path: ToolPath,
                    settings: SurfacePathSettings) -> np.ndarray:
    """The joints at the path's start from the cell's start position (simulated approach);
    InvalidInputError: out of reach, or beyond the correction window."""
    robot = cell.follower_robot()
    q0 = np.radians(np.asarray(cell.follower.start_deg, dtype=float))
    q = approach(robot, surface, settings, q0, path.points_world_m[0])
    window = math.radians(cell.follower.correction_window_deg - 1.0)
    far = np.abs(q - q0)
    if np.any(far > window):
        i = int(np.argmax(far))
        raise InvalidInputError(
            "part pose", f"a path start within the correction window (+-"
            f"{cell.follower.correction_window_deg:g} deg of {cell.source}'s follower start_deg)",
            f"A{i + 1} at {math.degrees(q[i]):.1f} deg, {math.degrees(far[i]):.1f} deg from "
            f"the start")
    return q


def run_surface_cell(cell: CellFile, surface: Surface, path: ToolPath,
                     patch_vertices: np.ndarray, settings: SurfacePathSettings, *,
                     in_process: bool = False, realtime: Any = None,
                     operator: Any = None) -> SurfaceCellRun:
    """The run (module docstring). ``settings.period_s`` is replaced by the follower's cycle;
    ``operator``: the enabling input (:class:`~stereotrack.cell.operator_input.OperatorInput`;
    None: the path by itself); the run then ends at the path's end or on a stop signal."""
    from stereotrack.cell.assemble import serve_settings
    from stereotrack.cell.dry_run import emulator_config
    from stereotrack.rsi.pc.factory import build_session
    from stereotrack.rsi.pc.targets import StaticTarget

    s = dataclasses.replace(settings, period_s=cell.follower.period_s)
    check_reachable(cell, surface, path, s)
    robot = cell.follower_robot()
    planner = SurfacePathPlanner(robot, surface, path, s, APPROACH_LIMIT_S, operator=operator,
                                 dead_man_s=cell.operator.dead_man_s)
    duration = APPROACH_LIMIT_S + s.settle_s + path.length_m / s.speed_m_s + 5.0
    if operator is not None:  # held by a person: as long as the path takes (or Ctrl-C)
        duration = 3600.0 if not in_process else 4 * duration
    fs = serve_settings(cell.follower, local=True, duration_s=duration)
    session, _ = build_session(fs, StaticTarget(path.points_world_m[0]), planner=planner)
    cfg = dataclasses.replace(emulator_config(cell.follower), trace_every=1)
    if in_process:
        report, clock_start = _in_process(cell, session, planner, cfg, duration)
        reply = {"p50": math.nan, "p99": math.nan, "max": math.nan}
    else:
        report, clock_start, stats = _loopback(cell, session, planner, cfg, duration, realtime)
        reply = {"p50": stats.reply_latency.p50_us, "p99": stats.reply_latency.p99_us,
                 "max": stats.reply_latency.max_us}
    return _figures(cell, robot, surface, path, patch_vertices, s, planner, session, report,
                    clock_start, reply, "in-process" if in_process else "loopback",
                    rounding_tolerance_rad(cfg.apply_decimals))


def _in_process(cell: CellFile, session: Any, planner: SurfacePathPlanner, cfg: Any,
                duration_s: float) -> tuple[EmulatorReport, float]:
    from stereotrack.rsi.emulation.emulator import build_emulated_robot

    emu = build_emulated_robot(cfg, cell.follower.model)
    for _ in range(int(math.ceil(duration_s / emu.period_s))):
        reply = session.answer(emu.datagram(), _ADDRESS, emu.t_s)
        if reply is not None:
            emu.receive(reply)
        session.finish()
        emu.end_cycle()
        if planner.done and not session.stop_requested:
            session.request_stop()
        if emu.stopped:
            break
    return emu.report(), 0.0


def _loopback(cell: CellFile, session: Any, planner: SurfacePathPlanner, cfg: Any,
              duration_s: float, realtime: Any) -> tuple[EmulatorReport, float, Any]:
    from stereotrack.rsi.emulation.workers import emulator_workers
    from stereotrack.rsi.pc.server import RsiServer, server_options
    from stereotrack.rsi.protocol.udp import UdpEndpoint
    from stereotrack.rsi.timing.realtime import RealtimeSettings
    from stereotrack.stopping import raise_if_stopped

    rt = realtime or RealtimeSettings()
    with emulator_workers(1, "surface-follower") as (worker,), \
            UdpEndpoint("127.0.0.1", 0) as endpoint:
        server = RsiServer(session, endpoint, server_options(duration_s, rt))

        def start() -> None:
            worker.start(cfg, endpoint.address, duration_s + 1.0, 0.0, cell.follower.model,
                         rt_priority=rt.rt_priority, cpu=rt.cpu)

        stats = server.run(on_start=start, should_stop=lambda: planner.done)
        report = worker.result(30.0)
    raise_if_stopped()
    if report.clock_start_s is None:
        raise StereotrackError("the emulated robot did not report its clock")
    return report, report.clock_start_s, stats


def _figures(cell: CellFile, robot: Any, surface: Surface, path: ToolPath,
             patch_vertices: np.ndarray, s: SurfacePathSettings, planner: SurfacePathPlanner,
             session: Any, report: EmulatorReport, clock_start_s: float,
             reply: dict[str, float], over: str, tol_rad: float) -> SurfaceCellRun:
    if not report.trace:
        raise StereotrackError("the emulated robot recorded no trace (it never cycled)")
    trace = np.array(report.trace)
    n = robot.n_joints
    t_robot, q_act, q_cmd = trace[:, 0], trace[:, 1:1 + n], trace[:, 1 + n:1 + 2 * n]
    limits = session.limits
    q_start = np.radians(np.asarray(cell.follower.start_deg, dtype=float))
    Q = np.vstack([q_start, q_cmd])  # trace row r (robot time r T): the command before cycle r
    held = np.zeros(len(Q), dtype=bool)
    late = np.rint(np.asarray(report.late_at_s) / s.period_s).astype(int) + 2
    held[late[late < len(Q)]] = True  # a late cycle k: its hold is the command of row k + 2
    beyond = commands_beyond_limits(Q, limits, q_start, tol_rad, held)
    failure = planner.failure or report.fault
    if failure is None and report.stop_reason not in (None, "stop_requested"):
        failure = (f"the robot's RSI stopped ({report.stop_reason}, {report.late} late answers) "
                   f"at {t_robot[-1]:.1f} s, before the path's end")
    if failure is None and not planner.done:
        failure = "the run ended before the path's end"
    t_release = planner.t_release_s
    if t_release is None:
        failure = failure or "the reference was never released (the approach did not finish)"
        t_release = t_robot[-1] + clock_start_s
    t_rel = t_robot - (t_release - clock_start_s)
    keep = t_rel >= 0
    if keep.sum() < 3:
        raise StereotrackError(f"the robot's RSI ended before the path ({failure or 'no cause'})")
    cyc_t = np.asarray(planner.cycle_t_s)
    on_path = cyc_t >= t_release
    cycle = np.asarray(planner.cycle_s)[on_path]
    query = np.asarray(planner.query_s)[on_path]
    clamps = dict(session.stats.clamps)
    at = np.searchsorted(cyc_t, t_robot[keep] + clock_start_s, side="right") - 1
    t_ref = np.where(at >= 0, np.asarray(planner.reference_t_s)[np.maximum(at, 0)], np.nan)
    run = path_figures(robot, surface, path, patch_vertices, t_rel[keep], q_act[keep], s, cycle,
                       clamps, float(t_rel[keep][-1]), t_reference_s=t_ref)
    run = dataclasses.replace(run, commands_beyond_limits=beyond)
    first = planner.t_first_s if planner.t_first_s is not None else t_release
    return SurfaceCellRun(run, dataclasses.replace(report, trace=()), clamps, reply,
                          percentiles_us(cycle), percentiles_us(query),
                          _pointing_cycle_us(robot, q_act[keep], path.points_world_m[0],
                                             s.period_s),
                          float(t_release - first), s.period_s, over, failure,
                          tuple(planner.stops))


def _pointing_cycle_us(robot: Any, Q: np.ndarray, p_m: np.ndarray, period_s: float,
                       samples: int = 300) -> dict[str, float]:
    """The stereographic controller's cycle (numpy) at up to ``samples`` of the joints Q."""
    import time

    from stereotrack.controller import PointingController
    from stereotrack.tasks import make_task

    ctrl = PointingController(robot, make_task("stereographic"), gain_per_s=2.0,
                              period_s=period_s)
    spent = []
    for q in Q[:: max(1, len(Q) // samples)]:
        started = time.perf_counter()
        ctrl.step_unchecked(q, p_m, None)
        spent.append(time.perf_counter() - started)
    return percentiles_us(np.asarray(spent))

