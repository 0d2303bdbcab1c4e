"""The field matrix: the server against every reading of the protocol that real controllers
give, each cell to convergence (``stereotrack rsi matrix``).

Axes: controller {KR C4 4 ms, KR C2 12 ms} x mode {#ABSOLUTE, #RELATIVE} x ASPos {static,
setpoint} x Precision {4, 2, 1} x servo lag {0, 20, 60 ms} x target {a static point, a scripted
leader}; every robot applies the correction rounded to 2 decimals (the coarsest seen). A cell
runs the follower (and the leader) emulated, for ``duration_s`` of robot time, either over
loopback (:func:`run_loopback`: the server in this process, the emulated robots in worker
processes, on their clocks) or in one process on simulated time (:func:`run_in_process`: the
same session, emulated robot and leader target, datagram by datagram, no sockets; the tests'
small matrix).

Figures per cell, from the emulated robots' own actual axes (not the quantised values they
send): the pointing error (angle between the camera axis and the line to the target point) at
the end and its maximum after ``settle_s``; the largest commanded step over the robot's speed
limit; faults; late packets; what the server told of the robot (ASPos reading, decimals).

The bound of a cell (:func:`quantisation_bound_deg`): at rest the follower's axes are within
d = Delta/2 + 10^-2/2 of the converged command (Delta = 10^-p, the Precision; the start position
was read rounded by Delta/2, the robot rounds the correction by 10^-2/2) and the leader's
measured axes, through which the server sees the target point, within Delta/2 of its actual ones:

    angle <= sum_i |dy/dq_i| d  +  sum_j |dp/dq_leader,j| (Delta/2) / |p - x|   (first order)

(y the unit line of sight in camera coordinates, eq 37; p the target, x the camera). A cell
converges when its final error is within that bound (+ 1e-3 deg), its maximum after settling
within the bound plus the settling tolerance, its axes after settling reverse direction at most
``MAX_SETTLED_REVERSALS`` times (a limit cycle reverses them all the time: a controller fed the
quantised measurement does), with no fault and no step beyond the limits.
"""

from __future__ import annotations

import dataclasses
import itertools
import logging
import math
from collections.abc import Callable, Iterable
from contextlib import ExitStack
from dataclasses import dataclass
from typing import Any, NamedTuple

import numpy as np

from stereotrack.errors import InvalidInputError, StereotrackError
from stereotrack.rsi.emulation.emulated_robot import EmulatorConfig, EmulatorReport
from stereotrack.rsi.emulation.workers import emulator_workers
from stereotrack.rsi.protocol.codec import Mode
from stereotrack.sim.simulator import angle_errors_rad

__all__ = [
    "APPLY_DECIMALS",
    "MatrixCell",
    "MatrixResult",
    "full_matrix",
    "quantisation_bound_deg",
    "run_in_process",
    "run_loopback",
    "small_matrix",
]

log = logging.getLogger(__name__)

APPLY_DECIMALS = 2
"""Every emulated robot of the matrix rounds the correction it applies to this."""
FOLLOWER_Q0_DEG = (0.0, -90.0, 90.0, 0.0, 45.0, 0.0)
LEADER_Q0_DEG = (0.0, -90.0, 90.0, 0.0, 90.0, 0.0)
LEADER_BASE_XYZ_M = (2.6, 0.0, 0.0)
LEADER_BASE_RPY_DEG = (0.0, 0.0, 180.0)
STATIC_TARGET_M = (1.8, 0.6, 0.9)
"""In the follower's base frame: about 37 deg off the camera axis at the start."""
LEADER_PATH = "move"
LEADER_PATH_PERIOD_S = 2.0
"""The leader's scripted move (paths.py ``move``): at rest from 1.7 x 2 s = 3.4 s on."""
SETTLED_TOL_DEG = 0.02
MAX_SETTLED_REVERSALS = 2
"""A converging axis may overshoot once (servo lag and a cycle of control delay)."""
_STILL_DEG = 1e-6
_TRACE_EVERY_S = 0.02


class MatrixCell(NamedTuple):
    cycle_ms: int
    mode: Mode
    aspos: str
    precision: int
    servo_lag_ms: float
    target: str
    """``static`` or ``leader``."""

    @property
    def controller(self) -> str:
        return "krc4" if self.cycle_ms == 4 else "krc2"

    def label(self) -> str:
        return (f"{self.controller} {self.mode.value:8s} aspos={self.aspos:8s} "
                f"p={self.precision} lag={self.servo_lag_ms:g}ms {self.target}")


