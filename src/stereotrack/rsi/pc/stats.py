"""Timing and fault statistics of an RSI session, readable as numbers and as JSON.

* reply latency: the robot's datagram received (kernel timestamp where the OS gives one) to the
  answer handed to the OS (``sendto`` called); ``handler`` is the part from ``recvfrom``
  returning; ``sendto`` is how long the call took (on loopback it includes the kernel delivering
  the datagram to the receiving process and waking it, which a network card does
  asynchronously); the robot's own view is its round trip (emulator report);
* cycle jitter: arrival interval minus the period;
* late replies: answers that took longer than ``late_reply_s`` (KUKA's ROS 2 driver warns at
  2 ms); the robot's own count is its ``Delay`` (delay_max);
* lost robot packets (IPOC gaps), IPOC jumps, rejected datagrams by reason, foreign senders.

Samples go into preallocated rings (:mod:`stereotrack.rsi.timing.samples`: no allocation on
the hot path); percentiles cover the last ``capacity`` samples. Times in the summary are
microseconds (``_us``).
"""

from __future__ import annotations

from collections import Counter
from dataclasses import asdict, dataclass, field
from typing import Any

from stereotrack.rsi.timing.samples import Percentiles, SampleRing

__all__ = ["SessionStats", "StatsSummary"]


@dataclass(frozen=True)
class StatsSummary:
    """The figures of one session (times in microseconds)."""

    period_ms: float
    datagrams: int
    answered: int
    reply_latency: Percentiles
    handler_latency: Percentiles
    sendto_duration: Percentiles
    cycle_jitter_abs: Percentiles
    """|arrival interval - period|."""
    late_replies: int
    late_reply_threshold_us: float
    lost_robot_packets: int
    ipoc_jumps: int
    gaps: int
    robot_delay_max: int
    rejected: dict[str, int]
    foreign_datagrams: int
    ipoc_only_skipped: int
    measured_out_of_range: int
    clamps: dict[str, int]
    watchdog_hold_cycles: int
    rollbacks: int
    restarts: int = 0
    """New RSI sessions of the robot (:mod:`stereotrack.rsi.pc.restart`: a long silence, its IPOC
    or Delay begun anew, its measured axes far from the command)."""
    carried_on: int = 0
    """Long silences the robot's RSI session carried on through (its IPOC and Delay say so:
    :func:`stereotrack.rsi.pc.restart.carried_on`): followed on, no new session."""
    prepared_answers: int = 0
    """Answers sent as prepared before the datagram (the answer path); the rest went the full
    path (:mod:`stereotrack.rsi.pc.session`)."""
    full_answers: int = 0
    robot_decimals: int | None = None
    """The robot's Precision, read from its values."""
    aspos_reading: str = "not sent"
    """What ASPos is: undecided, static (programmed position), setpoint, or not sent."""
    aspos_misfits: int = 0
    """Datagrams whose ASPos fitted neither reading."""
    robot_period_ms: float | None = None
    """The robot's cycle as measured (:mod:`stereotrack.rsi.pc.robot_period`; None: not
    measured); steps are bounded for min(period_ms, robot_period_ms)."""
    ipoc_reading: str = "unmeasured"
    """What IPOC was read as: timestamp (ms clock), counter (datagrams), unmeasured."""
    leader: dict[str, Any] = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        d = asdict(self)
        for key in ("reply_latency", "handler_latency", "sendto_duration", "cycle_jitter_abs"):
            d[key] = getattr(self, key)._asdict()
        return d

    def to_json(self, indent: int | None = 2) -> str:
        from stereotrack.json_figures import dumps

        return dumps(self.to_dict(), indent=indent)

    def format_text(self) -> str:
        r, h, j = self.reply_latency, self.handler_latency, self.cycle_jitter_abs
        sendto = self.sendto_duration
        robot = ("" if self.robot_period_ms is None else
                 f" (the robot's {self.robot_period_ms:.2f} ms, IPOC a {self.ipoc_reading})")
        lines = [
            f"datagrams {self.datagrams}, answered {self.answered}, period {self.period_ms:g} ms"
            + robot,
            "reply latency [us]: " + (
                f"p50 {r.p50_us:.0f}  p90 {r.p90_us:.0f}  p99 {r.p99_us:.0f}  p99.9 "
                f"{r.p999_us:.0f}  max {r.max_us:.0f}" if r.count else "none (no answer sent)"),
            "handler [us]: " + (
                f"p50 {h.p50_us:.0f}  p99 {h.p99_us:.0f}  max {h.max_us:.0f};  sendto [us]: p50 "
                f"{sendto.p50_us:.0f}  p99 {sendto.p99_us:.0f}" if h.count else
                "none (no answer sent)"),
            "cycle jitter |interval - period| [us]: " + (
                f"p50 {j.p50_us:.0f}  p99 {j.p99_us:.0f}  max {j.max_us:.0f}" if j.count else
                "none (fewer than two datagrams)"),
            f"late replies (> {self.late_reply_threshold_us:.0f} us) {self.late_replies}, "
            f"robot Delay max {self.robot_delay_max}, lost robot packets "
            f"{self.lost_robot_packets}, IPOC jumps {self.ipoc_jumps}, gaps {self.gaps}",
            f"rejected {sum(self.rejected.values())} {dict(self.rejected) or ''}, foreign "
            f"{self.foreign_datagrams}, IPOC-only skipped {self.ipoc_only_skipped}, measured out "
            f"of range {self.measured_out_of_range}",
            f"safety clamps {dict(self.clamps) or 0}, watchdog hold cycles "
            f"{self.watchdog_hold_cycles}, rollbacks {self.rollbacks}, restarts {self.restarts}"
            + (f", carried on through {self.carried_on} silence(s)" if self.carried_on else ""),
            f"answers prepared {self.prepared_answers}, full path {self.full_answers}; robot "
            f"decimals {self.robot_decimals}, ASPos reading {self.aspos_reading} (misfits "
            f"{self.aspos_misfits})",
        ]
        if self.leader:
            lines.append("leader: " + ", ".join(f"{k} {v}" for k, v in self.leader.items()))
        return "\n".join(lines)


