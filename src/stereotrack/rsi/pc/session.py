"""One follower robot's RSI session: a datagram in, the answer out (no sockets; the hot path).

Per valid robot datagram (IPOC k, measured axes q_k):

1. Sender: the session locks onto the first sender that passes ``robot_address`` with a valid
   datagram and ignores (counts) every other one.
2. The first datagram fixes the start position q_s (ASPos, else AIPos; validated once with the
   robot's range) and tells the robot's Precision (the decimals of its values). The safety layer
   starts there, at rest. After that ASPos is a diagnostic
   (:mod:`stereotrack.rsi.pc.aspos_reading`): the programmed position or the setpoint, both
   accepted, told apart from the first cycles of motion; only an ASPos that fits neither (the
   program itself moving under RSI) holds still.
3. The link monitor reads IPOC and ``Delay``: answers the robot did not use (Delay rose by more
   than the robot packets that never reached us) are taken back (the robot kept its previous
   command), and after any lost cycle the robot is known to have stood still for it. A robot
   whose RSI began anew (:mod:`stereotrack.rsi.pc.restart`: a silence over
   ``restart_after_s`` it did not carry on through, IPOC going back, lost cycles its Delay did
   not count, or its
   measured axes farther from the command than its tracking lag, the guard: a ``jump``) starts
   a new session at this datagram, as in 2: held at the start position it reports (logged once
   per restart).
4. Target and watchdog give p and a speed scale c in [0, 1]; the controller (eq 8) gives q_dot at
   q_hat, the command where the quantised measurement allows it, else the measurement
   (:mod:`stereotrack.rsi.pc.joint_estimate`: no chatter on a 0.1 deg AIPos); the desired command
   is q_cmd + c q_dot T, clamped by the safety layer. T is the robot's cycle as measured
   (:mod:`stereotrack.rsi.pc.robot_period`: T = min(T_config, T_robot), from its IPOC clock or,
   where IPOC counts datagrams, its arrival times): a robot cycling faster than configured gets
   steps bounded by the speed limit times its own cycle and is followed (logged once). It holds
   still instead when the target is stale, a measured position is out of range, the robot's
   cycle cannot be measured (the first datagrams of a session and after an IPOC jump, or a
   cycle under 1 ms), its program moves, or a stop is requested.
5. The answer echoes IPOC k with the configured SENTYPE:
       #ABSOLUTE:  AK = round(q_cmd - q_s)                 (deg; the robot holds it: HOLDON=1)
       #RELATIVE:  AK = R(q_cmd - q_s) - R(previous)       (an increment: HOLDON=0)
   R rounds the total to ``apply_decimals``, so every increment is a multiple of the coarsest
   rounding a robot may apply to it and the robot's sum of increments is R(total) exactly,
   whatever it rounds: no drift. After a stop request the robot brakes to rest within the
   acceleration bound and then the Stop element (where configured) is 1.

The answer path (:meth:`FollowerSession.answer`, then :meth:`FollowerSession.finish` after
``sendto``). The answer to datagram k is prepared after the answer to k-1 went out (the
controller's step for it is computed then anyway: one cycle of control delay, the pipeline), as
the safety layer's proposal from the command state and its bytes around the IPOC. What must be
known before that answer may go: that it answers the robot (the locked sender) and this cycle
(its IPOC), and that the robot is in the state the proposal was clamped from. That state changes
only through the robot's own events, all visible in two fields: a lost datagram (IPOC not one
step on: the robot held for it) and an unused answer (Delay rose: the robot kept its previous
command), after which a proposal made for the other state could double a step; and a new RSI
session (a long silence, IPOC or Delay begun anew: never one IPOC step on with Delay unchanged;
measured axes off the command prepare no answer). So the answer path finds IPOC and Delay by
a byte search, checks sender, IPOC step, Delay unchanged and silence, and sends the prepared
bytes. Anything else goes to the full path (:meth:`FollowerSession.handle`: parse, link
events, rollback, checks, safety layer, format, then answer), which is the specification and
answers the same bytes.
A driven leader's fresh datagram (another thread) makes the next answer again (:meth:`replan`:
the controller on the last measured position with the newest target), so that it carries target
data half a cycle younger; the session's lock keeps that and the answer path apart, and a
replan never replaces a hold. What may follow the answer, in :meth:`finish`: the full parse (a
datagram that then turns out malformed was answered with a command the safety layer had already
bounded, and the next answer holds), the link and ASPos bookkeeping, the range check of the
measured axes and the period measurement (their hold and bounds take effect one cycle later:
the answer they follow was bounded without them), the statistics, the controller and the next
proposal. A stop request drops the prepared answer at once. A robot whose datagrams the byte
search reads otherwise than the parser (a Delay written ``D='0'``, say) is answered on the full
path for the rest of the session.

Malformed datagrams never raise: they are rejected, counted by reason and logged (rate-limited).
"""