@dataclass(frozen=True)
class MatrixResult:
    cell: MatrixCell
    final_error_deg: float
    max_error_after_settle_deg: float
    bound_deg: float
    """The quantisation bound at the final configuration (module docstring)."""
    settled_motion_deg: float
    """The largest peak-to-peak motion of an actual axis after ``settle_s``."""
    settled_reversals: int
    """Direction reversals of the actual axes after ``settle_s`` (a limit cycle shows here;
    converging, each axis moves one way)."""
    max_step_ratio: float
    """Largest commanded step over the robot's speed limit (v_max T)."""
    faults: tuple[str, ...]
    late_packets: int
    aspos_reading: str
    robot_decimals: int | None
    prepared_answers: int
    full_answers: int

    @property
    def converged(self) -> bool:
        return (not self.faults and self.max_step_ratio <= 1.0
                and self.settled_reversals <= MAX_SETTLED_REVERSALS
                and self.final_error_deg <= self.bound_deg + 1e-3
                and self.max_error_after_settle_deg <= self.bound_deg + SETTLED_TOL_DEG)

    def to_dict(self) -> dict[str, Any]:
        d = dataclasses.asdict(self)
        d["cell"] = {**self.cell._asdict(), "mode": self.cell.mode.value,
                     "controller": self.cell.controller}
        d["converged"] = self.converged
        return d


def full_matrix(targets: Iterable[str] = ("static", "leader")) -> list[MatrixCell]:
    return [MatrixCell(c, m, a, p, lag, t) for t, c, m, a, p, lag in itertools.product(
        targets, (4, 12), (Mode.ABSOLUTE, Mode.RELATIVE), ("static", "setpoint"), (4, 2, 1),
        (0.0, 20.0, 60.0))]


def small_matrix() -> list[MatrixCell]:
    """A covering subset: every value of every axis, every pair of (mode, ASPos), both
    controllers with the coarsest precision and the longest lag."""
    A, R = Mode.ABSOLUTE, Mode.RELATIVE
    return [
        MatrixCell(4, A, "static", 4, 20.0, "static"),
        MatrixCell(4, R, "setpoint", 1, 60.0, "static"),
        MatrixCell(12, A, "setpoint", 2, 0.0, "static"),
        MatrixCell(12, R, "static", 1, 60.0, "static"),
        MatrixCell(4, A, "setpoint", 1, 60.0, "leader"),
        MatrixCell(12, R, "static", 4, 20.0, "leader"),
    ]


def _emulator_config(cell: MatrixCell, role: str, duration_s: float) -> EmulatorConfig:
    every = max(1, round(_TRACE_EVERY_S * 1e3 / cell.cycle_ms))
    common = {"cycle_ms": cell.cycle_ms, "aspos": cell.aspos, "precision": cell.precision,
              "apply_decimals": APPLY_DECIMALS, "servo_lag_s": cell.servo_lag_ms / 1e3,
              "trace_every": every, "timeout_packets": 100}
    if role == "follower":
        return EmulatorConfig(mode=cell.mode, q0_deg=FOLLOWER_Q0_DEG, **common)
    return EmulatorConfig(mode=Mode.ABSOLUTE, q0_deg=LEADER_Q0_DEG, path=LEADER_PATH,
                          path_period_s=LEADER_PATH_PERIOD_S, ipoc_start=7_000_000, **common)


# -- the figures ----------------------------------------------------------------------------------
class _Robots(NamedTuple):
    follower: Any
    leader: Any


def _robots() -> _Robots:
    from stereotrack.robot import load_robot
    from stereotrack.rsi.pc.factory import T_from_xyz_rpy

    return _Robots(load_robot("kr16_2"), load_robot(
        "kr16_2", T_world_base=T_from_xyz_rpy(LEADER_BASE_XYZ_M, LEADER_BASE_RPY_DEG)))


