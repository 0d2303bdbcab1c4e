"""Report section 4 (singularities, Sections IV, VI, Proposition 1) at the small size."""

from __future__ import annotations

import math

import numpy as np
import pytest

from stereotrack.analysis.singularity import singular_view_point
from stereotrack.line_of_sight import line_of_sight
from stereotrack.report.singularities import (
    NAMED_DEG,
    converse_trials,
    direct_view_matrices,
    isolation_profile,
    run,
)
from stereotrack.robot import load_robot
from stereotrack.tasks import StereographicTask


@pytest.fixture(scope="module")
def robot():
    return load_robot("kr16_2")


@pytest.fixture(scope="module")
def section(tmp_path_factory):
    return run(tmp_path_factory.mktemp("singularities"), "small")


def test_section_agrees_and_states_the_converse(section):
    assert section.title.startswith("4. ")
    assert section.agrees, section.verdict
    assert section.numbers["converse_holds"] is True
    assert "does not go both ways" in section.verdict
    assert len(section.figures) == 1
    assert all(f.exists() and f.stat().st_size > 1000 for f in section.figures)
    assert "| kind |" in section.measured and "p_s [m]" in section.measured


def test_E_has_rank_two_except_at_the_projection_point(section):
    n = section.numbers
    assert n["E_random_samples"] >= 1000
    assert n["E_condition_max_random"] < 1 + 1e-9
    assert n["E_singular_value_formula_error_max"] < 1e-9
    assert n["E_condition_max_to_1e-10"] < 1 + 1e-6
    assert n["factored_E_condition_max"] < 1 + 1e-9
    assert n["E_at_projection_point"].startswith("undefined")
    assert n["factored_E_sigma_min_at_projection_point"] > 1.0
    assert n["Jt_bound_min"] >= 1.0 - 1e-9


def test_search_finds_singular_view_points(section):
    n = section.numbers
    assert n["search_found"] >= 8 and n["search_defined"] >= 5
    assert "wrist" in n["search_kinds"]
    assert n["sigma_ratio_at_view_point_max"] < 1e-10
    assert n["sigma_min_perturbed_p_min"] > 1e-4
    assert n["sigma_min_perturbed_q_min"] > 1e-4
    assert n["converse_counterexamples"] == 0
    assert all(a == pytest.approx(-math.degrees(math.atan2(0.035, 0.67)), abs=1e-3)
               for a in n["elbow_A3_deg"])
    assert n["wrist_other_forearm_miss_m"] < 1e-9
    assert 0.95 < n["isolation_slope_min"] <= n["isolation_slope_max"] < 1.05
    named = n["named_sigma_min_at_view_point"]
    assert named["elbow (A3 = -2.99 deg)"] < 1e-10
    assert named["regular"] is None and named["wrist A5 = 0, A4 = 30"] is None


def test_converse_holds_for_random_rank5_jacobians_and_control_fails():
    ok = converse_trials(60, seed=3)
    assert np.isfinite(ok).sum() >= 50 and np.nanmax(ok) < 1e-10
    control = converse_trials(60, seed=3, orthogonal=False)
    assert np.nanmin(control) > 1e-6


def test_direct_E_times_NJ_is_the_task_jacobian(robot):
    rng = np.random.default_rng(7)
    task = StereographicTask()
    for _ in range(10):
        q = rng.uniform(robot.lower_rad, robot.upper_rad)
        cam = robot.camera_state(q)
        los = line_of_sight(cam, cam.x_world_m + rng.normal(size=3))
        if los.y[2] < -0.9:
            continue
        RT = cam.R_world_camera.T
        NJ = np.vstack([RT @ cam.J_world[:3], RT @ cam.J_world[3:]])
        E = direct_view_matrices(los.y[None, :], np.array([los.distance_m]))[0]
        np.testing.assert_allclose(E @ NJ, task.evaluate(los).jacobian, rtol=1e-9, atol=1e-9)


def test_isolation_profile_is_linear_at_the_elbow_view_point(robot):
    q = np.radians(NAMED_DEG["elbow (A3 = -2.99 deg)"])
    sv = singular_view_point(robot, q)
    prof = isolation_profile(robot, q, sv.view_point_m, np.array([0.3, -0.5, 0.8]),
                             np.array([0.0, 1e-7, 1e-6, 1e-5]))
    assert prof[0] < 1e-12
    np.testing.assert_allclose(prof[2:] / prof[1:-1], 10.0, rtol=1e-3)
