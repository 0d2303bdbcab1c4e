"""A whole cell on loopback: an emulated leader on a scripted path, an emulated follower, the
server between them (``stereotrack rsi demo`` and ``stereotrack rsi bench``).

The server runs in this process; each emulated robot runs in its own process (as the real
controllers are separate machines), sending from an ephemeral port to the server's two sockets
(both bound to 127.0.0.1 on ephemeral ports). The leader is answered with zero correction and
followed through its forward kinematics; the follower is driven. After ``duration_s`` the
server brakes the follower to rest and sends Stop; then the leader is stopped.

Must-show checks (:meth:`CellReport.checks`): reply latency p99 under 0.5 ms, no late packet
counted by either robot, no commanded step beyond the speed limits, no robot fault.

Beside them runs an independent witness of machine stalls (:mod:`stereotrack.rsi.stall_watch`,
one idle 1 ms sleeper per CPU): the report says how many of the robots' late cycles fall
within a stall of the machine itself, when no process could have answered.
"""

from __future__ import annotations

import logging
import math
import multiprocessing as mp
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from typing import Any

from stereotrack.errors import InvalidInputError, StereotrackError
from stereotrack.rsi.codec import Mode
from stereotrack.rsi.emulated_robot import EmulatorConfig, EmulatorReport
from stereotrack.rsi.factory import ServeSettings, open_server
from stereotrack.rsi.server import LiveFigures
from stereotrack.rsi.stall_watch import StallReport, late_in_stalls
from stereotrack.rsi.stats import StatsSummary

__all__ = ["CellConfig", "CellReport", "run_cell"]

log = logging.getLogger(__name__)

REPLY_P99_LIMIT_US = 500.0
_START_TIMEOUT_S = 60.0


@dataclass(frozen=True)
class CellConfig:
    cycle_ms: int = 4
    duration_s: float = 10.0
    mode: Mode = Mode.ABSOLUTE
    follower_q0_deg: tuple[float, ...] = (0.0, -90.0, 90.0, 0.0, 45.0, 0.0)
    leader_q0_deg: tuple[float, ...] = (0.0, -90.0, 90.0, 0.0, 90.0, 0.0)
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
    """Run the server and both emulated robots on this CPU only (None: anywhere)."""

    def __post_init__(self) -> None:  # before any process starts
        if not (math.isfinite(self.duration_s) and self.duration_s > 0):
            raise InvalidInputError("duration_s", "a finite duration > 0 s", f"{self.duration_s}")
        if not (math.isfinite(self.poll_ahead_s) and self.poll_ahead_s >= 0):
            raise InvalidInputError("poll_ahead_s", "a finite time >= 0 s", f"{self.poll_ahead_s}")
        if self.rt_priority is not None and not (isinstance(self.rt_priority, int)
                                                 and 1 <= self.rt_priority <= 99):
            raise InvalidInputError("rt priority", "an integer 1..99", repr(self.rt_priority))
        if not (isinstance(self.busy_cores, int) and 0 <= self.busy_cores <= 64):
            raise InvalidInputError("busy_cores", "an integer 0..64", repr(self.busy_cores))
        if self.cpu is not None:
            import os

            cpus = os.sched_getaffinity(0) if hasattr(os, "sched_getaffinity") else {self.cpu}
            if not (isinstance(self.cpu, int) and self.cpu in cpus):
                raise InvalidInputError("cpu", f"one of this process's CPUs {sorted(cpus)}",
                                        repr(self.cpu))
        if self.cpu_latency_us is not None and not (isinstance(self.cpu_latency_us, int)
                                                    and self.cpu_latency_us >= 0):
            raise InvalidInputError("cpu_latency_us", "an integer >= 0 (or none)",
                                    repr(self.cpu_latency_us))


