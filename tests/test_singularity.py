"""Singularities of the stereographic task Jacobian (Sections IV, VI, Proposition 1)."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from stereotrack.analysis.singularity import (
    factored_view_matrix,
    singular_view_point,
    tangent_basis,
    task_jacobian_singular_values,
    verify_singular_view_point,
    view_matrix,
)
from stereotrack.analysis.singularity_search import (
    classify_singularity,
    find_singular_configurations,
)
from stereotrack.cli.main import COMMANDS, main
from stereotrack.errors import TaskUndefinedError
from stereotrack.line_of_sight import line_of_sight, skew
from stereotrack.robot import load_robot
from stereotrack.tasks import StereographicTask

ELBOW_A3_RAD = -math.atan2(0.035, 0.67)  # W on the line through the axes 2 and 3


@pytest.fixture(scope="module")
def robot():
    return load_robot("kr16_2")


@pytest.fixture(scope="module")
def found(robot):
    return find_singular_configurations(robot, n_samples=2, seed=0)


def _unit_y(phi: float, theta: float) -> np.ndarray:
    return np.array([math.sin(phi) * math.cos(theta), math.sin(phi) * math.sin(theta),
                     math.cos(phi)])


def _axes(robot, q):
    """Joint axis points and directions (world) from the link frames and J's angular rows."""
    pos = robot.frame_positions(q)
    points = np.array([pos[f"link_{i}"] for i in range(1, 7)])
    return points, robot.camera_state(q).J_world[3:].T


def _foot(x, point, direction):
    d = direction / np.linalg.norm(direction)
    return point + ((x - point) @ d) * d


angles = st.tuples(st.floats(0.0, math.pi - 1e-5), st.floats(-math.pi, math.pi))


# -- E (eq 20, 21, 41) ----------------------------------------------------------------------
@given(angles)
def test_tangent_basis_is_right_handed_orthonormal(a):
    y = _unit_y(*a)
    v1, v2 = tangent_basis(y)
    B = np.column_stack([v1, v2, y])
    np.testing.assert_allclose(B.T @ B, np.eye(3), atol=1e-9)
    np.testing.assert_allclose(np.cross(v1, v2), y, atol=1e-9)


@given(angles, st.floats(0.05, 20.0))
def test_E_has_orthogonal_rows_of_equal_norm(a, d):
    """E E^T = (4/c^2)(1 + 1/d^2) I: rank 2 and condition number 1 wherever c = 1 + y3 > 0."""
    y = _unit_y(*a)
    c = 1.0 + y[2]
    E = factored_view_matrix(y, d) / c
    np.testing.assert_allclose(E @ E.T * c * c / 4.0, (1.0 + 1.0 / d**2) * np.eye(2),
                               rtol=1e-9, atol=1e-9)
    s = np.linalg.svd(E, compute_uv=False)
    assert s[1] > 0.0 and s[0] / s[1] == pytest.approx(1.0, rel=1e-6)


@settings(max_examples=30)
@given(angles, st.floats(0.3, 5.0))
def test_E_is_dpsi_dy_times_scaled_S2_and_S(a, d):
    """Eq 20 with 1/d on the S(y)^2 block (the paper prints it on the S(y) block)."""
    y = _unit_y(*a)
    c = 1.0 + y[2]
    if c < 1e-6:
        return
    dpsi = 2.0 * np.array([[1 / c, 0, -y[0] / c**2], [0, 1 / c, -y[1] / c**2]])
    S = skew(y)
    np.testing.assert_allclose(view_matrix(y, d), dpsi @ np.hstack([S @ S / d, S]),
                               rtol=1e-7, atol=1e-7 / c)


def test_E_N_J_is_the_task_jacobian_and_eq21_as_printed_is_not(robot):
    rng = np.random.default_rng(3)
    task = StereographicTask()
    for _ in range(10):
        q = rng.uniform(robot.lower_rad, robot.upper_rad)
        cam = robot.camera_state(q)
        p = cam.x_world_m + rng.normal(size=3) * 1.5
        los = line_of_sight(cam, p)
        if los.y[2] < -0.9:
            continue
        RT = cam.R_world_camera.T
        NJ = np.vstack([RT @ cam.J_world[:3], RT @ cam.J_world[3:]])
        E = view_matrix(los.y, los.distance_m)
        Jt = task.evaluate(los).jacobian
        np.testing.assert_allclose(E @ NJ, Jt, rtol=1e-9, atol=1e-9)
        v1, v2 = tangent_basis(los.y)
        k = 1.0 / los.distance_m
        printed = 2 / (1 + los.y[2]) * np.array([np.r_[v1, k * v2], np.r_[v2, -k * v1]])
        assert not np.allclose(printed @ NJ, Jt, rtol=1e-3)


