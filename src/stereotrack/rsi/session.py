"""One follower robot's RSI session: a datagram in, the answer out (no sockets; the hot path).

Per valid robot datagram (IPOC k, measured axes q_k):

1. Sender: the session locks onto the first sender that passes ``robot_address`` with a valid
   datagram and ignores (counts) every other one.
2. The first datagram fixes the start position q_s (ASPos, else AIPos; validated once with the
   robot's range). The safety layer starts there, at rest.
3. The link monitor reads IPOC and ``Delay``: answers the robot did not use (Delay rose by more
   than the robot packets that never reached us) are taken back (the robot kept its previous
   command), and after any lost cycle the robot is known to have stood still for it.
4. Target and watchdog give p and a speed scale c in [0, 1]; the controller (eq 8) gives q_dot at
   q_k; the desired command is q_cmd + c q_dot T, clamped by the safety layer. It holds still
   instead when the target is stale, a measured position is out of range, the robot cycles
   faster than the configured period, its programmed position moves, or a stop is requested.
   By default (``pipeline``) the controller runs in :meth:`FollowerSession.think`, after the
   answer has gone out, and its step is used for the next datagram: the reply path is only
   parse, checks, safety layer and format (tens of microseconds), at the cost of one cycle of
   control delay. The safety layer always runs in the reply path, on the current state.
5. The answer echoes IPOC k with the configured SENTYPE:
       #ABSOLUTE:  AK = round(q_cmd - q_s)                 (deg; the robot holds it: HOLDON=1)
       #RELATIVE:  AK = round(q_cmd - q_s) - previous AK   (an increment: HOLDON=0)
   Rounding the total first keeps #RELATIVE free of drift. After a stop request the robot brakes
   to rest within the acceleration bound and then the Stop element (where configured) is 1.

Malformed datagrams never raise: they are rejected, counted by reason and logged (rate-limited).
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from stereotrack.controller import PointingController
from stereotrack.errors import StereotrackError
from stereotrack.rsi.codec import IpocOnlyDatagram, Mode, RobDatagram, SenFormatter, parse_rob
from stereotrack.rsi.errors import DatagramError
from stereotrack.rsi.link_monitor import LinkMonitor
from stereotrack.rsi.safety import Clamp, SafetyLayer, SafetyLimits
from stereotrack.rsi.stats import SessionStats
from stereotrack.rsi.targets import TargetSource
from stereotrack.rsi.watchdog import TargetWatchdog, WatchdogState

__all__ = ["CycleRecord", "FollowerSession", "SessionConfig"]

log = logging.getLogger(__name__)

_PERIOD_TOO_SHORT = 0.7
"""Hold still when the robot's median cycle is below this fraction of the configured one."""
_SETPOINT_MOVED_DEG = 0.01


@dataclass(frozen=True)
class SessionConfig:
    mode: Mode = Mode.ABSOLUTE
    robot_address: str | None = None
    """Accept only this sender host (None: the first sender)."""
    restart_after_s: float = 0.5
    """A silence this long ends the robot's RSI session; the next datagram starts a new one."""
    pipeline: bool = True
    """Answer with the step computed after the previous answer (the controller runs between
    datagrams: a short reply path, one cycle more control delay); False: compute it from this
    datagram before answering."""


class CycleRecord(NamedTuple):
    """The last cycle, for live figures and tests."""

    t_s: float
    ipoc: int
    q_measured_rad: tuple[float, ...]
    q_command_rad: tuple[float, ...]
    clamped: Clamp
    watchdog: WatchdogState
    angle_error_rad: float