from __future__ import annotations

import logging
import math
import threading
from collections.abc import Callable

import numpy as np

from stereotrack.controller import PointingController
from stereotrack.errors import StereotrackError
from stereotrack.rsi.errors import DatagramError
from stereotrack.rsi.pc.aspos_reading import AsposMonitor
from stereotrack.rsi.pc.joint_estimate import band_rad, joint_estimate
from stereotrack.rsi.pc.link_monitor import LinkMonitor
from stereotrack.rsi.pc.restart import (
    LagBound,
    began_anew,
    carried_on,
    farthest_beyond,
    margin_rad,
)
from stereotrack.rsi.pc.safety import Clamp, Proposal, SafetyLayer, SafetyLimits
from stereotrack.rsi.pc.session_types import CycleRecord, Planner, Prepared, SessionConfig
from stereotrack.rsi.pc.stats import SessionStats
from stereotrack.rsi.pc.targets import TargetSource, TargetState
from stereotrack.rsi.pc.watchdog import TargetWatchdog
from stereotrack.rsi.protocol.codec import (
    IpocOnlyDatagram,
    Mode,
    RobDatagram,
    SenFormatter,
    parse_rob,
    scan_ipoc_delay,
    value_decimals,
)

__all__ = ["CycleRecord", "FollowerSession", "Planner", "SessionConfig"]


log = logging.getLogger(__name__)

_FASTER_NOTED = 0.95
"""A measured cycle below this fraction of the configured one is logged (once)."""
_RAISE_BOUND = 1.01
"""The bounds follow a shorter measured cycle at once, a longer one once it is 1 % longer
(or the configured one): no rescaling every cycle for a jittering median."""
_PRECISION_SAMPLES = 25
"""The robot's decimals are read from this many datagrams of each session (the most seen)."""