@dataclass(frozen=True)
class CellReport:
    config: CellConfig
    server: StatsSummary
    follower: EmulatorReport | None
    leader: EmulatorReport | None
    angle_error_deg: tuple[tuple[float, float], ...]
    """(t [s], follower pointing error [deg]) once per live interval."""
    machine: dict[str, float] = field(default_factory=dict)
    """How busy the whole machine was during the run (all processes), and hypervisor steal."""
    stalls: tuple[StallReport, ...] = ()
    """The stall witness's reports, one per CPU (empty without it)."""

    def _late_all_in_stalls(self) -> bool:
        within = self.late_in_stalls()
        return all(r.late == 0 or (name in within and within[name] == r.late
                                   and r.late <= len(r.late_at_s))
                   for name, r in (("follower", self.follower), ("leader", self.leader))
                   if r is not None)

    def late_in_stalls(self) -> dict[str, int]:
        """Per robot: how many of its late cycles fall within a machine stall (from a cycle
        before the stall to a cycle after it; None-free: robots without a clock are left out)."""
        T = self.config.cycle_ms / 1e3
        out = {}
        for name, r in (("follower", self.follower), ("leader", self.leader)):
            if r is None or r.clock_start_s is None or not self.stalls:
                continue
            late_clock = [r.clock_start_s + t for t in r.late_at_s]
            out[name] = late_in_stalls(late_clock, self.stalls, margin_s=T + 1e-3)
        return out

    def checks(self) -> dict[str, bool]:
        robots = [r for r in (self.follower, self.leader) if r is not None]
        return {
            f"reply latency p99 < {REPLY_P99_LIMIT_US:.0f} us":
                self.server.reply_latency.p99_us < REPLY_P99_LIMIT_US,
            "no late packet counted by the robots":
                len(robots) == 2 and all(r.late == 0 for r in robots),
            "no late answer from the server (robot Delay less the emulators' own overruns)":
                len(robots) == 2 and all(r.late - r.overruns == 0 for r in robots),
            "every late packet within a machine stall (independent witness)":
                len(robots) == 2 and self._late_all_in_stalls(),
            "no command beyond the speed limits":
                len(robots) == 2 and all(r.max_speed_ratio <= 1.0 for r in robots),
            "no robot fault": len(robots) == 2 and all(r.fault is None for r in robots),
        }

    def to_dict(self) -> dict[str, Any]:
        return {"config": {**asdict(self.config), "mode": self.config.mode.value},
                "server": self.server.to_dict(),
                "follower": None if self.follower is None else _report_dict(self.follower),
                "leader": None if self.leader is None else _report_dict(self.leader),
                "angle_error_deg": [list(x) for x in self.angle_error_deg],
                "machine": dict(self.machine),
                "stall_watch": [r.to_dict() for r in self.stalls],
                "late_in_stalls": self.late_in_stalls(),
                "checks": self.checks()}

    def format_text(self) -> str:
        lines = ["server:", *("  " + x for x in self.server.format_text().splitlines())]
        for name, r in (("follower", self.follower), ("leader", self.leader)):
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
        if self.angle_error_deg:
            half = [e for t, e in self.angle_error_deg if t >= self.config.duration_s / 2
                    and math.isfinite(e)]
            if half:
                lines.append(f"follower pointing error, second half: mean {sum(half)/len(half):.2f}"
                             f" deg, max {max(half):.2f} deg")
        if self.machine:
            lines.append(f"machine during the run: {self.config.busy_cores} core(s) kept busy; "
                         f"CPU busy {self.machine['cpu_busy_fraction']:.0%} (all processes, all "
                         f"cores, sampled at the kernel's tick, which a 4 ms cycle can alias), "
                         f"hypervisor steal {self.machine['cpu_steal_fraction']:.2%}")
        if self.stalls:
            every = [x for r in self.stalls for x in r.stalls]
            over = sum(1 for x in every if x.late_ms > self.config.cycle_ms)
            lines.append(f"machine stalls (an idle 1 ms sleeper on each of {len(self.stalls)} CPUs"
                         f" woke > 1 ms late): {len(every)}, {over} of them longer than a cycle,"
                         f" longest {max((x.late_ms for x in every), default=0.0):.1f} ms")
            within = self.late_in_stalls()
            for name, r in (("follower", self.follower), ("leader", self.leader)):
                if r is not None and name in within and r.late:
                    lines.append(f"{name}: {within[name]} of its {r.late} late cycles fall within"
                                 f" a machine stall")
        lines += [f"[{'PASS' if ok else 'FAIL'}] {name}" for name, ok in self.checks().items()]
        return "\n".join(lines)


def _cpu_jiffies() -> tuple[int, int, int] | None:
    """(busy, steal, total) CPU jiffies of the machine from /proc/stat (None off Linux)."""
    try:
        with open("/proc/stat") as f:
            fields = [int(x) for x in f.readline().split()[1:]]
    except (OSError, ValueError):
        return None
    idle = fields[3] + (fields[4] if len(fields) > 4 else 0)
    steal = fields[7] if len(fields) > 7 else 0
    total = sum(fields[:8])
    return total - idle - steal, steal, total


def _machine_load(before: tuple[int, int, int] | None,
                 after: tuple[int, int, int] | None) -> dict[str, float]:
    """Share of the machine's CPU time that was busy (anyone's) and stolen by the hypervisor."""
    if before is None or after is None or after[2] <= before[2]:
        return {}
    total = after[2] - before[2]
    return {"cpu_busy_fraction": round((after[0] - before[0]) / total, 3),
            "cpu_steal_fraction": round((after[1] - before[1]) / total, 4)}


def _report_dict(r: EmulatorReport) -> dict[str, Any]:
    d = asdict(r)
    d["rtt"] = None if r.rtt is None else r.rtt._asdict()
    return d


