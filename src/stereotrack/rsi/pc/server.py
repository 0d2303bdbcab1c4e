"""The real-time external-PC server: the follower's socket in the main loop, the target's
sockets in a thread of their own.

    main loop:  block in the kernel on the follower socket (recvmsg with SO_RCVTIMEO: one system
                call per datagram, no select before it)
                -> the answer (FollowerSession.answer) -> sendto
                -> its bookkeeping, the controller and the next answer (FollowerSession.finish)
    target thread (when the source has sockets): select on them, then poll the source without
                blocking (a leader is answered there, zero correction)

The follower's answer never waits on anything else: the target is whatever arrived before (the
source's state is replaced whole, so a read sees one sample or the next). The two share the
interpreter's lock only while Python runs: a blocked receive or select holds nothing, and the
leader's and the follower's datagrams, from two controllers, rarely come at the same moment.

While it runs, the server asks the kernel to keep the CPUs out of deep idle states
(``cpu_latency_us``, default 0: see :mod:`stereotrack.rsi.timing.realtime`), so that an arrival does
not have to wake a sleeping CPU; optionally it also polls instead of sleeping shortly before the
robot's next datagram is due (``poll_ahead_s``).

On SIGINT/SIGTERM (:func:`stereotrack.stopping.on_stop`; or ``duration_s``, or
``should_stop()``) the session brakes the robot to rest within the acceleration bound, sends
Stop = 1 where the context has a Stop element, and the loop ends once the robot has gone quiet
(or after ``stop_grace_s``; with further robots, once each is at rest or silent, at most
``brake_limit_s``); after a signal the loop notes what the stop did
(:func:`stop_outcome`) for the command's last line. A second signal aborts at once.

The cyclic garbage collector's existing objects are frozen before the loop (``gc.freeze``), so
its collections stay short.
"""

from __future__ import annotations

import gc
import logging
import math
import select
import threading
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import NamedTuple

from stereotrack.errors import InvalidInputError
from stereotrack.rsi.pc.session import FollowerSession
from stereotrack.rsi.pc.stats import StatsSummary
from stereotrack.rsi.pc.targets import TargetSource
from stereotrack.rsi.protocol.udp import Received, UdpEndpoint
from stereotrack.rsi.timing.realtime import (
    RealtimeSettings,
    check_cpu,
    check_cpu_latency,
    cpu_affinity,
    cpu_latency_request,
    realtime_priority,
)
from stereotrack.stopping import note_outcome, on_stop, stop_requested

__all__ = ["LiveFigures", "RsiServer", "ServerOptions", "serve_datagram", "server_options",
           "stop_outcome"]

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class ServerOptions:
    duration_s: float | None = None
    select_timeout_s: float = 0.02
    stop_grace_s: float = 1.0
    """After the stop: answer at most this long, waiting for the robot to go quiet."""
    brake_limit_s: float = 10.0
    """After the stop, the follower at rest: wait at most this long for the other robots."""
    rt_priority: int | None = None
    """Run the loop with SCHED_FIFO at this priority (:mod:`stereotrack.rsi.timing.realtime`)."""
    poll_ahead_s: float = 0.0
    """Poll (instead of sleeping) from this long before the robot's next datagram is due to
    twice as long after it; 0: always sleep in select. Costs about poll_ahead_s / period of a
    CPU, more when datagrams come late; use it with ``rt_priority`` on a dedicated core."""
    cpu_latency_us: int | None = 0
    """Hold this CPU wake-up latency request while serving (None: no request)."""
    cpu: int | None = None
    """Serve on this CPU only (None: wherever the kernel puts it)."""

    def __post_init__(self) -> None:
        if self.duration_s is not None and not (math.isfinite(self.duration_s)
                                                and self.duration_s > 0):
            raise InvalidInputError("duration_s", "a finite duration > 0 s (or none)",
                                    f"{self.duration_s}")
        if not (math.isfinite(self.poll_ahead_s) and self.poll_ahead_s >= 0):
            raise InvalidInputError("poll_ahead_s", "a finite time >= 0 s", f"{self.poll_ahead_s}")
        check_cpu_latency(self.cpu_latency_us)
        check_cpu(self.cpu)


