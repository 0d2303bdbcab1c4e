"""CPU time of a run: exact per process (schedstat), tick-sampled for the machine."""

from __future__ import annotations

import os
import time

from stereotrack.rsi.timing.cpu_usage import cpu_usage, snapshot


def _spin_cpu(cpu_s: float) -> None:
    """Spin until this process has had ``cpu_s`` of CPU (however long a loaded machine takes)."""
    end = time.process_time() + cpu_s
    while time.process_time() < end:
        pass


def test_a_spinning_process_is_its_cpu_time_and_a_sleeping_one_almost_none():
    pids = {"me": os.getpid()}
    cpu0, a = time.process_time(), snapshot(pids)
    _spin_cpu(0.3)
    b, cpu1 = snapshot(pids), time.process_time()
    time.sleep(0.3)
    c = snapshot(pids)
    spinning = cpu_usage(a, b)
    sleeping = cpu_usage(b, c)
    # schedstat's CPU time equals the kernel's own count for this process (its ticks: 10 ms)
    got_s = b.process_cpu_s["me"] - a.process_cpu_s["me"]
    assert abs(got_s - (cpu1 - cpu0)) < 0.03, (got_s, cpu1 - cpu0)
    assert 0.0 < spinning["me_core_fraction"] <= 1.05
    assert sleeping["me_core_fraction"] < 0.05
    assert 0.0 <= spinning["cpu_busy_fraction"] <= 1.0
    assert 0.0 <= spinning["cpu_steal_fraction"] <= 1.0


def test_a_process_that_is_gone_is_left_out():
    pids = {"gone": 2**22 + 12345}  # above the default pid_max: no such process
    a = snapshot(pids)
    b = snapshot(pids)
    assert a.process_cpu_s == {"gone": None}
    assert "gone_core_fraction" not in cpu_usage(a, b)
