"""``stereotrack surface run CELL --input gamepad|keyboard``: the tool path on the cell file's real
follower over RSI, moving only while a person holds the enabling input.

The server binds the follower's ``server_ip:port`` and accepts only its ``robot_ip`` (unless
``local``: an emulated robot on this machine), as ``cell run`` serves it; the session is the dry
run's (:mod:`stereotrack.cell.surface_run`: the surface planner through the safety layer), with
the operator's enabling input as the planner's dead-man
(:class:`~stereotrack.cell.surface_planner.SurfacePathPlanner`). There is no scripted mode: the
input is a person's (:func:`~stereotrack.cell.operator_input.require_human_input`). Before any
socket the part must be reachable from the cell's start position. The run ends at the path's
end (braking to rest, Stop sent), on SIGINT/SIGTERM, when the input is lost, or when the robot
has sent nothing for ``SILENT_ENDS_RUN_S`` (its RSI stopped: a Timeout, a fault, the program).

Figures, from what the server saw (the session's joint estimate, the commands it sent): those
of the simulated run over the path, the commands beyond the safety layer's limits, its clamps,
the dead-man's stops, the server's statistics (reply latency, the robot's Delay, lost packets),
and the surface cycle with its mesh query against the RSI cycle.
"""

from __future__ import annotations

import dataclasses
import logging
from dataclasses import dataclass
from typing import Any

import numpy as np

from stereotrack.cell.cell_file import CellFile
from stereotrack.cell.operator_input import OperatorInput, require_human_input
from stereotrack.cell.surface_planner import SurfacePathPlanner
from stereotrack.cell.surface_run import APPROACH_LIMIT_S, check_reachable, percentiles_us
from stereotrack.errors import StereotrackError
from stereotrack.sim.command_limits import commands_beyond_limits, rounding_tolerance_rad
from stereotrack.sim.surface_path_run import SurfacePathRun, SurfacePathSettings, path_figures
from stereotrack.surfaces import Surface
from stereotrack.tool_path import ToolPath

__all__ = ["SurfaceRobotRun", "run_surface_robot"]

log = logging.getLogger(__name__)

SILENT_ENDS_RUN_S = 2.0


@dataclass(frozen=True)
class SurfaceRobotRun:
    run: SurfacePathRun
    server: Any
    """The session's statistics (:class:`~stereotrack.rsi.pc.stats.StatsSummary`)."""
    cycle_us: dict[str, float]
    mesh_query_us: dict[str, float]
    period_s: float
    approach_s: float
    stops: tuple[Any, ...]
    failure: str | None

    def summary(self) -> dict[str, Any]:
        out = self.run.summary()
        r = self.server.reply_latency
        out.update({
            "cycle_us": self.cycle_us, "mesh_query_us": self.mesh_query_us,
            "rsi_cycle_us": 1e6 * self.period_s,
            "cycle_share_of_rsi_cycle": self.cycle_us["p99"] / (1e6 * self.period_s),
            "reply_latency_us": {"p50": r.p50_us, "p99": r.p99_us, "max": r.max_us},
            "safety_clamps": dict(self.server.clamps), "approach_s": self.approach_s,
            "over": "robot", "robot": {"datagrams": self.server.datagrams,
                                       "delay_max": self.server.robot_delay_max,
                                       "lost_packets": self.server.lost_robot_packets},
            "dead_man_stops": [{"t_s": x.t_s, "reason": x.reason} for x in self.stops],
            "failure": self.failure,
        })
        out.pop("clamped_cycles", None)
        out.pop("cycles_per_s", None)
        return out


def run_surface_robot(cell: CellFile, surface: Surface, path: ToolPath,
                      patch_vertices: np.ndarray, settings: SurfacePathSettings,
                      operator: OperatorInput, *, input_kind: str = "gamepad",
                      local: bool = False, listen: tuple[str, int] | None = None,
                      realtime: Any = None, on_start: Any = None,
                      first_datagram_s: float | None = None) -> SurfaceRobotRun:
    """The run (module docstring); ``input_kind`` names the operator's input (a person's, else
    InvalidInputError); ``listen`` replaces the cell file's address and ``on_start(address)``
    is called once it is bound and served (tests: an emulated robot sent there);
    ``first_datagram_s``: end the run when the robot has not sent within this long (None: wait
    until stopped, for the operator to start the robot's program)."""
    from stereotrack.cell.assemble import serve_settings
    from stereotrack.rsi.pc.factory import build_session
    from stereotrack.rsi.pc.server import RsiServer, server_options
    from stereotrack.rsi.pc.targets import StaticTarget
    from stereotrack.rsi.protocol.udp import UdpEndpoint
    from stereotrack.rsi.timing.realtime import RealtimeSettings

    require_human_input(input_kind, "--input", "the dry run against the emulated follower: "
                        "--emulated")
    s = dataclasses.replace(settings, period_s=cell.follower.period_s)
    check_reachable(cell, surface, path, s)
    robot = cell.follower_robot()
    planner = SurfacePathPlanner(robot, surface, path, s, APPROACH_LIMIT_S, operator=operator,
                                 dead_man_s=cell.operator.dead_man_s)
    fs = serve_settings(cell.follower, local=local, listen=listen)
    session, _ = build_session(fs, StaticTarget(path.points_world_m[0]), planner=planner)
    commands: dict[int, tuple[tuple[float, ...], int]] = {}

    def keep(sess: Any) -> None:  # each cycle's command (by IPOC), and the rollbacks so far
        if sess.last is not None:
            commands[sess.last.ipoc] = (sess.last.q_command_rad, sess.stats.rollbacks)

    session.recorder = keep
    host, port = listen if listen is not None else (cell.follower.server_ip, cell.follower.port)
    with UdpEndpoint(host, port) as endpoint:
        server = RsiServer(session, endpoint, server_options(None, realtime or
                                                             RealtimeSettings()))
        log.info("surface run: serving the follower on %s:%d (%s)", *endpoint.address,
                 "any sender" if local else cell.follower.robot_ip)
        stats = server.run(should_stop=_stop_rule(planner, session, first_datagram_s),
                           on_start=None if on_start is None
                           else lambda: on_start(endpoint.address))
    return _figures(cell, robot, surface, path, patch_vertices, s, planner, session, stats,
                    sorted(commands.items()))


