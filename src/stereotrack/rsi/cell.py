"""A whole cell on loopback: an emulated leader on a scripted path, an emulated follower, the
server between them (``stereotrack rsi demo`` and ``stereotrack rsi bench``).

The server runs in this process; each emulated robot runs in its own process (as the real
controllers are separate machines), sending from an ephemeral port to the server's two sockets
(both bound to 127.0.0.1 on ephemeral ports). The leader is answered with zero correction and
followed through its forward kinematics; the follower is driven. After ``duration_s`` the
server brakes the follower to rest and sends Stop; then the leader is stopped.

Must-show checks (:meth:`CellReport.verdicts`, each with its cause in one line): the run did its
job (both robots followed for the run's duration: :func:`~stereotrack.rsi.emulation.
run_verdict.followed`), no commanded step beyond the speed limits, no robot fault (the checks a
demo fails on); reply latency p99 under 0.5 ms, no late packet counted by either robot, none
the server's (the robot's count less the emulator's own overruns); and every late packet within
a machine stall.

With ``echo_block_s`` (``stereotrack rsi bench``) the latency is also measured by the robot,
against a baseline: a bare echo answerer (:mod:`stereotrack.rsi.timing.echo`) runs in a
process of its own, and the follower's emulator alternates between the server and the echo in
blocks of ``echo_block_s``
(:func:`~stereotrack.rsi.emulation.emulator.run_emulator_alternating`; server first and
last), each block a new RSI session at rest. Its round trip (send to the answer's arrival, on
its own clock) goes into one ring per answerer; the report gives both and their difference at
p50, p99 and p99.9, and checks server - echo p50 <= 0.1 ms and p99 <= 0.3 ms. The follower's
figures (late packets, speeds, fault, pointing error) are those of its server blocks; the
server starts a new session for each of them after the silence of an echo block.

Beside them runs an independent witness of machine stalls
(:mod:`stereotrack.rsi.timing.stall_watch`, one idle 1 ms sleeper per CPU at real-time
priority): the report says how many of the robots' late cycles fall within a stall of the
machine itself, when no process could have answered, and how much of the run the stalls cover
(the chance level). ``busy_cores`` adds ordinary load.
"""

from __future__ import annotations

import logging
import math
import multiprocessing as mp
import os
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from typing import Any, NamedTuple

from stereotrack.errors import InvalidInputError, StereotrackError
from stereotrack.rsi.cell_processes import (
    START_TIMEOUT_S,
    busy_main,
    echo_main,
    emulator_main,
    end_processes,
    start_process,
    witness_cpus,
    witness_main,
    witness_priority,
)
from stereotrack.rsi.emulation.emulated_robot import EmulatorConfig, EmulatorReport
from stereotrack.rsi.emulation.emulator import EchoComparison, echo_blocks
from stereotrack.rsi.emulation.run_verdict import Verdict, followed, late_text
from stereotrack.rsi.pc.factory import ServeSettings, open_server
from stereotrack.rsi.pc.server import LiveFigures
from stereotrack.rsi.pc.session import SessionConfig
from stereotrack.rsi.pc.stats import StatsSummary
from stereotrack.rsi.protocol.codec import Mode
from stereotrack.rsi.timing.cpu_usage import cpu_usage, snapshot
from stereotrack.rsi.timing.echo import EchoReport
from stereotrack.rsi.timing.realtime import check_cpu, check_cpu_latency, check_rt_priority
from stereotrack.rsi.timing.stall_watch import StallReport, late_in_stalls, stall_windows
from stereotrack.stopping import start_worker, stop_requested

__all__ = ["ECHO_DIFFERENCE_P50_LIMIT_US", "ECHO_DIFFERENCE_P99_LIMIT_US", "MIN_ECHO_BLOCK_S",
           "REPLY_P99_LIMIT_US", "CellConfig", "CellReport", "StallAttribution", "run_cell"]