def server_options(duration_s: float | None,
                   realtime: RealtimeSettings | None = None) -> ServerOptions:
    """The server's options for a run of ``duration_s`` with the command's real-time settings
    (None: the defaults)."""
    rt = realtime or RealtimeSettings()
    return ServerOptions(duration_s=duration_s, rt_priority=rt.rt_priority,
                         poll_ahead_s=rt.poll_ahead_s, cpu_latency_us=rt.cpu_latency_us,
                         cpu=rt.cpu)


class LiveFigures(NamedTuple):
    """Figures over the last interval, for a live display."""

    t_s: float
    datagrams: int
    reply_p50_us: float
    reply_p99_us: float
    reply_max_us: float
    robot_delay: int
    lost: int
    rejected: int
    clamps: int
    angle_error_deg: float
    watchdog: str
    q_follower_rad: tuple[float, ...] | None = None
    """The follower's last measured joints (for a viewer)."""
    p_target_world_m: tuple[float, ...] | None = None
    """The leader's last end-effector position, when the target is the leader."""
    q_leader_rad: tuple[float, ...] | None = None
    """The leader's last measured joints, when the target is the leader."""


def stop_outcome(sessions: Sequence[FollowerSession]) -> str:
    """What a stop did to each robot, in words: the first session is the follower, the next the
    leader ("both robots braked to rest, Stop sent"; "follower braked to rest, Stop sent;
    leader not at rest when the server stopped")."""
    states = []
    for s in sessions:
        if s.safety is None:
            states.append("no robot connected")
        elif not s.stop_sent:
            states.append("not at rest when the server stopped")
        elif s.formatter.stop_tag:
            states.append("braked to rest, Stop sent")
        else:
            states.append("braked to rest (no Stop element: it ends on its RSI Timeout)")
    if len(set(states)) == 1:
        if states[0] == "no robot connected":
            return states[0]
        return {1: "the follower ", 2: "both robots "}.get(len(states), "every robot ") + states[0]
    roles = ("follower", "leader", *(f"robot {i}" for i in range(3, len(states) + 1)))
    return "; ".join(f"{role} {state}" for role, state in zip(roles, states, strict=False))


def serve_datagram(session: FollowerSession, endpoint: UdpEndpoint, r: Received) -> float:
    """Answer one datagram (answer path, sendto, statistics, then the session's finish);
    returns its arrival time on the server clock."""
    stats = session.stats
    t_s = time.perf_counter()
    if r.t_kernel_ns is not None:  # the arrival, not when this process got to it
        t_s -= max(0, time.time_ns() - r.t_kernel_ns) * 1e-9
    reply = session.answer(r.data, r.address, t_s)
    if reply is not None:
        t_ready = time.time_ns()
        if endpoint.send(reply, r.address):
            t_rx = r.t_kernel_ns if r.t_kernel_ns is not None else r.t_user_ns
            stats.reply(t_ready - t_rx, t_ready - r.t_user_ns, time.time_ns() - t_ready)
    session.finish()
    return t_s


class _SessionThread(threading.Thread):
    """Serves a further driven robot (a leader) with the same answer path as the main loop."""

    def __init__(self, session: FollowerSession, endpoint: UdpEndpoint,
                 opts: ServerOptions) -> None:
        super().__init__(name="rsi-driven", daemon=True)
        self.session = session
        self.endpoint = endpoint
        self.opts = opts
        self.t_last_rx = time.perf_counter()
        """The last datagram's arrival (the thread's start before the first)."""
        self._stop_event = threading.Event()

    @property
    def finished(self) -> bool:
        """Braked to rest and answered with Stop (or never started, or silent since the stop
        for longer than the grace)."""
        s = self.session
        return s.finished or (s.stop_requested
                              and time.perf_counter() - self.t_last_rx > self.opts.stop_grace_s)

    def run(self) -> None:
        self.endpoint.block_with_timeout(self.opts.select_timeout_s)
        while not self._stop_event.is_set():
            r = self.endpoint.recv()
            if r is not None:
                self.t_last_rx = serve_datagram(self.session, self.endpoint, r)

    def stop(self) -> None:
        self._stop_event.set()
        self.join(1.0)


