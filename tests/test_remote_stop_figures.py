"""The braking bound of a stop: the reach while the hold is on its way (speed growing by the
set-point acceleration at most, up to the top speed), checked against integration."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from stereotrack.remote.stop_figures import reach_m


@settings(max_examples=200, deadline=None)
@given(v0=st.floats(0, 1), a=st.floats(0, 5), v_max=st.floats(0.01, 1), t=st.floats(0, 2))
def test_reach_is_the_integral_of_the_fastest_allowed_speed(v0, a, v_max, t):
    ts = np.linspace(0.0, t, 4001)
    v = np.where(v0 >= v_max, v0, np.minimum(v0 + a * ts, max(v_max, v0)))
    x = float(np.trapezoid(v, ts))
    assert reach_m(v0, a, v_max, t) == pytest.approx(x, rel=1e-4, abs=1e-7)


def test_steady_speed_is_the_dry_runs_bound():
    assert reach_m(0.3, 0.0, 0.5, 0.24) == pytest.approx(0.3 * 0.24)
    assert reach_m(0.5, 2.0, 0.5, 0.24) == pytest.approx(0.5 * 0.24)