def _emulator_main(config: EmulatorConfig, target: tuple[str, int], go: Any, stop: Any,
                   conn: Any, max_duration_s: float, rt_priority: int | None,
                   phase_s: float, cpu: int | None) -> None:
    from stereotrack.rsi.emulator import build_emulated_robot, run_emulator

    emulated = build_emulated_robot(config)
    conn.send("ready")
    if not go.wait(_START_TIMEOUT_S):
        conn.send(None)
        return
    conn.send(run_emulator(emulated, target, duration_s=max_duration_s, should_stop=stop.is_set,
                           rt_priority=rt_priority, phase_s=phase_s, cpu=cpu))


def _witness_main(cpu: int, go: Any, stop: Any, conn: Any, max_duration_s: float,
                  rt_priority: int | None) -> None:
    from stereotrack.rsi.realtime import realtime_priority
    from stereotrack.rsi.stall_watch import watch_stalls

    conn.send("ready")
    if not go.wait(_START_TIMEOUT_S):
        conn.send(None)
        return
    with realtime_priority(rt_priority):
        conn.send(watch_stalls(max_duration_s, cpu=cpu, should_stop=stop.is_set))


def _busy_main(go: Any, stop: Any) -> None:
    """From ``go`` spin until ``stop`` is set: one CPU's worth of ordinary load."""
    go.wait(_START_TIMEOUT_S)
    while not stop.is_set():
        for _ in range(100_000):
            pass


def _witness_cpus() -> list[int]:
    import os

    return sorted(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else []


def run_cell(config: CellConfig,
             on_live: Callable[[LiveFigures], None] | None = None,
             live_interval_s: float = 1.0) -> CellReport:
    """Run the cell (module docstring) and return everything measured."""
    T = config.cycle_ms / 1e3
    settings = ServeSettings(
        listen=("127.0.0.1", 0), leader_listen=("127.0.0.1", 0), mode=config.mode,
        period_s=T, stop_element=True, duration_s=config.duration_s,
        speed_fraction=config.speed_fraction, gain_per_s=config.gain_per_s,
        leader_base_xyz_m=config.leader_base_xyz_m,
        leader_base_rpy_deg=config.leader_base_rpy_deg, rt_priority=config.rt_priority,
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

    def live(f: LiveFigures) -> None:
        trace.append((round(f.t_s, 3), f.angle_error_deg))
        if on_live is not None:
            on_live(f)

    with open_server(settings) as server:
        targets = {"follower": server.endpoint.address,
                   "leader": server.session.source.endpoint.address}  # type: ignore[attr-defined]
        procs = {}
        # the leader's clock runs half a cycle after the follower's: two controllers do not
        # share a clock, and datagrams arriving together would queue behind each other
        for role, cfg, phase in (("follower", follower_cfg, 0.0), ("leader", leader_cfg, T / 2)):
            parent, child = ctx.Pipe()
            p = ctx.Process(target=_emulator_main, name=f"rsi-{role}", daemon=True,
                            args=(cfg, targets[role], go, stop, child,
                                  config.duration_s + 30.0, config.rt_priority, phase,
                                  config.cpu))
            p.start()
            procs[role] = (p, parent)
        for cpu in _witness_cpus() if config.stall_watch else []:
            parent, child = ctx.Pipe()
            p = ctx.Process(target=_witness_main, name=f"rsi-stall-watch-{cpu}", daemon=True,
                            args=(cpu, go, stop, child, config.duration_s + 30.0,
                                  config.rt_priority))
            p.start()
            procs[f"stall watch {cpu}"] = (p, parent)
        busy = [ctx.Process(target=_busy_main, name=f"rsi-busy-{i}", daemon=True, args=(go, stop))
                for i in range(config.busy_cores)]
        for p in busy:
            p.start()
        try:
            for role, (_proc, conn) in procs.items():
                if not conn.poll(_START_TIMEOUT_S) or conn.recv() != "ready":
                    raise StereotrackError(f"the {role} process did not start")
            follower_proc = procs["follower"][0]
            cpu_before = _cpu_jiffies()
            summary = server.run(on_start=go.set, on_live=live, live_interval_s=live_interval_s,
                                 should_stop=lambda: not follower_proc.is_alive())
            cpu_after = _cpu_jiffies()
        finally:
            go.set()
            stop.set()
        reports: dict[str, Any] = {}
        for role, (p, conn) in procs.items():
            reports[role] = conn.recv() if conn.poll(10.0) else None
            p.join(5.0)
            if p.is_alive():
                p.terminate()
                p.join(1.0)
        for p in busy:
            p.join(5.0)
            if p.is_alive():
                p.terminate()
    stalls = tuple(r for role, r in reports.items()
                   if role.startswith("stall watch") and isinstance(r, StallReport))
    return CellReport(config, summary, reports["follower"], reports["leader"], tuple(trace),
                      _machine_load(cpu_before, cpu_after), stalls)