def test_E_is_undefined_at_the_projection_point_and_factored_E_is_not():
    y = np.array([0.0, 0.0, -1.0])
    with pytest.raises(TaskUndefinedError):
        view_matrix(y, 1.0)
    assert np.all(np.isfinite(factored_view_matrix(y, 1.0)))


# -- Proposition 1 --------------------------------------------------------------------------
def _check_singular_at_view_point(robot, q, p_s):
    check = verify_singular_view_point(robot, q, p_s, n_directions=8)
    assert check.sigma_min_at_view_point < 1e-10 * check.sigma_max_at_view_point
    assert check.sigma_min_perturbed_p_min > 1e6 * check.sigma_min_at_view_point
    assert check.sigma_min_perturbed_p_min > 1e-4
    assert check.sigma_min_perturbed_q_min > 1e-4
    return check


def test_full_rank_configuration_has_no_view_point(robot):
    sv = singular_view_point(robot, np.radians([10, -80, 100, 20, 30, 40]))
    assert sv.jacobian_rank == 6 and sv.view_point_m is None and sv.nu is None


def test_elbow_singularity_view_point_is_foot_on_axis_2_3_line(robot):
    q = np.array([math.radians(20), math.radians(-60), ELBOW_A3_RAD, math.radians(40),
                  math.radians(50), math.radians(10)])
    sv = singular_view_point(robot, q)
    assert sv.jacobian_rank == 5 and abs(sv.cos_nu1_nu2) < 1e-9
    assert classify_singularity(robot, q) == "elbow"
    points, _ = _axes(robot, q)
    np.testing.assert_allclose(sv.view_point_m, _foot(sv.x_world_m, points[1],
                                                      points[2] - points[1]), atol=1e-9)
    assert sv.distance_m == pytest.approx(np.linalg.norm(sv.view_point_m - sv.x_world_m))
    _check_singular_at_view_point(robot, q, sv.view_point_m)
    # nu and -nu, and any scale, give the same point (eq 26 is homogeneous of degree 0)
    nu1, nu2 = sv.nu[:3], sv.nu[3:]
    for s in (-1.0, 7.0):
        p = sv.x_world_m + np.cross(s * nu1, s * nu2) / (s * s * nu1 @ nu1)
        np.testing.assert_allclose(p, sv.view_point_m, atol=1e-12)


def test_shoulder_singularity_view_point_is_foot_on_line_through_W_along_axis_2(robot):
    def wx(a2):
        return robot.frame_positions(np.radians([0, a2, 60, 30, 45, 0]))["link_5"][0]

    lo, hi = -140.0, -125.0
    assert wx(lo) * wx(hi) < 0
    for _ in range(80):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if wx(mid) * wx(lo) > 0 else (lo, mid)
    q = np.radians([0, lo, 60, 30, 45, 0])
    assert "shoulder" in classify_singularity(robot, q)
    sv = singular_view_point(robot, q)
    assert sv.jacobian_rank == 5 and sv.view_point_m is not None
    points, axes = _axes(robot, q)
    np.testing.assert_allclose(sv.view_point_m, _foot(sv.x_world_m, points[4], axes[1]),
                               atol=1e-7)
    _check_singular_at_view_point(robot, q, sv.view_point_m)


def test_generic_wrist_singularity_has_no_view_point(robot):
    q = np.radians([0, -90, 90, 30, 0, 0])
    sv = singular_view_point(robot, q)
    assert sv.jacobian_rank == 5 and sv.view_point_m is None
    assert abs(sv.cos_nu1_nu2) > 0.1
    # the contrapositive: Jt keeps rank 2 for every target tried
    rng = np.random.default_rng(0)
    x = sv.x_world_m
    for p in x + rng.normal(size=(200, 3)):
        s = task_jacobian_singular_values(robot, q, p)
        assert s is None or s[1] > 1e-4 * s[0]


