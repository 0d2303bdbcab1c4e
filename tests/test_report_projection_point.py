"""Report section 6 (near the projection point, Section VII) at the small size."""

from __future__ import annotations

import math

import numpy as np
import pytest

from stereotrack.analysis.projection_point import eq32_limit
from stereotrack.report.projection_point import (
    Q_DEG,
    factored_E_from_task,
    printed_eq32,
    run,
)
from stereotrack.robot import load_robot


@pytest.fixture(scope="module")
def section(tmp_path_factory):
    return run(tmp_path_factory.mktemp("projection_point"), "small")


def test_section_agrees_with_two_figures(section):
    assert section.title.startswith("6. ")
    assert section.agrees, section.verdict
    assert len(section.figures) == 2
    assert all(f.exists() and f.stat().st_size > 1000 for f in section.figures)
    assert "overflows" in section.verdict


def test_joint_speeds_vanish_like_sqrt(section):
    n = section.numbers
    for key in ("speed_slope", "random_speed_slope"):
        assert 0.49 < n[f"{key}_min"] <= n[f"{key}_max"] < 0.51
    assert n["speed_at_smallest_c_max"] < 1e-5 < 0.1 < n["speed_at_largest_c_min"]
    assert n["sigma_min_factored_jacobian_min"] > 0.05
    assert n["plain_vs_factored_relative_difference_max"] < 1e-6


def test_factored_limit_depends_on_the_approach_angle(section):
    n = section.numbers
    assert n["limit_error_over_sqrt_c_max"] < 10.0
    assert n["limit_error_at_smallest_c_max"] < 1e-5
    assert n["limit_spread_measured"] > 1.0
    assert n["limit_spread_measured"] == pytest.approx(n["limit_spread_formula"], abs=1e-5)
    assert n["task_route_vs_eq41_max"] < 1e-8
    assert n["eq32_printed_error_at_1m"] < 1e-5
    assert n["eq32_printed_error_at_d"] > 0.1


def test_plain_form_is_finite_but_inaccurate_at_1e_12_and_undefined_at_0(section):
    n = section.numbers
    assert n["factored_finite_at_1e-12"] and n["factored_finite_at_exact_0"]
    assert n["exact_0_cases"] >= 1
    assert n["factored_joint_speed_at_1e-12_max"] < 1e-4
    assert n["plain_task_refuses_at_1e-12"]
    assert n["plain_raw_finite_at_1e-12"] and not n["plain_form_overflows_at_1e-12"]
    assert 1e15 < n["plain_raw_dpsi_dy_max_abs_at_1e-12"]
    assert 1e20 < n["plain_raw_gram_max_abs_at_1e-12"] < 1e30
    assert all(1e-7 < r < 1e-2 for r in n["plain_raw_relative_difference_at_1e-12"])
    assert not n["plain_raw_finite_at_exact_0"]


@pytest.mark.parametrize("theta", np.linspace(0.0, math.pi, 7))
def test_printed_eq32_is_half_our_limit_at_unit_distance(theta):
    np.testing.assert_allclose(eq32_limit(theta, 1.0) / 2.0, printed_eq32(theta), atol=1e-15)
    assert not np.allclose(eq32_limit(theta, 1.5) / 2.0, printed_eq32(theta), atol=1e-3)


def test_factored_E_from_the_task_matches_eq41_and_tends_to_eq32():
    robot = load_robot("kr16_2")
    q = np.radians(Q_DEG["B"])
    for c in (1e-2, 1e-6, 1e-10):
        E_task, E_formula, c_got = factored_E_from_task(robot, q, 0.8, c, 1.5)
        assert c_got == pytest.approx(c, rel=1e-4)
        np.testing.assert_allclose(E_task, E_formula, atol=1e-10)
        assert np.max(np.abs(E_task - eq32_limit(0.8, 1.5))) < 4 * math.sqrt(c)
