"""Runs an :class:`~stereotrack.rsi.emulated_robot.EmulatedRobot` on a fixed clock over UDP.

Like the controller, the emulator is the UDP client: from an ephemeral port it sends one
datagram per tick t_k = t_0 + k T to the PC and waits for the answer one period from the send
(answers arriving later, by the kernel's receive timestamp, are late: the robot counts them,
even when the emulator process itself was scheduled too late to look). If the emulator wakes
up more than a cycle late (its own scheduling, not the PC's fault), the missed ticks are
skipped as cycles whose datagram was lost: IPOC moves on, the robot counts them late (as a real
one would count a lost datagram) and ``overruns`` says how many of the late ones were its own.

As in the server, the garbage collector's existing objects are frozen before the clock starts: a
full collection over the loaded robot model takes 7-9 ms here, two cycles of a KR C4 (the loop
itself allocates almost nothing the collector tracks, so one is rare, but it must not be long).
"""

from __future__ import annotations

import dataclasses
import gc
import logging
import math
import time
from collections.abc import Callable

from stereotrack.errors import InvalidInputError
from stereotrack.rsi.emulated_robot import EmulatedRobot, EmulatorConfig, EmulatorReport
from stereotrack.rsi.realtime import cpu_affinity, realtime_priority
from stereotrack.rsi.stats import SampleRing
from stereotrack.rsi.udp import UdpEndpoint

__all__ = ["build_emulated_robot", "run_emulator"]

log = logging.getLogger(__name__)


def build_emulated_robot(config: EmulatorConfig, robot_name: str = "kr16_2") -> EmulatedRobot:
    """An emulated robot with the model's limits and RIst from its flange frame."""
    from stereotrack.errors import UnknownNameError
    from stereotrack.robot import load_robot

    robot = load_robot(robot_name)
    try:
        flange = load_robot(robot_name, camera_frame="flange")
    except UnknownNameError:  # a URDF without a flange frame: RIst from tool0
        flange = robot
    return EmulatedRobot(config, robot, flange)


def run_emulator(
    emulated: EmulatedRobot,
    target: tuple[str, int],
    *,
    duration_s: float | None = None,
    should_stop: Callable[[], bool] | None = None,
    bind_host: str = "127.0.0.1",
    rt_priority: int | None = None,
    phase_s: float = 0.0,
    cpu: int | None = None,
) -> EmulatorReport:
    """Run until RSI stops, ``duration_s`` has passed, or ``should_stop()`` (checked each
    cycle) says so; returns the robot's report. ``phase_s`` delays the first tick (two real
    controllers do not share a clock). A cycle left unanswered when ``should_stop()`` turns true
    during it is abandoned, not counted late (the server of a cell stops before its leader).
    ``cpu``: run on this CPU only."""
    if duration_s is not None and not (math.isfinite(duration_s) and duration_s > 0):
        raise InvalidInputError("duration_s", "a finite duration > 0 s (or none)", f"{duration_s}")
    if target[1] == 0:
        raise InvalidInputError("target", "the server's port (1..65535)", f"{target[0]}:0")
    T = emulated.period_s
    rtt = SampleRing(1 << 20)
    gc.collect()
    gc.freeze()
    try:
        with cpu_affinity(cpu):
            return _run(emulated, target, T, rtt, duration_s, should_stop, bind_host,
                        rt_priority, phase_s)
    finally:
        gc.unfreeze()


def _run(emulated: EmulatedRobot, target: tuple[str, int], T: float, rtt: SampleRing,
         duration_s: float | None, should_stop: Callable[[], bool] | None, bind_host: str,
         rt_priority: int | None, phase_s: float) -> EmulatorReport:
    with UdpEndpoint(bind_host, 0, timeout_s=T, timestamps=True) as ep, \
            realtime_priority(rt_priority):
        log.info("emulated robot at %s:%d -> %s:%d, %g ms cycle", *ep.address, *target,
                 T * 1e3)
        t0 = time.perf_counter() + phase_s
        k = 0
        while not emulated.stopped:
            if duration_s is not None and k * T >= duration_s:
                break
            if should_stop is not None and should_stop():
                break
            tick = t0 + k * T
            now = time.perf_counter()
            if now > tick + T:
                missed = int((now - tick) / T)
                emulated.skip_cycles(missed)
                k += missed
                continue
            if tick > now:
                time.sleep(tick - now)
            data = emulated.datagram()
            t_send = time.perf_counter_ns()
            t_send_wall = time.time_ns()
            ep.send(data, target)
            deadline = t_send / 1e9 + T  # a full cycle from the send, however late we woke
            deadline_wall = t_send_wall + int((deadline - t_send / 1e9) * 1e9)
            answered = False
            while True:
                remaining = deadline - time.perf_counter()
                if remaining <= 0:
                    break
                ep.settimeout(remaining)
                r = ep.recv()
                if r is None:
                    break
                arrived = r.t_kernel_ns if r.t_kernel_ns is not None else r.t_user_ns
                if arrived > deadline_wall:  # in the buffer in time for us, not for a robot
                    break
                if emulated.receive(r.data):
                    rtt.add(arrived - t_send_wall)
                    answered = True
                    break
            if not answered and should_stop is not None and should_stop():
                break  # the owner ended RSI during this cycle: abandoned, not a late answer
            emulated.end_cycle()
            k += 1
    report = dataclasses.replace(emulated.report(rtt.percentiles()), clock_start_s=t0)
    if report.fault:
        log.error("emulated robot fault: %s", report.fault)
    return report