log = logging.getLogger(__name__)

REPLY_P99_LIMIT_US = 500.0
ECHO_DIFFERENCE_P50_LIMIT_US = 100.0
"""Round trip measured by the robot, server minus bare echo, at p50."""
ECHO_DIFFERENCE_P99_LIMIT_US = 300.0
MIN_ECHO_BLOCK_S = 2 * SessionConfig().restart_after_s
"""An echo block is a silence to the server: twice its rule for a new session."""
_SAFETY_VERDICTS = 3
"""The first verdicts of :meth:`CellReport.verdicts`: the run's job, speed limits, faults."""


@dataclass(frozen=True)
class CellConfig:
    cycle_ms: int = 4
    duration_s: float = 10.0
    mode: Mode = Mode.ABSOLUTE
    follower_q0_deg: tuple[float, ...] = (0.0, -90.0, 90.0, 0.0, 45.0, 0.0)
    leader_q0_deg: tuple[float, ...] = (0.0, -90.0, 90.0, 0.0, 90.0, 0.0)
    leader_estimate: str = "kalman"
    """The follower's estimate of the leader's velocity (ServeSettings.leader_estimate)."""
    leader_base_xyz_m: tuple[float, float, float] = (2.6, 0.0, 0.0)
    leader_base_rpy_deg: tuple[float, float, float] = (0.0, 0.0, 180.0)
    path: str = "sweep"
    path_period_s: float = 8.0
    speed_fraction: float = 0.5
    servo_lag_s: float = 0.02
    gain_per_s: float = 2.0
    rt_priority: int | None = None
    """SCHED_FIFO priority for the server and both emulated robots (None: ordinary)."""
    poll_ahead_s: float = 0.0
    """The server's polling before a datagram is due (see ServerOptions)."""
    cpu_latency_us: int | None = 0
    """The server's CPU wake-up latency request while it runs (None: none; see ServerOptions)."""
    stall_watch: bool = True
    """Run the independent stall witness (one 1 ms sleeper per CPU)."""
    busy_cores: int = 0
    """Keep this many CPUs busy during the run (ordinary processes spinning, not pinned)."""
    cpu: int | None = None
    """Run the server, both emulated robots and the echo on this CPU only (None: anywhere)."""
    echo_block_s: float | None = None
    """Alternate the follower between the server and a bare echo in blocks this long (module
    docstring; None: the server only)."""

    def __post_init__(self) -> None:  # before any process starts
        if not (math.isfinite(self.duration_s) and self.duration_s > 0):
            raise InvalidInputError("duration_s", "a finite duration > 0 s", f"{self.duration_s}")
        if not (math.isfinite(self.poll_ahead_s) and self.poll_ahead_s >= 0):
            raise InvalidInputError("poll_ahead_s", "a finite time >= 0 s", f"{self.poll_ahead_s}")
        check_rt_priority(self.rt_priority)
        if not (isinstance(self.busy_cores, int) and 0 <= self.busy_cores <= 64):
            raise InvalidInputError("busy_cores", "an integer 0..64", repr(self.busy_cores))
        check_cpu(self.cpu)
        check_cpu_latency(self.cpu_latency_us)
        if self.echo_block_s is not None:
            if not (math.isfinite(self.echo_block_s) and self.echo_block_s >= MIN_ECHO_BLOCK_S):
                raise InvalidInputError(
                    "echo_block_s", f"a block of at least {MIN_ECHO_BLOCK_S:g} s (twice the "
                    f"server's silence before a new session), or none", f"{self.echo_block_s}")
            try:  # at least server, echo, server
                echo_blocks(self.duration_s, self.echo_block_s)
            except InvalidInputError as exc:
                raise InvalidInputError("duration_s", exc.expected, exc.got) from None

    def blocks_s(self) -> tuple[float, ...]:
        """Start times of the follower's blocks (just (0,): the server only, without echo)."""
        return (0.0,) if self.echo_block_s is None else echo_blocks(self.duration_s,
                                                                     self.echo_block_s)


