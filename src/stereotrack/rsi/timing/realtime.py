"""Real-time settings for the server and the emulated robots: scheduling and CPU idle states.

An RSI answer must arrive within the cycle; on a machine shared with other work, an ordinary
process can be kept off the CPU for milliseconds. ``realtime_priority(n)`` runs the block with
the first-in-first-out real-time policy at priority n (1..99; needs root or CAP_SYS_NICE), so the
process preempts ordinary ones as soon as its datagram arrives. The processes here sleep in
select/recv between datagrams, and Linux caps real-time tasks at 95% of a CPU by default, so
this cannot lock up the machine.

A process that sleeps between datagrams also lets its CPU go idle, and waking an idle CPU takes
time: on this kind of virtual machine (KVM, the ``haltpoll`` idle driver) a halted virtual CPU
takes 2-5 ms to run again dozens of times a minute, enough to miss a 4 ms cycle.
``cpu_latency_request(0)`` holds a PM QoS request on ``/dev/cpu_dma_latency`` for the block (as
``cyclictest`` does): the kernel keeps the CPUs in their shallowest idle state (polling), which
costs power (on a virtual machine: the host's CPU time), not CPU time for other processes. The
request is system-wide and ends when the file is closed (also when the process dies).

``cpu_affinity(n)`` keeps the calling thread on CPU n for the block (as on a core set aside for it):
the kernel then places other work on the other CPUs. ``keep_off_cpu(n, who)`` pins a helper
process (the recorder's writer, the video) to every CPU but n, for good.

Where a setting is not available (not Linux, not permitted) it logs a warning and the block
runs as before.
"""

from __future__ import annotations

import logging
import math
import os
import struct
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass

from stereotrack.errors import InvalidInputError

__all__ = ["CPU_LATENCY_DEVICE", "MAX_CPU_LATENCY_US", "RealtimeSettings", "check_cpu",
           "check_cpu_latency", "check_rt_priority", "cpu_affinity", "cpu_latency_request",
           "keep_off_cpu", "realtime_priority"]

log = logging.getLogger(__name__)

CPU_LATENCY_DEVICE = "/dev/cpu_dma_latency"


def check_rt_priority(priority: int | None) -> None:
    """Refuse a SCHED_FIFO priority that is not None or an integer 1..99."""
    if priority is not None and not (isinstance(priority, int) and 1 <= priority <= 99):
        raise InvalidInputError("rt priority", "an integer 1..99", repr(priority))


@contextmanager
def realtime_priority(priority: int | None) -> Iterator[bool]:
    """SCHED_FIFO at ``priority`` inside the block (None: unchanged). Yields whether it is on."""
    if priority is None:
        yield False
        return
    check_rt_priority(priority)
    if not hasattr(os, "sched_setscheduler"):
        log.warning("real-time scheduling is not available on this platform")
        yield False
        return
    previous_policy = os.sched_getscheduler(0)
    previous_param = os.sched_getparam(0)
    try:
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(priority))
        switched = True
    except OSError as exc:
        log.warning("could not switch to SCHED_FIFO %d: %s", priority, exc)
        switched = False
    if not switched:  # outside the except: an error in the block is not chained to this one
        yield False
        return
    try:
        yield True
    finally:
        os.sched_setscheduler(0, previous_policy, previous_param)


MAX_CPU_LATENCY_US = 2**31 - 1
"""The largest request the kernel's 32-bit value holds."""


def check_cpu_latency(latency_us: int | None) -> None:
    """Refuse a CPU latency request that is not None or an integer 0..MAX_CPU_LATENCY_US."""
    if latency_us is not None and not (
            isinstance(latency_us, int) and not isinstance(latency_us, bool)
            and 0 <= latency_us <= MAX_CPU_LATENCY_US):
        raise InvalidInputError("CPU latency", f"an integer number of microseconds "
                                f"0..{MAX_CPU_LATENCY_US} (or none)", repr(latency_us))


