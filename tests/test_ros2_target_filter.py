"""What of an external ROS 2 target may reach the follower (stereotrack.ros2.target_filter):
floods, NaN, unknown frames and reordered samples dropped and counted, the rest transformed into
the follower's base frame; and the target source that reads the bridge's ring
(stereotrack.ros2.target_source): the newest sample, its age for the watchdog."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from stereotrack.errors import InvalidInputError
from stereotrack.recording.ring import SharedRing
from stereotrack.ros2.target_filter import DROP_REASONS, TargetFilter
from stereotrack.ros2.target_source import TARGET_ROW, Ros2Target

MS = 1_000_000


def T_base_world() -> np.ndarray:
    """The follower's base 1 m up and turned 90 deg about z in world: T_base_world its inverse."""
    T_wb = np.eye(4)
    T_wb[:3, :3] = [[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]]
    T_wb[:3, 3] = [0.0, 0.0, 1.0]
    return np.linalg.inv(T_wb)


def make(**kw) -> TargetFilter:
    return TargetFilter({"world": T_base_world(), "follower/base_link": np.eye(4)}, **kw)


def test_a_world_point_is_taken_in_the_follower_base_frame():
    f = make()
    p = f.take("world", (1.0, 2.0, 3.0), 0, 0)
    np.testing.assert_allclose(p, T_base_world()[:3, :3] @ [1.0, 2.0, 3.0] + T_base_world()[:3, 3])
    np.testing.assert_allclose(f.take("follower/base_link", (1.0, 2.0, 3.0), 0, 4 * MS),
                               [1.0, 2.0, 3.0])
    assert f.counts() == {"received": 2, "taken": 2, "dropped": dict.fromkeys(DROP_REASONS, 0)}


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
def test_non_finite_points_are_dropped(bad):
    f = make()
    assert f.take("world", (0.0, bad, 0.0), 0, 0) is None
    assert f.dropped["non_finite"] == 1 and f.taken == 0


@pytest.mark.parametrize("frame", ["", "nowhere", "follower/link_3", "World", "/world"])
def test_frames_the_cell_does_not_know_are_dropped(frame):
    f = make()
    assert f.take(frame, (1.0, 0.0, 0.0), 0, 0) is None
    assert f.dropped["unknown_frame"] == 1


def test_an_older_stamp_than_the_last_taken_is_dropped_a_zero_stamp_is_not_compared():
    f = make()
    assert f.take("world", (1.0, 0.0, 0.0), 2_000 * MS, 0) is not None
    assert f.take("world", (1.0, 0.0, 0.0), 1_000 * MS, 4 * MS) is None
    assert f.take("world", (1.0, 0.0, 0.0), 0, 8 * MS) is not None
    assert f.take("world", (1.0, 0.0, 0.0), 2_000 * MS, 12 * MS) is not None  # equal: taken
    assert f.dropped["reordered"] == 1


def test_a_flood_is_dropped_from_its_window_on_and_until_calm():
    f = make(max_rate_hz=1000.0, window=10, calm_s=0.25)
    t = 0
    taken = 0
    for _ in range(1000):  # 10 kHz
        t += MS // 10
        taken += f.take("world", (1.0, 0.0, 0.0), 0, t) is not None
    assert taken == 9 and f.dropped["flood"] == 991
    t += 100 * MS  # quiet, then 250 Hz: still within the calm time after the last flood sample
    assert f.take("world", (1.0, 0.0, 0.0), 0, t) is None
    for _ in range(200):
        t += 4 * MS
        f.take("world", (1.0, 0.0, 0.0), 0, t)
    assert f.take("world", (1.0, 0.0, 0.0), 0, t + 4 * MS) is not None  # calm again: taken


def test_a_flood_of_nan_counts_as_flood():
    f = make(window=2)
    f.take("world", (math.nan, 0.0, 0.0), 0, 0)
    f.take("world", (math.nan, 0.0, 0.0), 0, 1)
    assert f.dropped["non_finite"] == 1 and f.dropped["flood"] == 1


@settings(max_examples=50, deadline=None)
@given(st.lists(st.integers(2 * MS, 100 * MS), min_size=1, max_size=200))
def test_a_publisher_slower_than_the_limit_is_never_a_flood(gaps_ns):
    """At 2 kHz allowed, samples at least 2 ms apart (500 Hz or slower) are all taken."""
    f = make(max_rate_hz=2000.0)
    t = 0
    for gap in gaps_ns:
        t += gap
        assert f.take("world", (0.0, 0.0, 0.0), 0, t) is not None
    assert f.dropped["flood"] == 0


@pytest.mark.parametrize("kw", [{"max_rate_hz": 0.0}, {"max_rate_hz": math.nan},
                                {"window": 1}, {"window": 2.5}])
def test_bad_settings_are_refused(kw):
    with pytest.raises(InvalidInputError):
        make(**kw)


def test_the_source_takes_the_newest_row_and_ages_from_its_arrival():
    ring = SharedRing(8, TARGET_ROW)
    try:
        src = Ros2Target(ring)
        src.poll(0.0)
        assert src.position_at(0.0) is None and src.age_s(0.0) == math.inf
        ring.push((10.0, 1.0, 2.0, 3.0))
        ring.push((10.5, 4.0, 5.0, 6.0))
        src.poll(10.6)
        state = src.position_at(10.6)
        np.testing.assert_allclose(state.p_m, [4.0, 5.0, 6.0])
        assert state.p_dot_m_s is None
        assert src.age_s(10.6) == pytest.approx(0.1) and src.age_s(10.0) == 0.0
        assert ring.fill == 0 and src.samples_taken == 1
        src.poll(11.0)  # nothing new: the same sample, older
        assert src.age_s(11.0) == pytest.approx(0.5)
        assert src.summary() == {"ros2_target": {"rows_taken": 1}}
    finally:
        ring.close()


def test_the_source_polls_and_summarises_its_inner_source_too():
    class Inner:
        polled = 0

        def poll(self, t_s):
            self.polled += 1

        def filenos(self):
            return (7,)

        def summary(self):
            return {"received": 3}

        def close(self):
            self.closed = True

    ring = SharedRing(4, TARGET_ROW)
    try:
        inner = Inner()
        src = Ros2Target(ring, lambda: {"received": 5}, inner)
        src.poll(0.0)
        assert inner.polled == 1 and src.filenos() == (7,)
        assert src.summary() == {"ros2_target": {"rows_taken": 0, "received": 5}, "received": 3}
        src.close()
        assert inner.closed
    finally:
        ring.close()
