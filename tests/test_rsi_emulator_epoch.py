"""The emulated robots' clock from a shared epoch: ticks at ``epoch + phase + k T`` whenever a
process starts, so that the cell's two robots keep exactly half a cycle apart."""

from __future__ import annotations

import math
import time

from hypothesis import given, settings
from hypothesis import strategies as st

from stereotrack.rsi.emulation.emulator import first_tick


@settings(max_examples=60, deadline=None)
@given(period_s=st.sampled_from([0.004, 0.012]), phase=st.floats(0.0, 0.999),
       ago_s=st.floats(-0.5, 50.0))
def test_the_first_tick_is_on_the_epochs_grid_and_not_before_now(period_s, phase, ago_s):
    phase_s = phase * period_s
    before = time.perf_counter()
    epoch_s = before - ago_s
    t0 = first_tick(period_s, phase_s, epoch_s)
    k = (t0 - epoch_s - phase_s) / period_s
    assert abs(k - round(k)) < 1e-6 and round(k) >= 0
    assert t0 >= before - 1e-9
    assert t0 < max(time.perf_counter(), epoch_s + phase_s) + period_s + 1e-9


def test_two_robots_started_apart_keep_their_phase():
    """A follower (phase 0) and a leader (phase T/2) whose processes start 7.3 ms apart."""
    T = 0.004
    epoch = time.perf_counter()
    f = first_tick(T, 0.0, epoch)
    time.sleep(0.0073)
    lead = first_tick(T, T / 2, epoch)
    assert math.isclose((lead - f) % T, T / 2, abs_tol=1e-9)
    assert first_tick(T, 0.001, None) >= epoch + 0.001  # no epoch: the phase from now