class SessionStats:
    """Mutable counters and rings filled by the server (hot path: plain attribute updates)."""

    def __init__(self, period_s: float, late_reply_s: float = 0.002,
                 capacity: int = 1 << 20) -> None:
        self.period_s = float(period_s)
        self.late_reply_ns = int(late_reply_s * 1e9)
        self.reply_ns = SampleRing(capacity)
        self.handler_ns = SampleRing(capacity)
        self.sendto_ns = SampleRing(capacity)
        self.jitter_ns = SampleRing(capacity)
        self.datagrams = 0
        self.answered = 0
        self.late_replies = 0
        self.rejected: Counter[str] = Counter()
        self.foreign = 0
        self.ipoc_only = 0
        self.measured_out_of_range = 0
        self.clamps: Counter[str] = Counter()
        self.watchdog_hold_cycles = 0
        self.rollbacks = 0
        self.restarts = 0
        self.carried_on = 0
        self.fast_answers = 0
        self.full_answers = 0
        self.robot_decimals: int | None = None
        self.aspos_reading = "not sent"
        self.aspos_misfits = 0
        self.reply_last_ns = 0
        """The newest reply latency (a recording's tap reads it: a plain int)."""
        self.handler_last_ns = 0
        self._period_ns = int(self.period_s * 1e9)

    def reply(self, reply_ns: int, handler_ns: int, sendto_ns: int = 0) -> None:
        self.answered += 1
        self.reply_last_ns = reply_ns
        self.handler_last_ns = handler_ns
        self.reply_ns.add(reply_ns)
        self.handler_ns.add(handler_ns)
        self.sendto_ns.add(sendto_ns)
        if reply_ns > self.late_reply_ns:
            self.late_replies += 1

    def interval(self, interval_ns: int) -> None:
        self.jitter_ns.add(interval_ns - self._period_ns)

    def summary(self, link: Any = None, leader: dict[str, Any] | None = None) -> StatsSummary:
        return StatsSummary(
            period_ms=self.period_s * 1e3,
            datagrams=self.datagrams,
            answered=self.answered,
            reply_latency=self.reply_ns.percentiles(),
            handler_latency=self.handler_ns.percentiles(),
            sendto_duration=self.sendto_ns.percentiles(),
            cycle_jitter_abs=self.jitter_ns.percentiles(absolute=True),
            late_replies=self.late_replies,
            late_reply_threshold_us=self.late_reply_ns / 1e3,
            lost_robot_packets=0 if link is None else link.lost,
            ipoc_jumps=0 if link is None else link.ipoc_jumps,
            gaps=0 if link is None else link.gaps,
            robot_delay_max=0 if link is None else link.delay_max,
            rejected=dict(self.rejected),
            foreign_datagrams=self.foreign,
            ipoc_only_skipped=self.ipoc_only,
            measured_out_of_range=self.measured_out_of_range,
            clamps=dict(self.clamps),
            watchdog_hold_cycles=self.watchdog_hold_cycles,
            rollbacks=self.rollbacks,
            restarts=self.restarts,
            carried_on=self.carried_on,
            prepared_answers=self.fast_answers,
            full_answers=self.full_answers,
            robot_decimals=self.robot_decimals,
            aspos_reading=self.aspos_reading,
            aspos_misfits=self.aspos_misfits,
            robot_period_ms=(None if link is None or link.period.robot_s is None
                             else link.period.robot_s * 1e3),
            ipoc_reading="unmeasured" if link is None else str(link.period.reading),
            leader=dict(leader or {}),
        )