class FollowerSession:
    """The per-datagram handler (module docstring).

    Args:
        controller: the follower's pointing controller (its period is the RSI cycle).
        limits: the safety layer's bounds.
        source: the target source.
        formatter: the answer format of the robot's RSI context.
        config: mode and sender filter.
        watchdog: the target watchdog (default: 0.1 s stale, 0.5 s ramp).
        stats: statistics to fill (default: new).
    """

    def __init__(self, controller: PointingController, limits: SafetyLimits,
                 source: TargetSource, formatter: SenFormatter,
                 config: SessionConfig | None = None, *,
                 watchdog: TargetWatchdog | None = None,
                 stats: SessionStats | None = None) -> None:
        self.controller = controller
        self.robot = controller.robot
        self.limits = limits
        self.source = source
        self.formatter = formatter
        self.config = config or SessionConfig()
        self.period_s = controller.period_s
        self.watchdog = watchdog or TargetWatchdog()
        self.stats = stats or SessionStats(self.period_s)
        self.link = LinkMonitor(self.period_s)
        self.peer: tuple[str, int] | None = None
        self.safety: SafetyLayer | None = None
        self.fault: str | None = None
        self.last: CycleRecord | None = None
        self.stop_requested = False
        self.stop_sent = False
        self._decimals = formatter.decimals
        self._start_deg: np.ndarray | None = None
        self._total_deg = [0.0] * self.robot.n_joints
        self._start_deg_l: list[float] = []
        self._t_last: float | None = None
        self._lo_l = (self.robot.lower_rad - 1e-9).tolist()
        self._hi_l = (self.robot.upper_rad + 1e-9).tolist()
        self._log_counts: dict[str, int] = {}
        self._pending: tuple[list[float], float] | None = None
        self._plan: list[float] | None = None
        self._angle = math.nan

    # -- control ---------------------------------------------------------------------------------
    def request_stop(self) -> None:
        """Brake to rest, then answer with Stop = 1 (where the context has a Stop element)."""
        if not self.stop_requested:
            log.info("stop requested: braking to rest")
        self.stop_requested = True

    @property
    def finished(self) -> bool:
        """A stop was requested and the robot is commanded at rest (or never started)."""
        return self.stop_requested and (self.safety is None or self.stop_sent)

    # -- hot path --------------------------------------------------------------------------------
    def handle(self, data: bytes, address: tuple[str, int], t_s: float) -> bytes | None:
        """The answer to one datagram (None: do not answer). Never raises on bad input."""
        stats = self.stats
        stats.datagrams += 1
        peer = self.peer
        if (peer is not None and address != peer) or (
                peer is None and self.config.robot_address is not None
                and address[0] != self.config.robot_address):
            stats.foreign += 1
            self._log("foreign", "ignoring a datagram from %s:%d (not the robot)", *address)
            return None
        try:
            msg = parse_rob(data, cartesian=False)
        except DatagramError as exc:
            stats.rejected[exc.reason] += 1
            self._log(exc.reason, "%s", exc)
            return None
        if peer is None:
            self.peer = address
            log.info("locked onto the robot at %s:%d", *address)
        if isinstance(msg, IpocOnlyDatagram):
            stats.ipoc_only += 1
            return None
        return self._cycle(msg, t_s)

    def _cycle(self, msg: RobDatagram, t_s: float) -> bytes:
        # plain floats on the reply path: on six joints several times faster than numpy
        stats = self.stats
        if self._t_last is not None and t_s - self._t_last > self.config.restart_after_s:
            self._restart(t_s - self._t_last)
        event = self.link.update(msg.ipoc, msg.delay, t_s)
        if self._t_last is not None:
            stats.interval(int((t_s - self._t_last) * 1e9))
        self._t_last = t_s
        q = [math.radians(v) for v in msg.aipos_deg]
        safety = self.safety
        if safety is None:
            safety = self._start(msg)
            if safety is None:
                return self.formatter.zero(msg.ipoc)
        else:
            unapplied = event.delay_rise - event.lost
            if unapplied > 0:
                stats.rollbacks += safety.rollback(unapplied)
                self._total_deg = self._rounded_total(safety.q_command_list)
                self._log("rollback", "robot Delay rose by %d: it kept its previous command",
                          event.delay_rise)
            elif event.lost:
                safety.robot_held()
        self._check_link(msg)
        hold = self.fault is not None or self.stop_requested
        if len(q) != len(self._lo_l) or not all(
                lo <= v <= hi for v, lo, hi in zip(q, self._lo_l, self._hi_l, strict=True)):
            stats.measured_out_of_range += 1
            self._log("measured", "measured position out of range: %s deg", msg.aipos_deg)
            hold = True
        self._pending = None if hold else (q, t_s)
        if hold:
            self._plan = None
        if not self.config.pipeline:
            self.think()
        plan = self._plan
        if hold or plan is None:
            if not hold:
                stats.watchdog_hold_cycles += 1
            res = safety.hold()
        else:
            res = safety.apply_step(plan)
        if res.clamped:
            for flag in Clamp:
                if flag and flag in res.clamped:
                    stats.clamps[str(flag.name).lower()] += 1
        command = safety.q_command_list
        total = self._rounded_total(command)
        if self.config.mode is Mode.ABSOLUTE:
            ak = total
        else:
            ak = [a - b for a, b in zip(total, self._total_deg, strict=True)]
        self._total_deg = total
        if self.stop_requested and safety.at_rest:
            if not self.stop_sent and self.formatter.stop_tag:
                log.info("at rest: sending Stop")
            elif not self.stop_sent:
                log.warning("at rest; no Stop element in the RSI context: the robot will stop "
                            "with RSITimeout, standing still")
            self.stop_sent = True
        self.last = CycleRecord(t_s, msg.ipoc, tuple(q), tuple(command), res.clamped,
                                self.watchdog.state, self._angle)
        return self.formatter.format(ak, msg.ipoc, self.stop_sent)

    def think(self) -> None:
        """Run the controller on the last measured position and the target: the step the next
        answer will carry (called by the server after it has sent the answer)."""
        pending = self._pending
        if pending is None:
            return
        self._pending = None
        q_list, t_s = pending
        q = np.array(q_list)
        reading = self.watchdog.update(t_s, self.source.age_s(t_s))
        target = self.source.position_at(t_s)
        if target is None or reading.scale <= 0.0:
            self._plan = None
            return
        try:
            step = self.controller.step_unchecked(q, target.p_m, target.p_dot_m_s)
        except (StereotrackError, ArithmeticError, np.linalg.LinAlgError) as exc:
            self._log("controller", "controller failed, holding: %s", exc)
            self._plan = None
            return
        self._angle = step.angle_error_rad
        plan = (np.asarray(step.q_dot_rad_s, dtype=float) * (reading.scale * self.period_s))
        self._plan = plan.tolist() if plan.shape == (len(q_list),) else None

    # -- helpers ---------------------------------------------------------------------------------
    def _restart(self, silence_s: float) -> None:
        """After a long silence the robot has left RSI (timeout, fault, new program): its
        correction starts again from zero at a new start position."""
        log.warning("robot silent for %.2f s: treating what follows as a new RSI session",
                    silence_s)
        self.stats.restarts += 1
        self.safety = None
        self.link = LinkMonitor(self.period_s)
        self._plan = None
        self._pending = None
        self._t_last = None
        if self.fault is not None and "faster" not in self.fault:
            self.fault = None

    def _rounded_total(self, q_command_rad: list[float]) -> list[float]:
        d = self._decimals
        return [round(math.degrees(q) - s, d)
                for q, s in zip(q_command_rad, self._start_deg_l, strict=True)]

    def _start(self, msg: RobDatagram) -> SafetyLayer | None:
        start_deg = msg.aspos_deg if msg.aspos_deg is not None else msg.aipos_deg
        try:
            q_start = self.robot.check_joints(np.radians(start_deg), "start position")
        except StereotrackError as exc:
            self.stats.measured_out_of_range += 1
            self._log("start", "cannot start: %s", exc)
            return None
        self._start_deg = np.array(start_deg, dtype=float)
        self._start_deg_l = [float(v) for v in start_deg]
        self.safety = SafetyLayer(self.limits, q_start)
        self._total_deg = [0.0] * self.robot.n_joints
        log.info("start position %s deg", np.round(self._start_deg, 3).tolist())
        return self.safety

    def _check_link(self, msg: RobDatagram) -> None:
        if self.fault is not None:
            return
        median = self.link.median_interval_s
        if median is not None and median < _PERIOD_TOO_SHORT * self.period_s:
            self.fault = (f"the robot cycles every {median * 1e3:.1f} ms, faster than the "
                          f"configured {self.period_s * 1e3:.1f} ms: holding still")
        elif msg.aspos_deg is not None and self._start_deg is not None and any(
                abs(a - b) > _SETPOINT_MOVED_DEG
                for a, b in zip(msg.aspos_deg, self._start_deg_l, strict=False)):
            self.fault = ("the robot's programmed position (ASPos) moved; the server needs a "
                          "standing RSI program: holding still")
        if self.fault is not None:
            log.error("%s", self.fault)

    def _log(self, kind: str, fmt: str, *args: object) -> None:
        n = self._log_counts.get(kind, 0) + 1
        self._log_counts[kind] = n
        if n <= 5 or n % 1000 == 0:
            log.warning(fmt + (f" ({n} so far)" if n > 5 else ""), *args)
