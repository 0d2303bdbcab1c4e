"""Real-time settings (CPU latency request, SCHED_FIFO) and the stall witness."""

from __future__ import annotations

import logging
import struct
import time

import pytest

from stereotrack.errors import InvalidInputError
from stereotrack.rsi.realtime import cpu_affinity, cpu_latency_request, realtime_priority
from stereotrack.rsi.stall_watch import Stall, StallReport, late_in_stalls, watch_stalls


def test_cpu_latency_request_writes_the_value_and_holds_the_file_in_the_block(tmp_path):
    device = tmp_path / "cpu_dma_latency"
    device.write_bytes(b"")
    with cpu_latency_request(25, device=str(device)) as held:
        assert held
        assert struct.unpack("i", device.read_bytes()) == (25,)


def test_cpu_latency_request_none_asks_nothing(tmp_path):
    with cpu_latency_request(None, device=str(tmp_path / "absent")) as held:
        assert not held


def test_cpu_latency_request_without_the_device_warns_and_runs(tmp_path, caplog):
    ran = False
    with caplog.at_level(logging.WARNING), \
            cpu_latency_request(0, device=str(tmp_path / "absent")) as held:
        ran = True
    assert ran and not held
    assert "could not request a CPU latency" in caplog.text


@pytest.mark.parametrize("bad", [-1, 1.5, "0"])
def test_cpu_latency_request_rejects_a_bad_value(bad):
    with pytest.raises(InvalidInputError), cpu_latency_request(bad):
        pass


@pytest.mark.parametrize("bad", [0, 100, 1.0])
def test_realtime_priority_rejects_a_bad_priority(bad):
    with pytest.raises(InvalidInputError), realtime_priority(bad):
        pass


def test_realtime_priority_none_changes_nothing():
    with realtime_priority(None) as on:
        assert not on


def test_cpu_affinity_pins_in_the_block_and_restores_after():
    import os

    before = os.sched_getaffinity(0)
    cpu = min(before)
    with cpu_affinity(cpu) as pinned:
        assert pinned and os.sched_getaffinity(0) == {cpu}
    assert os.sched_getaffinity(0) == before
    with cpu_affinity(None) as pinned:
        assert not pinned and os.sched_getaffinity(0) == before
    with pytest.raises(InvalidInputError), cpu_affinity(max(before) + 1000):
        pass
    with pytest.raises(InvalidInputError), cpu_affinity(-1):
        pass
    assert os.sched_getaffinity(0) == before


def test_stall_watch_sees_a_stall_of_its_own_process():
    """A stall is a wake-up later than the threshold: block the witness's own thread by
    stopping it between ticks (should_stop runs each tick; a 30 ms pause there is a stall)."""
    paused = []

    def stop_after_a_pause() -> bool:
        if not paused and time.perf_counter() - start > 0.05:
            paused.append(time.perf_counter())
            time.sleep(0.03)
        return False

    start = time.perf_counter()
    report = watch_stalls(0.15, period_s=0.001, threshold_s=0.005, should_stop=stop_after_a_pause)
    big = [s for s in report.stalls if s.late_ms > 20.0]
    assert len(big) == 1
    # the tick after the pause began, on the witness's own clock origin
    assert 0.0 <= report.clock_start_s + big[0].t_s - paused[0] <= 0.0015
    assert report.longest_ms >= 25.0
    assert report.to_dict()["count"] == len(report.stalls)


def test_stall_watch_stops_when_asked():
    t = time.perf_counter()
    report = watch_stalls(10.0, should_stop=lambda: time.perf_counter() - t > 0.05)
    assert report.duration_s < 1.0


def test_late_cycles_are_lined_up_with_stalls_on_one_clock():
    stalls = (StallReport(0.001, 0.001, 60.0, (Stall(10.0, 20.0, 0),), clock_start_s=100.0),)
    # the stall runs from 110.000 to 110.020 s; margin one 4 ms cycle
    late = [109.990, 109.997, 110.010, 110.023, 110.030, 50.0]
    assert late_in_stalls(late, stalls, margin_s=0.004) == 3
    assert late_in_stalls(late, (), margin_s=0.004) == 0


def _robot_report(late_at_s, overruns=0, clock_start_s=100.0):
    from stereotrack.rsi.emulated_robot import EmulatorReport

    return EmulatorReport(cycles=15000, valid_answers=15000 - len(late_at_s), invalid_answers=0,
                          late=len(late_at_s), max_consecutive_late=1, stop_reason=None,
                          fault=None, max_speed_ratio=0.1, max_accel_ratio=0.1,
                          q_final_deg=(0.0,) * 6, correction_deg=(0.0,) * 6,
                          window_saturations=0, overruns=overruns,
                          late_at_s=tuple(late_at_s), clock_start_s=clock_start_s)


@pytest.mark.parametrize(("follower_late", "all_in"), [
    ((), True), ((10.004, 10.012), True), ((10.004, 30.0), False)])
def test_cell_checks_attribute_late_packets_to_witnessed_stalls(follower_late, all_in):
    from types import SimpleNamespace

    from stereotrack.rsi.cell import CellConfig, CellReport

    stall = StallReport(0.001, 0.001, 60.0, (Stall(10.0, 15.0, 1),), clock_start_s=100.0)
    server = SimpleNamespace(reply_latency=SimpleNamespace(p99_us=300.0))
    report = CellReport(CellConfig(), server, _robot_report(follower_late),
                        _robot_report((10.008,), overruns=1), (), {}, (stall,))
    checks = report.checks()
    assert checks["every late packet within a machine stall (independent witness)"] is all_in
    assert checks["no late packet counted by the robots"] is False  # the leader's one
    assert report.late_in_stalls()["leader"] == 1
    no_witness = CellReport(CellConfig(), server, _robot_report(follower_late),
                            _robot_report(()), (), {}, ())
    assert no_witness.checks()[
        "every late packet within a machine stall (independent witness)"] is (not follower_late)