def _stop_rule(planner: SurfacePathPlanner, session: Any,
               first_datagram_s: float | None) -> Any:
    """The server's ``should_stop``: the path is done, or the robot is silent (module
    docstring)."""
    import time

    seen = {"datagrams": 0, "t_s": time.perf_counter()}

    def should_stop() -> bool:
        if planner.done:
            return True
        now = time.perf_counter()
        n = session.stats.datagrams
        if n != seen["datagrams"]:
            seen.update(datagrams=n, t_s=now)
            return False
        if n == 0:
            return first_datagram_s is not None and now - seen["t_s"] > first_datagram_s
        if now - seen["t_s"] > SILENT_ENDS_RUN_S:
            log.error("surface run: the robot sent nothing for %.1f s: ending the run",
                      now - seen["t_s"])
            return True
        return False

    return should_stop


def _commands_per_cycle(q_start: np.ndarray, commands: list) -> tuple[np.ndarray, np.ndarray]:
    """The command the robot held each cycle, from the server's answers by IPOC
    ``[(ipoc, (q_command, rollbacks so far))]``, and where the robot held on its own: a cycle
    whose datagram never came (an IPOC gap: it kept its last command), an answer it did not use
    (Delay rose, taken back: the next command steps from the one before it)."""
    rows, held = [q_start], [False]
    if not commands:
        return np.array(rows), np.array(held)
    ipocs = np.array([k for k, _ in commands])
    step = int(np.median(np.diff(ipocs))) if len(ipocs) > 1 else 1
    prev_ipoc, prev_rollbacks = None, 0
    for ipoc, (q, rollbacks) in commands:
        if prev_ipoc is not None:
            for _ in range(max(0, (ipoc - prev_ipoc) // max(step, 1) - 1)):
                rows.append(rows[-1])
                held.append(True)
        rows.append(np.array(q))
        held.append(rollbacks > prev_rollbacks)
        if rollbacks > prev_rollbacks:
            held[-2] = True
        prev_ipoc, prev_rollbacks = ipoc, rollbacks
    return np.array(rows), np.array(held)


def _figures(cell: CellFile, robot: Any, surface: Surface, path: ToolPath,
             patch_vertices: np.ndarray, s: SurfacePathSettings, planner: SurfacePathPlanner,
             session: Any, stats: Any, commands: list) -> SurfaceRobotRun:
    failure = planner.failure or session.fault
    Q = np.array(planner.q_rad)
    if planner.t_release_s is None or len(Q) < 3:
        why = failure or "the run was stopped during the approach"
        raise StereotrackError(f"the path never began ({why})")
    if failure is None and not planner.done:
        failure = "the run was stopped before the path's end"
    t = np.asarray(planner.cycle_t_s)
    after = t >= planner.t_release_s
    q_start = np.radians(np.asarray(cell.follower.start_deg, dtype=float))
    C, held = _commands_per_cycle(q_start, commands)
    beyond = commands_beyond_limits(C, session.limits, q_start, rounding_tolerance_rad(4), held)
    run = path_figures(robot, surface, path, patch_vertices, t[after] - planner.t_release_s,
                       Q[after], s, np.asarray(planner.cycle_s)[after], dict(stats.clamps),
                       float(t[-1] - planner.t_release_s),
                       t_reference_s=np.asarray(planner.reference_t_s)[after])
    run = dataclasses.replace(run, commands_beyond_limits=beyond)
    first = planner.t_first_s if planner.t_first_s is not None else planner.t_release_s
    return SurfaceRobotRun(run, stats, percentiles_us(np.asarray(planner.cycle_s)[after]),
                           percentiles_us(np.asarray(planner.query_s)[after]), s.period_s,
                           float(planner.t_release_s - first), tuple(planner.stops), failure)