def quantisation_bound_deg(robots: Any, q_follower: np.ndarray, p_m: np.ndarray,
                           precision: int, q_leader: np.ndarray | None = None) -> float:
    """The bound of a cell at the given configuration (module docstring)."""
    from stereotrack.line_of_sight import line_of_sight

    half = 0.5 * 10.0 ** -precision
    d_rad = math.radians(half + 0.5 * 10.0 ** -APPLY_DECIMALS)
    los = line_of_sight(robots.follower.camera_state(q_follower), p_m)
    bound = float(np.linalg.norm(los.dy_dq, axis=0).sum()) * d_rad
    if q_leader is not None:
        J = robots.leader.camera_state(q_leader).J_world[:3]  # tool0 origin: the target point
        bound += float(np.linalg.norm(J, axis=0).sum()) * math.radians(half) / los.distance_m
    return math.degrees(bound)


def _figures(cell: MatrixCell, robots: _Robots, follower: EmulatorReport,
             leader: EmulatorReport | None, settle_s: float, stats: Any,
             offset_s: float = 0.0) -> MatrixResult:
    """Figures from the robots' traces; ``offset_s``: the leader's clock minus the follower's."""
    f = np.array(follower.trace)
    if f.size == 0:
        raise StereotrackError(f"{cell.label()}: the follower recorded no trace")
    t = f[:, 0]
    n = (f.shape[1] - 1) // 2
    q = f[:, 1:1 + n]
    if cell.target == "static":
        p = np.tile(np.array(STATIC_TARGET_M), (len(t), 1))
        q_lead = None
    else:
        if leader is None or not leader.trace:
            raise StereotrackError(f"{cell.label()}: the leader recorded no trace")
        lt = np.array(leader.trace)
        tl = lt[:, 0] + offset_s
        q_lead_all = np.column_stack([np.interp(t, tl, lt[:, 1 + j])
                                      for j in range((lt.shape[1] - 1) // 2)])
        p = np.array([robots.leader.camera_pose(qj)[0] for qj in q_lead_all])
        q_lead = q_lead_all[-1]
    err = np.degrees(angle_errors_rad(robots.follower, q, p))
    after = err[t >= settle_s]
    faults = tuple(x for x in (follower.fault, None if leader is None else leader.fault,
                               getattr(stats, "fault", None)) if x)
    late = follower.late + (0 if leader is None else leader.late)
    settled = np.degrees(q[t >= settle_s])
    motion = float(np.ptp(settled, axis=0).max()) if len(settled) else math.nan
    return MatrixResult(
        cell, float(err[-1]), float(after.max()) if after.size else math.nan,
        quantisation_bound_deg(robots, q[-1], p[-1], cell.precision, q_lead), motion,
        _reversals(settled),
        float(follower.max_speed_ratio), faults, int(late), stats.aspos_reading,
        stats.robot_decimals, int(stats.prepared_answers), int(stats.full_answers))


def _reversals(q_deg: np.ndarray) -> int:
    """Sign changes between consecutive moves (over _STILL_DEG) of each axis, summed."""
    n = 0
    for column in np.diff(q_deg, axis=0).T:
        moves = np.sign(column[np.abs(column) > _STILL_DEG])
        n += int(np.count_nonzero(moves[1:] != moves[:-1]))
    return n


# -- in one process, on simulated time ------------------------------------------------------------
def run_in_process(cell: MatrixCell, duration_s: float = 7.0, settle_s: float = 5.5,
                   robots: _Robots | None = None) -> MatrixResult:
    """One cell datagram by datagram, no sockets: the server's answer path (answer, finish) on
    the robot's clock; the leader (if any) is answered first, half a cycle earlier."""
    from stereotrack.rsi.emulation.emulator import build_emulated_robot
    from stereotrack.rsi.pc.factory import build_session, leader_target

    robots = robots or _robots()
    follower = build_emulated_robot(_emulator_config(cell, "follower", duration_s))
    leader = (build_emulated_robot(_emulator_config(cell, "leader", duration_s))
              if cell.target == "leader" else None)
    settings = _serve_settings(cell, duration_s)
    target = leader_target(settings, _NoSocket()) if leader is not None else None
    session, _ = build_session(settings, target)
    robot_at = ("127.0.0.1", 40001)
    leader_at = ("127.0.0.1", 40003)
    T = cell.cycle_ms / 1e3
    for _ in range(round(duration_s / T)):
        if leader is not None and target is not None:
            d = leader.datagram()
            reply = target.handle(d, leader_at, leader.t_s - T / 2)
            if reply is not None:
                leader.receive(reply)
            leader.end_cycle()
        d = follower.datagram()
        reply = session.answer(d, robot_at, follower.t_s)
        if reply is not None:
            follower.receive(reply)
        session.finish()
        follower.end_cycle()
        if follower.stopped:
            break
    stats = session.stats.summary(session.link)
    return _figures(cell, robots, follower.report(), None if leader is None else leader.report(),
                    settle_s, _Stats(stats, session.fault), offset_s=-T / 2)


class _NoSocket:
    """Stands in for the leader's endpoint in one process (datagrams are handed over)."""

    def settimeout(self, timeout_s: float) -> None:
        return None

    def close(self) -> None:
        return None


class _Stats:
    """The summary's fields the figures use, with the session's fault."""

    def __init__(self, summary: Any, fault: str | None) -> None:
        self.aspos_reading = summary.aspos_reading
        self.robot_decimals = summary.robot_decimals
        self.prepared_answers = summary.prepared_answers
        self.full_answers = summary.full_answers
        self.fault = fault


def _serve_settings(cell: MatrixCell, duration_s: float) -> Any:
    from stereotrack.rsi.pc.factory import ServeSettings

    common = {"listen": ("127.0.0.1", 0), "mode": cell.mode, "period_s": cell.cycle_ms / 1e3,
              "stop_element": True, "duration_s": duration_s}
    if cell.target == "static":
        return ServeSettings(target_m=STATIC_TARGET_M, **common)
    # P = 0: the cells are about convergence to rest within the quantisation bound
    return ServeSettings(leader_listen=("127.0.0.1", 0), leader_base_xyz_m=LEADER_BASE_XYZ_M,
                         leader_base_rpy_deg=LEADER_BASE_RPY_DEG, leader_estimate="none",
                         **common)


# -- over loopback, on the robots' clocks ---------------------------------------------------------
def run_loopback(cells: list[MatrixCell], duration_s: float = 7.0, settle_s: float = 5.5,
                 on_result: Callable[[MatrixResult], None] | None = None,
                 rt_priority: int | None = None) -> list[MatrixResult]:
    """Every cell over loopback: the server here, the emulated robots in two worker
    processes (started once), each cell a fresh server and fresh robots; with
    ``rt_priority``, the server's loop and both robots' at SCHED_FIFO that priority (where
    permitted; else a warning each and as before): on a busy machine the robots otherwise stop
    at their RSI Timeout, their own cycles late."""
    from stereotrack.rsi.pc.factory import open_server

    if not (math.isfinite(duration_s) and duration_s > settle_s > 0):
        raise InvalidInputError("duration_s", f"a duration > settle_s ({settle_s} s)",
                                f"{duration_s}")
    robots = _robots()
    results = []
    with emulator_workers(2, "rsi-matrix") as (w_follower, w_leader):
        for cell in cells:
            T = cell.cycle_ms / 1e3
            with ExitStack() as stack:
                settings = dataclasses.replace(_serve_settings(cell, duration_s),
                                               rt_priority=rt_priority)
                server = stack.enter_context(open_server(settings))

                def start(server: Any = server, cell: MatrixCell = cell, T: float = T) -> None:
                    w_follower.start(_emulator_config(cell, "follower", duration_s),
                                     server.endpoint.address, duration_s + 1.0, 0.0,
                                     rt_priority=rt_priority)
                    if cell.target == "leader":
                        # the leader's run ends with the server's: beyond it, a stopped server's
                        # missing answers would count as late
                        w_leader.start(_emulator_config(cell, "leader", duration_s),
                                       server.session.source.endpoint.address, duration_s,
                                       T / 2, rt_priority=rt_priority)

                summary = server.run(on_start=start)
                fault = server.session.fault
            reports = {"follower": w_follower.result(duration_s + 30.0)}
            if cell.target == "leader":
                reports["leader"] = w_leader.result(duration_s + 30.0)
            f, lead = reports["follower"], reports.get("leader")
            offset = 0.0 if lead is None else lead.clock_start_s - f.clock_start_s
            result = _figures(cell, robots, f, lead, settle_s, _Stats(summary, fault), offset)
            results.append(result)
            if on_result is not None:
                on_result(result)
    return results