class FollowerSession:
    """The per-datagram handler (module docstring).

    Args:
        controller: the follower's pointing controller (its period is the RSI cycle); or a
            :class:`Planner` (then ``source`` is only watched for freshness).
        limits: the safety layer's bounds.
        source: the target source.
        formatter: the answer format of the robot's RSI context.
        config: mode and sender filter.
        watchdog: the target watchdog (default: 0.1 s stale, 0.5 s ramp).
        stats: statistics to fill (default: new).
    """

    def __init__(self, controller: PointingController | Planner, limits: SafetyLimits,
                 source: TargetSource, formatter: SenFormatter,
                 config: SessionConfig | None = None, *,
                 watchdog: TargetWatchdog | None = None,
                 stats: SessionStats | None = None) -> None:
        self.controller = controller
        self.planner: Planner | None = controller if hasattr(controller, "plan") else None
        self.robot = controller.robot
        self.limits = limits
        self.source = source
        self.formatter = formatter
        self.config = config or SessionConfig()
        self.period_s = controller.period_s
        """The configured period."""
        self.period_bound_s = self.period_s
        """The cycle the steps are bounded for: min(configured, the robot's measured one)."""
        self._faster_noted = False
        self.watchdog = watchdog or TargetWatchdog()
        self.stats = stats or SessionStats(self.period_s)
        self.link = LinkMonitor(self.period_s)
        self.peer: tuple[str, int] | None = None
        self.safety: SafetyLayer | None = None
        self.fault: str | None = None
        self.last: CycleRecord | None = None
        self.stop_requested = False
        self.stop_sent = False
        self.aspos: AsposMonitor | None = None
        self.robot_decimals: int | None = None
        """The robot's Precision, read from its values (None: not yet)."""
        self._decimals = formatter.decimals
        a = self.config.apply_decimals
        self._apply_decimals = self._decimals if a is None else min(a, self._decimals)
        self._relative = self.config.mode is Mode.RELATIVE
        self._start_deg_l: list[float] = []
        self._total_deg = [0.0] * self.robot.n_joints
        self._applied_deg = [0.0] * self.robot.n_joints
        self._t_last: float | None = None
        self._lo_l = (self.robot.lower_rad - 1e-9).tolist()
        self._hi_l = (self.robot.upper_rad + 1e-9).tolist()
        self._log_counts: dict[str, int] = {}
        self._pending: tuple[list[float], float] | None = None
        self._plan: list[float] | None = None
        self._angle = math.nan
        self._band = band_rad(self._decimals, self.config.apply_decimals)
        self._aspos_tol_deg = 0.0
        self._precision_samples = 0
        self._prepared: Prepared | None = None
        self._answered: tuple[bytes, float, Prepared] | None = None
        self._fast_ok = True
        self._last_delay: bytes | None = None
        self._q_measured: list[float] = []
        self._clamped = Clamp.NONE
        self._jumped = False
        self._off_command = False
        self._tol: tuple[SafetyLimits, float, list[float]] | None = None
        self._lag = LagBound(self.robot.n_joints)
        self._observed_ok = False
        self._lock = threading.RLock()
        self.after_finish: Callable[[float], None] | None = None
        """Called with the datagram's time after each :meth:`finish` (a driven leader's session
        tells its follower's :meth:`replan`)."""
        self.recorder: Callable[[FollowerSession], None] | None = None
        """Called with the session after each :meth:`finish`, outside the lock (a recording:
        :mod:`stereotrack.recording.taps`; it must not block)."""
        self.publisher: Callable[[FollowerSession], None] | None = None
        """The same, for live publishing (the ROS 2 bridge's tap: :mod:`stereotrack.ros2.
        bridge`), beside a recording's."""
        self.target_used: TargetState | None = None
        """The target of the controller's latest step (None: none yet, or a planner)."""

    # -- control ---------------------------------------------------------------------------------
    def request_stop(self) -> None:
        """Brake to rest, then answer with Stop = 1 (where the context has a Stop element)."""
        if not self.stop_requested:
            log.info("stop requested: braking to rest")
        self.stop_requested = True
        self._prepared = None

    @property
    def finished(self) -> bool:
        """A stop was requested and the robot is commanded at rest (or never started)."""
        return self.stop_requested and (self.safety is None or self.stop_sent)

    # -- the answer path -------------------------------------------------------------------------
    def answer(self, data: bytes, address: tuple[str, int], t_s: float) -> bytes | None:
        """The answer to one datagram, prepared where it can be (module docstring), else from
        :meth:`handle`. Call :meth:`finish` once the answer is sent (or refused)."""
        with self._lock:
            return self._answer(data, address, t_s)

    def _answer(self, data: bytes, address: tuple[str, int], t_s: float) -> bytes | None:
        if self._answered is not None:
            self.finish()
        prep = self._prepared
        if prep is None or address != self.peer:
            return self.handle(data, address, t_s)
        found = scan_ipoc_delay(data)
        if (found is None or found[1] != prep.delay or t_s > prep.t_latest_s
                or int(found[0]) != prep.ipoc):
            return self.handle(data, address, t_s)
        self._prepared = None
        self._answered = (data, t_s, prep)
        return prep.head + found[0] + prep.tail

    def finish(self) -> None:
        """After the answer: the bookkeeping of a prepared answer, the controller (the step the
        next answer carries) and the next answer's preparation."""
        with self._lock:
            answered = self._answered
            if answered is not None:
                self._answered = None
                self._after_prepared(*answered)
            self.think()
            self._prepare()
            last = self.last
        if self.recorder is not None:
            self.recorder(self)
        if self.publisher is not None:
            self.publisher(self)
        if self.after_finish is not None and last is not None:
            self.after_finish(last.t_s)

    def replan(self, t_s: float) -> None:
        """Fresh target data arrived (a driven leader's datagram, from another thread): run the
        controller again on the last measured position and prepare the next answer anew, so
        that the answer carries the newest target. Nothing when there is no prepared answer
        (the next datagram goes the full path anyway) or the last datagram said hold."""
        with self._lock:
            if (self._prepared is None or not self._observed_ok or self.stop_requested
                    or self._answered is not None):
                return
            self._pending = (self._q_measured, t_s)
            self.think()
            self._prepare()

    def handle(self, data: bytes, address: tuple[str, int], t_s: float) -> bytes | None:
        """The answer to one datagram by the full path (None: do not answer). Never raises on
        bad input."""
        with self._lock:
            return self._handle(data, address, t_s)

    def _handle(self, data: bytes, address: tuple[str, int], t_s: float) -> bytes | None:
        if self._answered is not None:
            self.finish()
        self._prepared = None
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
        stats.full_answers += 1
        return self._cycle(msg, data, t_s)

    def _cycle(self, msg: RobDatagram, data: bytes, t_s: float) -> bytes:
        # plain floats on the reply path: on six joints several times faster than numpy
        stats = self.stats
        why = began_anew(self.link, msg.ipoc, msg.delay)
        if (why is None and self._t_last is not None
                and t_s - self._t_last > self.config.restart_after_s):
            silence = t_s - self._t_last
            on = carried_on(self.link, msg.ipoc, msg.delay)
            if on is None:
                why = f"silent for {silence:.2f} s"
            else:
                log.warning("the robot was silent for %.2f s and carried on (%s): following on "
                            "from its last command", silence, on)
                self.stats.carried_on += 1
        why = why or self._off_by(msg)
        if why is not None:
            self._restart(why)
        event = self.link.update(msg.ipoc, msg.delay, t_s)
        if self._t_last is not None:
            stats.interval(int((t_s - self._t_last) * 1e9))
        self._t_last = t_s
        safety = self.safety
        if safety is None:
            safety = self._start(msg, data)
            if safety is None:
                return self.formatter.zero(msg.ipoc)
        else:
            unapplied = event.delay_rise - event.lost
            if unapplied > 0:
                stats.rollbacks += safety.rollback(unapplied)
                self._total_deg = self._rounded_total(safety.q_command_list)
                self._applied_deg = self._applied_total(self._total_deg)
                if self.aspos is not None:
                    self.aspos.sent(self._applied_deg)
                self._log("rollback", "robot Delay rose by %d: it kept its previous command",
                          event.delay_rise)
            elif event.lost:
                safety.robot_held()
        hold = not self._observe(msg, data, t_s) or self.stop_requested
        if not self.config.pipeline and not hold:
            self.think()
        plan = self._plan
        if hold or plan is None:
            watchdog_hold = not hold
            proposal = safety.propose_hold()
        else:
            watchdog_hold = False
            proposal = safety.propose_step(plan)
        total = self._rounded_total(proposal.q_command_rad)
        applied = self._applied_total(total)
        ak = self._ak(total, applied)
        self._take(proposal, total, applied, watchdog_hold, msg.ipoc, t_s)
        self._record(msg.ipoc, t_s)
        if self.stop_requested and safety.at_rest:
            if not self.stop_sent and self.formatter.stop_tag:
                log.info("at rest: sending Stop")
            elif not self.stop_sent:
                log.warning("at rest; no Stop element in the RSI context: the robot will stop "
                            "with RSITimeout, standing still")
            self.stop_sent = True
        return self.formatter.format(ak, msg.ipoc, self.stop_sent)

    def think(self) -> None:
        """Run the controller on the joint estimate and the target: the step the next answer
        will carry (called after the answer has been sent)."""
        pending = self._pending
        if pending is None or self.safety is None:
            return
        self._pending = None
        q_measured, t_s = pending
        q = np.array(joint_estimate(self.safety.q_command_list, q_measured, self._band))
        if self.planner is not None:
            self._plan = self.planner.plan(q, t_s)
            return
        reading = self.watchdog.update(t_s, self.source.age_s(t_s))
        target = self.source.position_at(t_s)
        self.target_used = target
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
        plan = (np.asarray(step.q_dot_rad_s, dtype=float)
                * (reading.scale * self.period_bound_s))
        self._plan = plan.tolist() if plan.shape == (len(q_measured),) else None

    # -- helpers ---------------------------------------------------------------------------------
    def _after_prepared(self, data: bytes, t_s: float, prep: Prepared) -> None:
        """The bookkeeping of a prepared answer that went out: what :meth:`_cycle` does before
        its answer, for a datagram the answer path found in the expected state."""
        stats = self.stats
        stats.datagrams += 1
        stats.fast_answers += 1
        safety = self.safety
        if safety is None:  # cannot happen: only a started session prepares
            return
        try:
            msg = parse_rob(data, cartesian=False)
        except DatagramError as exc:
            msg = None
            stats.rejected[exc.reason] += 1
            self._log(exc.reason, "%s (answered before the parse: holding)", exc)
        if isinstance(msg, IpocOnlyDatagram):
            msg = None
            stats.rejected["ipoc_only_late"] += 1
        if msg is not None:
            self.link.update(msg.ipoc, msg.delay, t_s)
        if self._t_last is not None:
            stats.interval(int((t_s - self._t_last) * 1e9))
        self._t_last = t_s
        self._take(prep.proposal, prep.total_deg, prep.applied_deg, prep.watchdog_hold,
                   prep.ipoc, t_s)
        if msg is None or not self._observe(msg, data, t_s):
            self._pending = None
            self._plan = None
        self._record(prep.ipoc, t_s)

    def _take(self, proposal: Proposal, total: list[float], applied: list[float],
              watchdog_hold: bool, ipoc: int, t_s: float) -> None:
        """The answer's command becomes the state (safety layer, totals, statistics)."""
        stats = self.stats
        safety = self.safety
        if safety is None:  # both callers hold a started session
            return
        self._clamped = safety.accept(proposal).clamped
        self._lag.took(proposal.step_rad, self.period_bound_s)
        if self._jumped:
            self._jumped = False
            self._clamped |= Clamp.JUMP
        if watchdog_hold:
            stats.watchdog_hold_cycles += 1
        if self._clamped:
            for flag in Clamp:
                if flag and flag in self._clamped:
                    stats.clamps[str(flag.name).lower()] += 1
        self._total_deg = total
        self._applied_deg = applied
        if self.aspos is not None:
            self.aspos.sent(applied if self._relative else total)

    def _record(self, ipoc: int, t_s: float) -> None:
        safety = self.safety
        if safety is not None:
            self.last = CycleRecord(t_s, ipoc, tuple(self._q_measured),
                                    tuple(safety.q_command_list), self._clamped,
                                    self.watchdog.state, self._angle)

    def _observe(self, msg: RobDatagram, data: bytes, t_s: float) -> bool:
        """The checks of one datagram's contents (precision, ASPos, period, measured range);
        sets what the controller works from next. False: hold still."""
        stats = self.stats
        if self._precision_samples < _PRECISION_SAMPLES:
            self._read_precision(data)
        self._check_scan(msg, data)
        self._check_link(msg)
        q = [math.radians(v) for v in msg.aipos_deg]
        self._q_measured = q
        safety = self.safety
        self._off_command = safety is not None and self.fault is None and farthest_beyond(
            q, safety.q_command_list, self._tolerance(safety), self._lag.lag_rad) is not None
        ok = self.fault is None and not self.stop_requested and self._bound_period()
        if len(q) != len(self._lo_l) or not all(
                lo <= v <= hi for v, lo, hi in zip(q, self._lo_l, self._hi_l, strict=True)):
            stats.measured_out_of_range += 1
            self._log("measured", "measured position out of range: %s deg", msg.aipos_deg)
            ok = False
        self._pending = (q, t_s) if ok else None
        self._observed_ok = ok
        if not ok:
            self._plan = None
        return ok

    def _bound_period(self) -> bool:
        """The safety layer's bounds for the robot's measured cycle; False: it cannot be
        measured (hold still)."""
        period = self.link.period
        bound = period.bound_s
        if bound is None or self.safety is None:
            if period.too_short and period.robot_s is not None:
                self._log("period", "the robot's cycle measures %.3f ms, shorter than any RSI "
                          "cycle: holding still", period.robot_s * 1e3)
            return False
        current = self.period_bound_s
        if bound < current or bound > _RAISE_BOUND * current or (
                bound == self.period_s and current != bound):
            try:
                self.safety.set_period(bound)
            except StereotrackError as exc:  # steps under the wire resolution
                self._log("period", "no bounds for the robot's cycle of %.3f ms (%s): holding "
                          "still", bound * 1e3, exc)
                return False
            self.period_bound_s = bound
            if not self._faster_noted and bound < _FASTER_NOTED * self.period_s:
                self._faster_noted = True
                how = ("its IPOC clock" if period.reading == "timestamp"
                       else "arrival times: its IPOC counts datagrams")
                log.warning("the robot cycles every %.2f ms (%s), faster than the configured "
                            "%.1f ms: each step is bounded by the speed limit x %.2f ms",
                            bound * 1e3, how, self.period_s * 1e3, bound * 1e3)
        return True

    def _ak(self, total: list[float], applied: list[float]) -> list[float]:
        if not self._relative:
            return total
        d = self._decimals
        return [round(a - b, d) for a, b in zip(applied, self._applied_deg, strict=True)]

    def _prepare(self) -> None:
        """The next answer, from the command state and the controller's step (module
        docstring); none where the next datagram needs the full path anyway."""
        self._prepared = None
        safety = self.safety
        step = self.link.ipoc_step
        if (safety is None or step is None or self.stop_requested or not self._fast_ok
                or self._off_command or not self.config.pipeline or self._t_last is None
                or self.link.packets < 2):
            return
        plan = self._plan
        hold = plan is None
        proposal = safety.propose_hold() if hold else safety.propose_step(plan)
        total = self._rounded_total(proposal.q_command_rad)
        applied = self._applied_total(total)
        head, tail = self.formatter.parts(self._ak(total, applied), False)
        last_ipoc = self.last.ipoc if self.last is not None else None
        if last_ipoc is None:
            return
        self._prepared = Prepared(
            proposal, total, applied, head, tail, last_ipoc + step, self._last_delay,
            self._t_last + self.config.restart_after_s, hold and self.fault is None)

    def _off_by(self, msg: RobDatagram) -> str | None:
        """The guard (:mod:`stereotrack.rsi.pc.restart`): why the measured axes say the robot
        is not where the command state has it (None: within the tolerance); a ``jump``. Not
        after a fault: the session holds still then, whatever the robot's program does."""
        safety = self.safety
        if safety is None or self.fault is not None:
            return None
        q = [math.radians(v) for v in msg.aipos_deg]
        command = safety.q_command_list
        i = farthest_beyond(q, command, self._tolerance(safety), self._lag.lag_rad)
        if i is None:
            return None
        self._jumped = True
        tol = self._tolerance(safety)[i] + self._lag.lag_rad[i]
        return (f"IPOC {msg.ipoc}: A{i + 1} measured {msg.aipos_deg[i]:.3f} deg, commanded "
                f"{math.degrees(command[i]):.3f} deg, beyond its tracking lag of "
                f"{math.degrees(tol):.3f} deg")

    def _tolerance(self, safety: SafetyLayer) -> list[float]:
        """The guard's margin per joint for the safety layer's current bounds (cached; the
        lag bound comes on top)."""
        tol = self._tol
        if tol is None or tol[0] is not safety.limits or tol[1] != self._band:
            tol = self._tol = (safety.limits, self._band,
                               margin_rad(safety.limits, self._band))
        return tol[2]

    def _restart(self, why: str) -> None:
        """The robot's RSI began anew (:mod:`stereotrack.rsi.pc.restart`: a long silence, its
        IPOC or Delay, its measured axes): its correction starts again from zero at its start
        position, and so does the session, from this datagram (held, as a first one)."""
        log.warning("the robot's RSI began anew (%s): holding at its measured position", why)
        self.stats.restarts += 1
        self.safety = None
        self.aspos = None
        self.link = LinkMonitor(self.period_s)
        self._plan = None
        self._pending = None
        self._prepared = None
        self._t_last = None
        self._precision_samples = 0
        self._off_command = False
        self._lag = LagBound(self.robot.n_joints)
        self.fault = None

    def _rounded_total(self, q_command_rad: list[float]) -> list[float]:
        d = self._decimals
        return [round(math.degrees(q) - s, d)
                for q, s in zip(q_command_rad, self._start_deg_l, strict=True)]

    def _applied_total(self, total: list[float]) -> list[float]:
        """R(total): rounded to the apply decimals (#RELATIVE; the total itself otherwise)."""
        if not self._relative:
            return total
        a = self._apply_decimals
        return [round(v, a) for v in total]

    def _read_precision(self, data: bytes) -> None:
        self._precision_samples += 1
        seen = value_decimals(data)
        if seen is None:
            return
        if self.robot_decimals is None or seen > self.robot_decimals:
            if self.robot_decimals is not None or seen < self._decimals:
                log.info("the robot sends %d decimals (its context's Precision)", seen)
            self.robot_decimals = seen
            self._band = band_rad(min(seen, self._decimals), self.config.apply_decimals)
            self._aspos_tol_deg = 10.0 ** -seen + (
                0.0 if self.config.apply_decimals is None
                else 0.5 * 10.0 ** -self.config.apply_decimals) + 1e-9
        self.stats.robot_decimals = self.robot_decimals

    def _start(self, msg: RobDatagram, data: bytes) -> SafetyLayer | None:
        start_deg = msg.aspos_deg if msg.aspos_deg is not None else msg.aipos_deg
        try:
            q_start = self.robot.check_joints(np.radians(start_deg), "start position")
        except StereotrackError as exc:
            self.stats.measured_out_of_range += 1
            self._log("start", "cannot start: %s", exc)
            return None
        self._start_deg_l = [float(v) for v in start_deg]
        self.safety = SafetyLayer(self.limits, q_start)
        self.period_bound_s = self.period_s
        self._total_deg = [0.0] * self.robot.n_joints
        self._applied_deg = [0.0] * self.robot.n_joints
        self.aspos = AsposMonitor(self._start_deg_l) if msg.aspos_deg is not None else None
        self.stats.aspos_reading = "undecided" if self.aspos is not None else "not sent"
        log.info("start position %s deg", [round(v, 3) for v in self._start_deg_l])
        return self.safety

    def _check_scan(self, msg: RobDatagram, data: bytes) -> None:
        """The answer path's byte search must read IPOC and Delay as the parser does."""
        found = scan_ipoc_delay(data)
        scanned = None if found is None else found[1]
        if found is None or int(found[0]) != msg.ipoc or (
                (scanned is None) != (msg.delay is None)) or (
                scanned is not None and (not scanned.isdigit() or int(scanned) != msg.delay)):
            if self._fast_ok:
                log.warning("the robot's datagrams are not read alike by the byte search and the "
                            "parser (IPOC %s, Delay %s): answering on the full path", msg.ipoc,
                            msg.delay)
            self._fast_ok = False
        self._last_delay = scanned

    def _check_link(self, msg: RobDatagram) -> None:
        if self.fault is not None:
            return
        if msg.aspos_deg is not None and self.aspos is not None:
            self.fault = self.aspos.update(msg.aspos_deg, self._aspos_tol_deg)
            self.stats.aspos_reading = self.aspos.reading.value
            self.stats.aspos_misfits = self.aspos.misfits
        if self.fault is not None:
            log.error("%s", self.fault)

    def _log(self, kind: str, fmt: str, *args: object) -> None:
        n = self._log_counts.get(kind, 0) + 1
        self._log_counts[kind] = n
        if n <= 5 or n % 1000 == 0:
            log.warning(fmt + (f" ({n} so far)" if n > 5 else ""), *args)