class StallAttribution(NamedTuple):
    """The robots' late cycles that fall within a witnessed stall (stall_watch.stall_windows)."""

    follower_late: int
    leader_late: int
    covered_fraction: float
    """Share of the run the stall windows cover: the chance level for a late cycle."""
    witness_realtime: bool
    """Every witness ran with real-time priority (else the attribution proves nothing)."""


@dataclass(frozen=True)
class CellReport:
    config: CellConfig
    server: StatsSummary
    follower: EmulatorReport | None
    leader: EmulatorReport | None
    angle_error_deg: tuple[tuple[float, float], ...]
    """(t [s], follower pointing error [deg]) once per live interval."""
    machine: dict[str, float] = field(default_factory=dict)
    """CPU time during the run: the machine's busy and steal shares (tick-sampled) and each
    process's share of one core (exact; see :mod:`stereotrack.rsi.timing.cpu_usage`)."""
    stalls: tuple[StallReport, ...] = ()
    """The stall witness's reports, one per CPU (empty without it)."""
    echo: EchoComparison | None = None
    """The follower's view of the server and of the bare echo in alternating blocks (None
    without ``echo_block_s``); ``follower`` is then its ``server`` part."""
    echo_answerer: EchoReport | None = None
    """The echo process's own counts."""
    reply_samples_ns: Any = None
    """The server's reply latency of each answer to the follower [ns] (int64 array, as its
    statistics hold them; percentiles pooled over runs: ``--reply-samples``)."""
    stopped_at_s: float | None = None
    """The server's run time when a stop signal (Ctrl-C) ended the run early (None: it ran its
    duration): the run's job is judged over that time."""

    def stall_attribution(self) -> StallAttribution | None:
        """The robots' late cycles against the witnessed stalls (None without the witness)."""
        if not self.stalls:
            return None
        T = self.config.cycle_ms / 1e3
        windows = stall_windows(self.stalls, cycle_s=T)
        counts = []
        for r in (self.follower, self.leader):
            if r is None or r.clock_start_s is None:
                counts.append(0)
                continue
            counts.append(late_in_stalls([r.clock_start_s + t for t in r.late_at_s], windows))
        run_start = min(r.clock_start_s for r in self.stalls)
        run_end = max(r.clock_start_s + r.duration_s for r in self.stalls)
        covered = sum(max(0.0, min(b, run_end) - max(a, run_start)) for a, b in windows)
        run_s = run_end - run_start
        return StallAttribution(counts[0], counts[1], covered / run_s if run_s > 0 else 0.0,
                                all(r.realtime for r in self.stalls))

    def _late_all_in_stalls(self) -> bool:
        a = self.stall_attribution()
        if a is None or not a.witness_realtime:
            return all(r.late == 0 for r in (self.follower, self.leader) if r is not None)
        return all(r.late <= len(r.late_at_s) and within == r.late
                   for r, within in ((self.follower, a.follower_late), (self.leader,
                                                                        a.leader_late))
                   if r is not None)

    def _cpu_text(self) -> str:
        m = self.machine
        text = (f"CPU during the run ({self.config.busy_cores} core(s) kept busy), share of one "
                f"core: server {_group_share(m, 'server')}, emulated robots "
                f"{_group_share(m, 'follower')} + {_group_share(m, 'leader')}, stall witness "
                f"{_group_share(m, 'stall_watch')}, busy load {_group_share(m, 'busy')}")
        if self.config.echo_block_s is not None:
            text += f", bare echo {_group_share(m, 'echo')}"
        if "cpu_busy_fraction" in m:
            text += (f"; machine {m['cpu_busy_fraction']:.0%} busy (all CPUs, tick-sampled: a "
                     f"4 ms cycle can alias), hypervisor steal {m['cpu_steal_fraction']:.2%}")
        return text

    def verdicts(self) -> list[Verdict]:
        """Every check with its cause in one line (what was measured against what bound); the
        first ones are the safety checks (:meth:`safety_checks`), then the timing."""
        robots = {"follower": self.follower, "leader": self.leader}
        present = {k: r for k, r in robots.items() if r is not None}
        both = len(present) == 2
        missing = "no report from the emulated " + " and ".join(
            k for k, r in robots.items() if r is None)
        T = self.config.cycle_ms / 1e3
        judged_s = (self.config.duration_s if self.stopped_at_s is None
                    else round(self.stopped_at_s, 1))
        out = [followed(robots, judged_s, T, count_cycles=self.echo is None)]
        fastest = max(present.items(), key=lambda kv: kv[1].max_speed_ratio, default=None)
        out.append(Verdict("no command beyond the speed limits",
                           both and all(r.max_speed_ratio <= 1.0 for r in present.values()),
                           missing if not both or fastest is None else
                           f"largest step {fastest[1].max_speed_ratio:.3f} of the speed limit "
                           f"({fastest[0]}) against 1"))
        faults = [f"{k}: {r.fault}" for k, r in present.items() if r.fault is not None]
        out.append(Verdict("no robot fault", both and not faults,
                           missing if not both else "; ".join(faults) or "none"))
        p99 = self.server.reply_latency.p99_us
        out.append(Verdict(f"reply latency p99 < {REPLY_P99_LIMIT_US:.0f} us",
                           p99 < REPLY_P99_LIMIT_US, "no answer sent" if math.isnan(p99) else
                           f"p99 {p99:.0f} us against {REPLY_P99_LIMIT_US:.0f} us"))
        counts = ", ".join(f"{k} {r.late}" for k, r in present.items())
        out.append(Verdict("no late packet counted by the robots",
                           both and all(r.late == 0 for r in present.values()),
                           missing if not both else f"late answers: {counts}"))
        out.append(Verdict(
            "no late answer from the server (robot Delay less the emulators' own overruns)",
            both and all(r.late - r.overruns == 0 for r in present.values()),
            missing if not both else "; ".join(f"{k}: {late_text(r)}"
                                               for k, r in present.items())))
        a = self.stall_attribution()
        late = sum(r.late for r in present.values())
        out.append(Verdict(
            "every late packet within a machine stall (real-time witness)",
            both and self._late_all_in_stalls(),
            missing if not both else "no late packet" if not late else
            "no stall witness" if a is None else
            f"{a.follower_late + a.leader_late} of {late} late cycles within a witnessed stall"
            + ("" if a.witness_realtime else " (the witness ran at ordinary priority: proves "
                                             "nothing)")))
        if self.config.echo_block_s is not None:
            d = None if self.echo is None else self.echo.difference()
            for label, limit, value in (
                    ("p50", ECHO_DIFFERENCE_P50_LIMIT_US, None if d is None else d.p50_us),
                    ("p99", ECHO_DIFFERENCE_P99_LIMIT_US, None if d is None else d.p99_us)):
                out.append(Verdict(
                    f"server - echo {label} <= {limit:.0f} us",
                    value is not None and value <= limit,
                    "no round trip measured for both" if value is None or math.isnan(value)
                    else f"{value:.0f} us against {limit:.0f} us"))
        return out

    def safety_checks(self) -> dict[str, bool]:
        """The checks a demo fails on: both robots followed for the run's duration (its job),
        no motion command beyond the limits, no robot fault."""
        return {v.name: v.passed for v in self.verdicts()[:_SAFETY_VERDICTS]}

    def timing_checks(self) -> dict[str, bool]:
        """The bench's timing targets (information in a demo: this machine's stalls fail them)."""
        return {v.name: v.passed for v in self.verdicts()[_SAFETY_VERDICTS:]}

    def checks(self) -> dict[str, bool]:
        return {v.name: v.passed for v in self.verdicts()}

    def to_dict(self) -> dict[str, Any]:
        return {"config": {**asdict(self.config), "mode": self.config.mode.value},
                "server": self.server.to_dict(),
                "follower": None if self.follower is None else _report_dict(self.follower),
                "leader": None if self.leader is None else _report_dict(self.leader),
                "angle_error_deg": [list(x) for x in self.angle_error_deg],
                "machine": dict(self.machine),
                "stall_watch": [r.to_dict() for r in self.stalls],
                "late_in_stalls": (None if (a := self.stall_attribution()) is None
                                   else a._asdict()),
                "robot_round_trip": None if self.echo is None else {
                    **self.echo.to_dict(), "block_s": self.config.echo_block_s,
                    "server_restarts": self.server.restarts,
                    "echo_blocks": _report_dict(self.echo.echo),
                    "echo_answerer": (None if self.echo_answerer is None
                                      else self.echo_answerer._asdict())},
                "checks": self.checks(),
                "causes": {v.name: v.cause for v in self.verdicts()}}

    def format_text(self, timing_as_information: bool = False) -> str:
        """Everything measured, then the checks; with ``timing_as_information`` (the demo) the
        timing checks are shown as information and only the safety checks as PASS/FAIL."""
        lines = ["server:", *("  " + x for x in self.server.format_text().splitlines())]
        follower = "follower" if self.echo is None else "follower (server blocks)"
        for name, r in ((follower, self.follower), ("leader", self.leader)):
            if r is None:
                lines.append(f"{name}: no report")
                continue
            rtt = r.rtt
            lines.append(
                f"{name}: cycles {r.cycles}, late (Delay) {r.late}, invalid answers "
                f"{r.invalid_answers}, max joint speed ratio {r.max_speed_ratio:.3f}, max accel "
                f"ratio {r.max_accel_ratio:.3f}, stop {r.stop_reason}, fault {r.fault}, emulator "
                f"overruns {r.overruns}"
                + (f", round trip p99 {rtt.p99_us:.0f} us" if rtt and rtt.count else ""))
        if self.echo is not None:
            e = self.echo.echo
            lines.append(f"follower (bare echo blocks): cycles {e.cycles}, late (Delay) {e.late}, "
                         f"invalid answers {e.invalid_answers}, stop {e.stop_reason}, fault "
                         f"{e.fault}, emulator overruns {e.overruns}")
            n_server = sum(1 for b in self.echo.blocks if b.answerer == "server")
            lines.append(self.echo.format_table())
            lines.append(f"  ({self.config.echo_block_s:g} s blocks, each a new RSI session; the "
                         f"server started {self.server.restarts} new session(s) for "
                         f"{n_server - 1} server block(s) after the first)")
        if self.angle_error_deg:
            # the second half of the follower's last server block (the whole run without echo)
            from_s = (self.config.blocks_s()[-1] + self.config.duration_s) / 2
            half = [e for t, e in self.angle_error_deg if t >= from_s and math.isfinite(e)]
            if half:
                what = ("second half" if self.echo is None
                        else "second half of the last server block")
                estimate = ("the leader's measured positions through the Kalman estimate"
                            if self.config.leader_estimate == "kalman" else
                            "the leader's measured positions, P = 0")
                lines.append(f"follower pointing error, {what}: mean {sum(half)/len(half):.2f}"
                             f" deg, max {max(half):.2f} deg (target: {estimate})")
        if self.machine:
            lines.append(self._cpu_text())
        a = self.stall_attribution()
        if a is not None:
            every = [x for r in self.stalls for x in r.stalls]
            over = sum(1 for x in every if x.late_ms > self.config.cycle_ms)
            kind = ("a real-time" if a.witness_realtime else
                    "an ordinary-priority (not permitted: real-time; its stalls include other "
                    "processes' load)")
            lines.append(f"machine stalls ({kind} 1 ms sleeper on each of {len(self.stalls)} "
                         f"CPUs woke > 1 ms late): {len(every)}, {over} of them longer than a "
                         f"cycle, longest {max((x.late_ms for x in every), default=0.0):.1f} ms;"
                         f" they and a cycle before each cover {a.covered_fraction:.1%} of the"
                         f" run")
            for name, r, within in (("follower", self.follower, a.follower_late),
                                    ("leader", self.leader, a.leader_late)):
                if r is not None and r.late:
                    lines.append(f"{name}: {within} of its {r.late} late cycles fall within"
                                 f" a machine stall")
        verdicts = self.verdicts()
        if timing_as_information:
            lines += [f"{v.line('met ', 'missed')} (timing: information; `stereotrack rsi "
                      f"bench` checks it)" for v in verdicts[_SAFETY_VERDICTS:]]
            verdicts = verdicts[:_SAFETY_VERDICTS]
        lines += [v.line() for v in verdicts]
        return "\n".join(lines)


