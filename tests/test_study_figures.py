"""A layout study's figures and score."""

from __future__ import annotations

import numpy as np
import pytest

from stereotrack.study.figures import judged_deg, placement_figures, run_figures, score


def _run(deg: np.ndarray, q_dot: float = 0.1):
    K = deg.size - 1
    t = np.arange(K + 1) * 0.01
    q = np.zeros((K + 1, 2))
    q[-20:, 0] = 1.0  # at the upper end for 0.2 s
    qd = np.full((K, 2), q_dot)
    return t, run_figures(t, judged_deg(t, np.radians(deg), 0.5), q, qd, np.full(K + 1, 0.3),
                          np.array([1.0, 1.0]), np.array([-1.0, -1.0]), np.array([1.0, 1.0]))


def test_a_run_s_figures():
    deg = np.linspace(0.0, 2.0, 101)
    t, f = _run(deg)
    tail = deg[t >= 0.5]
    assert f.max_deg == pytest.approx(2.0)
    assert f.rms_deg == pytest.approx(np.sqrt(np.mean(tail**2)))
    assert f.in_view_share == pytest.approx(np.mean(tail < 1.0))
    assert f.trap_s == pytest.approx(0.2)
    assert f.speed_limit_share == 0.0 and f.min_clearance_m == 0.3
    assert _run(deg, q_dot=1.0)[1].speed_limit_share == 1.0


def test_no_line_of_sight_counts_as_180_deg():
    t = np.arange(5) * 0.5
    assert judged_deg(t, np.array([0.0, np.nan, 0.1, np.nan, 0.0]), 0.5).tolist()[0] == 180.0


def test_the_score_is_1_at_best_and_0_in_contact_or_blind():
    assert score(1.0, 1.0, 0.5, 0, 10, 0.0, 0.0, 0) == 1.0
    assert score(1.0, 1.0, 0.0, 0, 10, 0.0, 0.0, 0) == 0.0
    assert score(0.0, 1.0, 0.5, 0, 10, 0.0, 0.0, 0) == 0.0
    assert score(1.0, 1.0, 0.025, 0, 10, 0.0, 0.0, 0) == pytest.approx(0.5)
    assert score(1.0, 1.0, 0.5, 5, 10, 1.0, 1.0, 10) == pytest.approx(0.5 * 0.5 / 4)


def test_a_placement_pools_its_paths():
    _, a = _run(np.full(101, 0.2))
    _, b = _run(np.full(101, 3.0))
    judged = [np.full(51, 0.2), np.full(51, 3.0)]
    f = placement_figures([a, b], judged, np.radians([0.5, 2.0]), 1)
    assert f.max_deg == pytest.approx(3.0) and f.in_view_share == 0.5 and f.pointable_share == 0.5
    assert f.trap_paths == 2 and f.singular_points == 1
    assert f.rms_deg == pytest.approx(np.sqrt((0.04 + 9.0) / 2))


def test_a_blocked_line_of_sight_is_not_in_view_and_counts_in_the_blocked_share():
    deg = np.full(101, 0.2)
    t = np.arange(101) * 0.01
    judged = judged_deg(t, np.radians(deg), 0.5)
    blocked = np.zeros(judged.size, dtype=bool)
    blocked[:30] = True
    f = run_figures(t, judged, np.zeros((101, 2)), np.zeros((100, 2)), np.full(101, 0.3),
                    np.ones(2), -np.ones(2), np.ones(2), blocked, np.full(101, 0.1))
    assert f.sight_blocked_share == pytest.approx(30 / judged.size)
    assert f.in_view_share == pytest.approx(1.0 - 30 / judged.size)
    assert f.pedestal_clearance_m == 0.1 and f.min_clearance_m == 0.1  # the nearer of the two
    _, clear = _run(deg)
    assert clear.sight_blocked_share == 0.0 and clear.pedestal_clearance_m == np.inf
    p = placement_figures([f, clear], [judged, judged], np.radians([0.5]), 0, "cell/wall")
    assert p.sight_blocked_share == pytest.approx(15 / judged.size)
    assert p.sight_blocked_share_max == pytest.approx(30 / judged.size)
    assert p.pedestal_clearance_m == 0.1 and p.sight_blocker == "cell/wall"
    assert p.in_view_share == pytest.approx(1.0 - 15 / judged.size)