@pytest.mark.parametrize("a4_deg", [90.0, -90.0, 270.0])
def test_wrist_singularity_at_a4_90_has_view_point_on_axis_2_3_line(robot, a4_deg):
    q = np.radians([30, -100, 40, a4_deg, 0, 20])
    sv = singular_view_point(robot, q)
    assert sv.view_point_m is not None
    points, _ = _axes(robot, q)
    np.testing.assert_allclose(sv.view_point_m, _foot(sv.x_world_m, points[1],
                                                      points[2] - points[1]), atol=1e-9)
    _check_singular_at_view_point(robot, q, sv.view_point_m)


def test_wrist_singularity_at_a4_0_view_point_where_forearm_crosses_axis_1(robot):
    # forearm pointing back over the base: the crossing is ahead of the camera (y3 = +1)
    q = np.radians([130, -148.6, 77.2, 0, 0, 30])
    sv = singular_view_point(robot, q)
    assert sv.view_point_m is not None
    np.testing.assert_allclose(sv.view_point_m[:2], 0.0, atol=1e-9)  # on axis 1
    check = _check_singular_at_view_point(robot, q, sv.view_point_m)
    assert check.y3_at_view_point == pytest.approx(1.0, abs=1e-12)
    # the start pose's forearm points away: p_s straight behind, Jt undefined there
    q_home = np.radians([0, -90, 90, 0, 0, 0])
    sv = singular_view_point(robot, q_home)
    np.testing.assert_allclose(sv.view_point_m, [0.0, 0.0, 1.32], atol=1e-9)
    assert task_jacobian_singular_values(robot, q_home, sv.view_point_m) is None


def test_search_finds_several_kinds_each_singular_at_its_view_point(robot, found):
    kinds = {c.kind for c in found}
    assert len(found) >= 8
    assert "wrist" in kinds and ({"elbow", "shoulder"} & kinds)
    defined = 0
    for c in found:
        assert c.jacobian_rank == 5 and abs(c.cos_nu1_nu2) < 1e-6
        assert np.all(c.q_rad >= robot.lower_rad) and np.all(c.q_rad <= robot.upper_rad)
        if math.isnan(c.sigma_min_at_view_point):  # p_s straight behind the camera
            assert c.y3_at_view_point < -1 + 1e-9
            continue
        defined += 1
        assert c.sigma_min_at_view_point < 1e-10 * c.sigma_max_at_view_point
        assert c.sigma_min_perturbed_p_min > 1e-4
    assert defined >= 5


# -- CLI ------------------------------------------------------------------------------------
def _cli_json(capsys, *q_deg):
    assert main(["singularity", "--q-deg", *map(str, q_deg), "--json"]) == 0
    return json.loads(capsys.readouterr().out)


def test_cli_registered_and_help(capsys):
    assert "singularity" in COMMANDS
    with pytest.raises(SystemExit) as exc:
        main(["singularity", "--help"])
    assert exc.value.code == 0
    assert "--q-deg" in capsys.readouterr().out


def test_cli_json(capsys):
    out = _cli_json(capsys, 0, -90, math.degrees(ELBOW_A3_RAD), 0, 45, 0)
    assert set(out) == {"rank_J", "view_point_m", "sigma_min_Jt_at_view_point"}
    assert out["rank_J"] == 5 and len(out["view_point_m"]) == 3
    assert out["sigma_min_Jt_at_view_point"] < 1e-8
    assert _cli_json(capsys, 10, -80, 100, 20, 30, 40) == {
        "rank_J": 6, "view_point_m": None, "sigma_min_Jt_at_view_point": None}
    out = _cli_json(capsys, 0, -90, 90, 0, 0, 0)  # p_s at the projection point
    assert out["rank_J"] == 5 and out["sigma_min_Jt_at_view_point"] is None
    np.testing.assert_allclose(out["view_point_m"], [0, 0, 1.32], atol=1e-9)
    out = _cli_json(capsys, 0, -90, 90, 30, 0, 0)
    assert out["rank_J"] == 5 and out["view_point_m"] is None


def test_cli_text_and_bad_input(capsys):
    assert main(["singularity", "--q-deg", "0", "-90", "90", "0", "0", "0"]) == 0
    assert "projection point" in capsys.readouterr().out
    assert main(["singularity", "--q-deg", "0", "-90", "90", "0", "200", "0"]) == 2
    assert "A5" in capsys.readouterr().err
    assert main(["singularity", "--q-deg", "0", "1"]) == 2  # the robot has 6 joints
    assert "expected 6 values in degrees" in capsys.readouterr().err