def _group_share(machine: dict[str, float], prefix: str) -> str:
    shares = [v for k, v in machine.items() if k.startswith(prefix) and
              k.endswith("_core_fraction")]
    return " + ".join(f"{v:.0%}" for v in shares) if shares else "-"


def _report_dict(r: EmulatorReport) -> dict[str, Any]:
    d = asdict(r)
    d["rtt"] = None if r.rtt is None else r.rtt._asdict()
    return d


def run_cell(config: CellConfig,
             on_live: Callable[[LiveFigures], None] | None = None,
             live_interval_s: float = 1.0, recorder: Any = None, ros2: Any = None,
             ros2_target: bool = False) -> CellReport:
    """Run the cell (module docstring) and return everything measured; ``recorder`` (a
    :class:`stereotrack.recording.Recorder`) records the server's robots; ``ros2`` (a
    :class:`stereotrack.ros2.Ros2Bridge`) publishes them; ``ros2_target``: the follower points
    at the target a ROS 2 node publishes (the leader still answered and published)."""
    T = config.cycle_ms / 1e3
    settings = ServeSettings(
        listen=("127.0.0.1", 0), leader_listen=("127.0.0.1", 0), mode=config.mode,
        period_s=T, stop_element=True, duration_s=config.duration_s,
        speed_fraction=config.speed_fraction, gain_per_s=config.gain_per_s,
        leader_base_xyz_m=config.leader_base_xyz_m,
        leader_base_rpy_deg=config.leader_base_rpy_deg, leader_estimate=config.leader_estimate,
        rt_priority=config.rt_priority,
        poll_ahead_s=config.poll_ahead_s, cpu_latency_us=config.cpu_latency_us, cpu=config.cpu)
    follower_cfg = EmulatorConfig(cycle_ms=config.cycle_ms, mode=config.mode,
                                  q0_deg=config.follower_q0_deg, servo_lag_s=config.servo_lag_s)
    leader_cfg = EmulatorConfig(cycle_ms=config.cycle_ms, mode=Mode.ABSOLUTE,
                                q0_deg=config.leader_q0_deg, servo_lag_s=config.servo_lag_s,
                                path=config.path, path_period_s=config.path_period_s,
                                ipoc_start=7_000_000)
    ctx = mp.get_context("spawn")
    go, stop = ctx.Event(), ctx.Event()
    trace: list[tuple[float, float]] = []
    seen = [-1]

    def live(f: LiveFigures) -> None:
        # an interval without a follower datagram (an echo block) has no pointing error
        trace.append((round(f.t_s, 3), f.angle_error_deg if f.datagrams > seen[0] else math.nan))
        seen[0] = f.datagrams
        if on_live is not None:
            on_live(f)

    procs: dict[str, tuple[Any, Any]] = {}
    busy: list[Any] = []
    with open_server(settings) as server:
        if recorder is not None:
            recorder.attach_server(server)
        targets = {"follower": server.endpoint.address,
                   "leader": server.session.source.endpoint.address}  # type: ignore[attr-defined]
        if ros2 is not None:
            if ros2_target:  # the leader's source polled inside it, its answers unchanged
                server.session.source = ros2.target_source(inner=server.session.source)
            ros2.attach_server(server)
        try:
            follower_echo: tuple[Any, ...] = ()  # (echo address, block starts) for the follower
            if config.echo_block_s is not None:  # first: the follower needs its address
                procs["echo"] = start_process(ctx, echo_main, "rsi-echo", (
                    server.session.formatter, stop), (config.rt_priority, config.cpu))
                conn = procs["echo"][1]
                echo_at = conn.recv() if conn.poll(START_TIMEOUT_S) else None
                if not isinstance(echo_at, tuple):
                    raise StereotrackError("the echo process did not start")
                follower_echo = (echo_at, config.blocks_s())
            # the leader's clock runs half a cycle after the follower's: two controllers do not
            # share a clock, and datagrams arriving together would queue behind each other;
            # from one epoch, so that the phase is exactly that whenever each process starts
            epoch_s = time.perf_counter()
            for role, cfg, phase in (("follower", follower_cfg, 0.0),
                                     ("leader", leader_cfg, T / 2)):
                procs[role] = start_process(ctx, emulator_main, f"rsi-{role}", (
                    cfg, targets[role], go, stop), (config.duration_s + 30.0, config.rt_priority,
                                                     phase, config.cpu, epoch_s,
                                                     *(follower_echo if role == "follower"
                                                       else ())))
            for cpu in witness_cpus() if config.stall_watch else []:
                procs[f"stall watch {cpu}"] = start_process(
                    ctx, witness_main, f"rsi-stall-watch-{cpu}", (cpu, go, stop),
                    (config.duration_s + 30.0, witness_priority(config.rt_priority)))
            for i in range(config.busy_cores):
                busy.append(ctx.Process(target=busy_main, name=f"rsi-busy-{i}", daemon=True,
                                        args=(go, stop)))
                start_worker(busy[-1])
            for role, (_proc, conn) in procs.items():
                if not conn.poll(START_TIMEOUT_S) or conn.recv() != "ready":
                    raise StereotrackError(f"the {role} process did not start")
            follower_proc = procs["follower"][0]
            pids = {"server": os.getpid(), **{role.replace(" ", "_"): proc.pid
                                                for role, (proc, _) in procs.items()},
                    **{f"busy_{i}": proc.pid for i, proc in enumerate(busy)}}
            cpu_before = snapshot(pids)
            summary = server.run(on_start=go.set, on_live=live, live_interval_s=live_interval_s,
                                 should_stop=lambda: not follower_proc.is_alive())
            cpu_after = snapshot(pids)
            reply_samples_ns = server.session.stats.reply_ns.values_ns().copy()
            if recorder is not None:
                recorder.finish_server(server, summary)
            go.set()
            stop.set()
            reports: dict[str, Any] = {}
            for role, (_proc, conn) in procs.items():
                try:
                    reports[role] = conn.recv() if conn.poll(10.0) else None
                except (EOFError, OSError):  # the process ended without its report
                    log.warning("the %s process ended without its report", role)
                    reports[role] = None
        finally:
            go.set()
            stop.set()
            end_processes([proc for proc, _ in procs.values()] + busy)
    stalls = tuple(r for role, r in reports.items()
                   if role.startswith("stall watch") and isinstance(r, StallReport))
    follower, echo = reports["follower"], None
    if isinstance(follower, EchoComparison):
        follower, echo = follower.server, follower
    echo_answerer = reports.get("echo")
    return CellReport(config, summary, follower, reports["leader"], tuple(trace),
                      cpu_usage(cpu_before, cpu_after), stalls, echo,
                      echo_answerer if isinstance(echo_answerer, EchoReport) else None,
                      reply_samples_ns, server.run_s if stop_requested() else None)