def check_cpu(cpu: int | None) -> None:
    """Refuse a CPU that is not None or one this process may run on."""
    if cpu is None:
        return
    cpus = os.sched_getaffinity(0) if hasattr(os, "sched_getaffinity") else None
    if not (isinstance(cpu, int) and not isinstance(cpu, bool) and cpu >= 0
            and (cpus is None or cpu in cpus)):
        raise InvalidInputError("cpu", "one of this process's CPUs"
                                + ("" if cpus is None else f" {sorted(cpus)}"), repr(cpu))


@contextmanager
def cpu_latency_request(latency_us: int | None,
                        device: str = CPU_LATENCY_DEVICE) -> Iterator[bool]:
    """Ask the kernel to keep CPU wake-up latency at most ``latency_us`` inside the block (None:
    no request). Yields whether the request is held."""
    if latency_us is None:
        yield False
        return
    check_cpu_latency(latency_us)
    fd: int | None = None
    try:
        fd = os.open(device, os.O_WRONLY)
        os.write(fd, struct.pack("i", latency_us))
    except OSError as exc:
        log.warning("could not request a CPU latency of %d us (%s): %s", latency_us, device, exc)
        if fd is not None:
            os.close(fd)
            fd = None
    if fd is None:  # outside the except: an error in the block is not chained to this one
        yield False
        return
    try:
        yield True
    finally:
        os.close(fd)


@contextmanager
def cpu_affinity(cpu: int | None) -> Iterator[bool]:
    """Run the calling thread (the whole process, when it has one thread) on CPU ``cpu`` inside
    the block (None: unchanged). Yields whether it is pinned."""
    if cpu is None:
        yield False
        return
    check_cpu(cpu)
    if not hasattr(os, "sched_setaffinity"):
        log.warning("CPU affinity is not available on this platform")
        yield False
        return
    previous = os.sched_getaffinity(0)
    os.sched_setaffinity(0, {cpu})
    try:
        yield True
    finally:
        os.sched_setaffinity(0, previous)


def keep_off_cpu(cpu: int | None, who: str) -> tuple[int, ...] | None:
    """Pin the calling process (its threads and the children it starts later) to every CPU it
    may use but ``cpu``, the server's (None: unchanged). Returns the CPUs it is pinned to, or
    None where it is not (not pinned asked for, not available, no other CPU: a warning naming
    ``who``)."""
    if cpu is None:
        return None
    if not hasattr(os, "sched_setaffinity"):
        log.warning("%s: CPU affinity is not available on this platform: it may share the "
                    "server's CPU %d", who, cpu)
        return None
    others = sorted(os.sched_getaffinity(0) - {cpu})
    if not others:
        log.warning("%s: no CPU besides the server's CPU %d: it shares it", who, cpu)
        return None
    try:
        os.sched_setaffinity(0, others)
    except OSError as exc:
        log.warning("%s: could not pin it to CPUs %s: %s", who, others, exc)
        return None
    return tuple(others)


@dataclass(frozen=True)
class RealtimeSettings:
    """The real-time settings of a command that runs the RSI loop (``--rt-priority``,
    ``--poll-ahead-ms``, ``--cpu-latency-us``, ``--cpu``): the server applies all four
    (:class:`stereotrack.rsi.pc.server.ServerOptions`), emulated robots the priority and the CPU
    (:func:`stereotrack.rsi.emulation.emulator.run_emulator`)."""

    rt_priority: int | None = None
    """SCHED_FIFO priority 1..99 (None: ordinary scheduling)."""
    poll_ahead_s: float = 0.0
    """The server polls instead of sleeping from this long before a datagram is due."""
    cpu_latency_us: int | None = 0
    """The CPU wake-up latency request while serving (None: no request)."""
    cpu: int | None = None
    """Run on this CPU only (None: wherever the kernel puts it)."""

    def __post_init__(self) -> None:
        check_rt_priority(self.rt_priority)
        if not (math.isfinite(self.poll_ahead_s) and self.poll_ahead_s >= 0):
            raise InvalidInputError("poll_ahead_s", "a finite time >= 0 s", f"{self.poll_ahead_s}")
        check_cpu_latency(self.cpu_latency_us)
        check_cpu(self.cpu)