class _SourceThread(threading.Thread):
    """Polls the target source whenever one of its sockets is readable (server docstring)."""

    def __init__(self, source: TargetSource) -> None:
        super().__init__(name="rsi-target", daemon=True)
        self.source = source
        self.failed: BaseException | None = None
        self._stop_event = threading.Event()

    def run(self) -> None:
        fds = list(self.source.filenos())
        try:
            while not self._stop_event.is_set():
                ready, _, _ = select.select(fds, [], [], 0.05)
                if ready:
                    self.source.poll(time.perf_counter())
        except Exception as exc:  # noqa: BLE001 - a thread's end: the follower must go on
            # no more target samples: the watchdog holds the follower still (stale target)
            log.error("the target source failed, the follower holds still: %s", exc)
            self.failed = exc

    def stop(self) -> None:
        self._stop_event.set()
        self.join(1.0)


class RsiServer:
    """Args: session: the follower's handler; endpoint: its bound socket; options; others:
    further driven robots (a leader the server commands), each a session and its socket,
    served by a thread of its own with the same answer path."""

    def __init__(self, session: FollowerSession, endpoint: UdpEndpoint,
                 options: ServerOptions | None = None, *,
                 others: tuple[tuple[FollowerSession, UdpEndpoint], ...] = ()) -> None:
        endpoint.settimeout(0.0)
        self.session = session
        self.endpoint = endpoint
        self.options = options or ServerOptions()
        self.others = tuple(others)
        self._t_last_rx = time.perf_counter()
        self.run_s = 0.0
        """How long the last run served (s)."""
        self.silent_at_end_s: tuple[float, ...] = ()
        """How long each robot (the follower, then the others) had been silent when the last
        run ended (s; since the run's start for one that never sent)."""

    def run(self, *, should_stop: Callable[[], bool] | None = None,
            on_live: Callable[[LiveFigures], None] | None = None,
            live_interval_s: float = 1.0,
            on_start: Callable[[], None] | None = None) -> StatsSummary:
        """Serve until stopped (module docstring); returns the statistics."""
        session = self.session
        opts = self.options
        fd = self.endpoint.fileno()
        fds = [fd, *session.source.filenos()]
        gc.collect()
        gc.freeze()
        try:
            with on_stop(self.request_stop), cpu_affinity(opts.cpu), \
                    realtime_priority(opts.rt_priority), cpu_latency_request(opts.cpu_latency_us):
                self._loop(fds, fd, should_stop, on_live, live_interval_s, on_start, opts)
        finally:
            gc.unfreeze()
        if stop_requested():
            note_outcome(stop_outcome([session, *(s for s, _ in self.others)]))
        return session.stats.summary(session.link, session.source.summary())

    def _loop(self, fds: list[int], fd: int, should_stop: Callable[[], bool] | None,
              on_live: Callable[[LiveFigures], None] | None, live_interval_s: float,
              on_start: Callable[[], None] | None, opts: ServerOptions) -> None:
        session = self.session
        source = session.source
        period = session.period_s
        ep = self.endpoint
        t_start = time.perf_counter()
        self._t_last_rx = t_start
        target_thread = _SourceThread(source) if len(fds) > 1 else None
        if target_thread is not None:
            target_thread.start()
        others = [_SessionThread(s, ep, opts) for s, ep in self.others]
        for t in others:
            t.start()
        blocking = -1.0
        try:
            if on_start is not None:
                on_start()
            next_check = t_start
            next_live = t_start + live_interval_s
            live_mark = 0
            t_finished: float | None = None
            t_stop: float | None = None
            while True:
                now = time.perf_counter()
                if not session.stop_requested and now >= next_check:
                    next_check = now + 0.1
                    if (opts.duration_s is not None and now - t_start >= opts.duration_s) or (
                            should_stop is not None and should_stop()):
                        self.request_stop()
                if session.finished and all(t.finished for t in others):
                    if t_finished is None:
                        t_finished = now
                    quiet = now - self._t_last_rx > 5 * period
                    if session.safety is None or now - t_finished >= opts.stop_grace_s:
                        break
                    if session.stop_sent and session.formatter.stop_tag and quiet:
                        # quiet, or this process was not scheduled: a datagram waiting in the
                        # socket is a robot that has not taken the Stop yet (its answer late,
                        # on a busy PC): it is answered with Stop again, not left unanswered
                        pending = ep.recv(wait=False)
                        if pending is None:
                            break
                        self._serve(pending)
                        continue
                elif session.stop_requested and not session.finished and (
                        now - self._t_last_rx > opts.stop_grace_s):
                    log.warning("stopping without a robot: it has been silent for %.1f s",
                                now - self._t_last_rx)
                    break
                elif session.stop_requested:  # the follower at rest, a leader still braking
                    t_stop = now if t_stop is None else t_stop
                    if now - t_stop >= opts.brake_limit_s:
                        log.warning("stopping: a robot is not at rest %.0f s after the stop",
                                    opts.brake_limit_s)
                        break
                timeout = self._timeout(now, period, opts)
                if timeout > 0.0 and timeout != blocking:
                    ep.block_with_timeout(timeout)
                    blocking = timeout
                r = ep.recv(wait=timeout > 0.0)
                if r is not None:
                    self._serve(r)
                if target_thread is None:
                    source.poll(now)
                if on_live is not None and now >= next_live:
                    next_live = now + live_interval_s
                    on_live(self._live(now - t_start, live_mark))
                    live_mark = session.stats.reply_ns.count
        finally:
            end = time.perf_counter()
            self.run_s = end - t_start
            self.silent_at_end_s = (end - self._t_last_rx, *(end - t.t_last_rx for t in others))
            if target_thread is not None:
                target_thread.stop()
            for t in others:
                t.stop()

    def _timeout(self, now: float, period: float, opts: ServerOptions) -> float:
        """How long to wait: until ``poll_ahead_s`` before the robot's next datagram is due,
        then not at all (polling) until a little after it, so the CPU is awake when it comes
        (waking an idle CPU, above all a virtual one, costs a good part of a millisecond)."""
        ahead = opts.poll_ahead_s
        if ahead <= 0.0 or self.session.peer is None:
            return opts.select_timeout_s
        due = self._t_last_rx + period
        if now < due - ahead:
            return min(opts.select_timeout_s, due - ahead - now)
        if now < due + 2.0 * ahead:
            return 0.0
        return min(opts.select_timeout_s, period / 4)

    def _serve(self, r: Received) -> None:
        self._t_last_rx = serve_datagram(self.session, self.endpoint, r)

    def request_stop(self) -> None:
        """Brake every robot to rest (module docstring), all at once."""
        self.session.request_stop()
        for s, _ in self.others:
            s.request_stop()

    def _live(self, t_s: float, mark: int) -> LiveFigures:
        s = self.session
        p = s.stats.reply_ns.percentiles(mark)
        last = s.last
        samples = getattr(s.source, "samples", None)
        leader = samples[-1] if samples else None
        return LiveFigures(
            t_s, s.stats.datagrams, p.p50_us, p.p99_us, p.max_us, s.link.delay_max,
            s.link.lost, sum(s.stats.rejected.values()), sum(s.stats.clamps.values()),
            math.degrees(last.angle_error_rad) if last is not None else math.nan,
            last.watchdog.value if last is not None else "-",
            last.q_measured_rad if last is not None else None,
            tuple(leader.p_m) if leader is not None else None,
            tuple(leader.q_rad) if leader is not None else None)
