"""Tests of stereotrack.robot: KR 16-2 kinematics, limits, camera frames, base pose, Jacobian."""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from importlib import resources

import numpy as np
import pytest
from fd import assert_jacobian_close, fd_angular_jacobian_q, fd_jacobian_q, rotation_log
from hypothesis import given, settings
from hypothesis import strategies as st
from strategies import joint_configs, wrist_singular_configs

from stereotrack import (
    InvalidInputError,
    JointLimitError,
    StereotrackError,
    UnknownNameError,
    load_robot,
)

FAST = settings(max_examples=40, deadline=None)


@pytest.fixture(scope="module")
def robot():
    return load_robot("kr16_2")


def _rot_y(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def _rot_z(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def _transform(R: np.ndarray, t) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3] = R
    T[:3, 3] = t
    return T


HAND_EYE = _transform(_rot_z(0.3) @ _rot_y(-0.2), [0.05, -0.02, 0.11])
"""An arbitrary camera mounting on the flange (a hand-eye calibration)."""
CELL = _transform(_rot_z(2.0) @ _rot_y(0.1), [1.5, -0.7, 0.25])
"""An arbitrary base pose in the cell (slightly tilted)."""


# -- test vectors (kr16_2.md) ----------------------------------------------------------------------

VECTORS = [
    ((0, -90, 90, 0, 90, 0), (930.0, 0.0, 1162.0), (0.0, 0.0, -1.0)),
    ((0, -90, 90, 0, 0, 0), (1088.0, 0.0, 1320.0), (1.0, 0.0, 0.0)),
    ((0, 0, 0, 0, 0, 0), (1768.0, 0.0, 640.0), (1.0, 0.0, 0.0)),
    ((10, -80, 100, 20, 30, 40), (1077.507, -217.430, 966.068), None),
]


@pytest.mark.parametrize(("q_deg", "x_mm", "z_axis"), VECTORS)
def test_kr16_2_test_vectors(robot, q_deg, x_mm, z_axis):
    x, R = robot.camera_pose(np.radians(q_deg))
    np.testing.assert_allclose(x, np.array(x_mm) / 1000.0, rtol=0, atol=1e-6)
    if z_axis is not None:
        np.testing.assert_allclose(R[:, 2], z_axis, rtol=0, atol=1e-9)
    np.testing.assert_allclose(R.T @ R, np.eye(3), atol=1e-12)
    assert np.linalg.det(R) == pytest.approx(1.0, abs=1e-12)


def test_flange_and_tool0_share_origin_and_tool0_is_flange_ry90(robot):
    flange = load_robot("kr16_2", camera_frame="flange")
    q = np.radians([10, -80, 100, 20, 30, 40])
    x_t, R_t = robot.camera_pose(q)
    x_f, R_f = flange.camera_pose(q)
    np.testing.assert_allclose(x_t, x_f, atol=1e-12)
    np.testing.assert_allclose(R_t, R_f @ _rot_y(math.pi / 2), atol=1e-12)
    np.testing.assert_allclose(R_t[:, 2], R_f[:, 0], atol=1e-12)  # view axis = flange normal


# -- limits from the URDF --------------------------------------------------------------------------


def _urdf_limits():
    urdf = resources.files("stereotrack") / "robots" / "kr16_2.urdf"
    root = ET.fromstring(urdf.read_text())
    rows = []
    for joint in root.iter("joint"):
        if joint.get("type") == "revolute":
            lim = joint.find("limit")
            rows.append(
                (float(lim.get("lower")), float(lim.get("upper")), float(lim.get("velocity")))
            )
    return np.array(rows)


def test_limits_read_from_urdf(robot):
    lim = _urdf_limits()
    assert robot.n_joints == 6 == lim.shape[0]
    np.testing.assert_array_equal(robot.lower_rad, lim[:, 0])
    np.testing.assert_array_equal(robot.upper_rad, lim[:, 1])
    np.testing.assert_array_equal(robot.speed_limit_rad_s, lim[:, 2])


def test_limits_match_data_sheet(robot):
    lower_deg = [-185, -155, -130, -350, -130, -350]
    upper_deg = [185, 35, 154, 350, 130, 350]
    speed_deg_s = [156, 156, 156, 330, 330, 615]
    np.testing.assert_allclose(np.degrees(robot.lower_rad), lower_deg, atol=1e-9)
    np.testing.assert_allclose(np.degrees(robot.upper_rad), upper_deg, atol=1e-9)
    np.testing.assert_allclose(np.degrees(robot.speed_limit_rad_s), speed_deg_s, atol=1e-9)
    assert robot.joint_names == [f"joint_a{i}" for i in range(1, 7)]


# -- camera frames ---------------------------------------------------------------------------------


def test_camera_by_link_and_transform_equals_named_frame(robot):
    """camera_link="flange" with T = Ry(90 deg) is tool0."""
    via_link = load_robot(
        "kr16_2", camera_link="flange", T_link_camera=_transform(_rot_y(math.pi / 2), [0, 0, 0])
    )
    for q in (
        np.zeros(6),
        np.radians([10, -80, 100, 20, 30, 40]),
        np.radians([-50, -30, 60, 90, -45, 10]),
    ):
        x0, R0 = robot.camera_pose(q)
        x1, R1 = via_link.camera_pose(q)
        np.testing.assert_allclose(x1, x0, atol=1e-12)
        np.testing.assert_allclose(R1, R0, atol=1e-12)
        np.testing.assert_allclose(
            via_link.camera_state(q).J_world, robot.camera_state(q).J_world, atol=1e-12
        )


@FAST
@given(joint_configs())
def test_hand_eye_pose_is_link_pose_times_transform(q):
    flange = load_robot("kr16_2", camera_frame="flange")
    cam = load_robot("kr16_2", camera_link="flange", T_link_camera=HAND_EYE)
    x_f, R_f = flange.camera_pose(q)
    x_c, R_c = cam.camera_pose(q)
    np.testing.assert_allclose(R_c, R_f @ HAND_EYE[:3, :3], atol=1e-12)
    np.testing.assert_allclose(x_c, x_f + R_f @ HAND_EYE[:3, 3], atol=1e-12)


@FAST
@given(joint_configs())
def test_base_pose_in_cell(q):
    base = load_robot("kr16_2")
    cell = load_robot("kr16_2", T_world_base=CELL)
    placed = base.placed(CELL)
    x0, R0 = base.camera_pose(q)
    J0 = base.camera_state(q).J_world
    for r in (cell, placed):
        np.testing.assert_array_equal(r.T_world_base, CELL)
        x, R = r.camera_pose(q)
        np.testing.assert_allclose(x, CELL[:3, :3] @ x0 + CELL[:3, 3], atol=1e-12)
        np.testing.assert_allclose(R, CELL[:3, :3] @ R0, atol=1e-12)
        s = r.camera_state(q)
        np.testing.assert_allclose(s.x_world_m, x, atol=1e-12)
        np.testing.assert_allclose(s.R_world_camera, R, atol=1e-12)
        np.testing.assert_allclose(s.J_world[:3], CELL[:3, :3] @ J0[:3], atol=1e-12)
        np.testing.assert_allclose(s.J_world[3:], CELL[:3, :3] @ J0[3:], atol=1e-12)
    np.testing.assert_array_equal(base.T_world_base, np.eye(4))  # placed() leaves the original
    np.testing.assert_allclose(base.camera_pose(q)[0], x0, atol=0)


def test_frame_positions(robot):
    q = np.radians([10, -80, 100, 20, 30, 40])
    pos = robot.frame_positions(q)
    assert {"base_link", "link_1", "link_6", "flange", "tool0"} <= set(pos)
    np.testing.assert_allclose(pos["tool0"], robot.camera_pose(q)[0], atol=1e-12)
    np.testing.assert_allclose(pos["base_link"], np.zeros(3), atol=1e-12)
    np.testing.assert_allclose(pos["link_1"], [0, 0, 0.675], atol=1e-12)


# -- camera Jacobian vs finite differences ---------------------------------------------------------


def _check_jacobian(r, q):
    J = r.camera_state(q).J_world
    Jv_fd = fd_jacobian_q(lambda qq: r.camera_pose(qq)[0], q)
    Jw_fd = fd_angular_jacobian_q(lambda qq: r.camera_pose(qq)[1], q)
    assert_jacobian_close(J[:3], Jv_fd, rtol=1e-7, atol=1e-9, label="linear")
    assert_jacobian_close(J[3:], Jw_fd, rtol=1e-7, atol=1e-9, label="angular")


@FAST
@given(joint_configs())
def test_camera_jacobian_matches_finite_differences(q):
    _check_jacobian(load_robot("kr16_2"), q)


@settings(max_examples=20, deadline=None)
@given(joint_configs(), st.sampled_from(["hand_eye", "cell", "both"]))
def test_camera_jacobian_hand_eye_and_cell(q, which):
    kw = {}
    if which in ("hand_eye", "both"):
        kw.update(camera_link="link_6", T_link_camera=HAND_EYE)
    if which in ("cell", "both"):
        kw.update(T_world_base=CELL)
    _check_jacobian(load_robot("kr16_2", **kw), q)


@settings(max_examples=15, deadline=None)
@given(wrist_singular_configs())
def test_camera_jacobian_at_wrist_singularity(q):
    r = load_robot("kr16_2")
    _check_jacobian(r, q)
    s = np.linalg.svd(r.camera_state(q).J_world, compute_uv=False)
    assert s[-1] < 1e-9 * s[0]  # A5 = 0: rank 5


def test_camera_state_results_do_not_alias(robot):
    """A later call must not overwrite arrays returned earlier (no views into Pinocchio data)."""
    q1 = np.radians([10, -80, 100, 20, 30, 40])
    s1 = robot.camera_state(q1)
    copies = [a.copy() for a in s1]
    robot.camera_state(np.zeros(6))
    robot.camera_pose(np.zeros(6))
    for a, b in zip(s1, copies, strict=True):
        np.testing.assert_array_equal(a, b)


def test_rotation_log_helper():
    """The checker's own log map: exp(S(w)) for a known w."""
    w = np.array([0.3, -0.2, 0.5])
    angle = np.linalg.norm(w)
    k = w / angle
    K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    R = np.eye(3) + math.sin(angle) * K + (1 - math.cos(angle)) * K @ K
    np.testing.assert_allclose(rotation_log(R), w, atol=1e-14)
    np.testing.assert_allclose(rotation_log(np.eye(3)), 0.0)


# -- bad input -------------------------------------------------------------------------------------


@pytest.mark.parametrize("q", [np.zeros(5), np.zeros(7), np.zeros((2, 6)), 0.0])
def test_check_joints_wrong_shape(robot, q):
    with pytest.raises(InvalidInputError) as info:
        robot.check_joints(q)
    assert "6 joint values" in str(info.value)


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
def test_check_joints_non_finite(robot, bad):
    q = np.zeros(6)
    q[2] = bad
    with pytest.raises(InvalidInputError):
        robot.check_joints(q)


@pytest.mark.parametrize("i", range(6))
@pytest.mark.parametrize("side", ["lower", "upper"])
def test_check_joints_out_of_range(robot, i, side):
    q = np.zeros(6)
    limit = robot.lower_rad[i] if side == "lower" else robot.upper_rad[i]
    q[i] = limit  # on the boundary: accepted
    np.testing.assert_array_equal(robot.check_joints(q), q)
    q[i] = limit + (-1e-6 if side == "lower" else 1e-6)
    with pytest.raises(JointLimitError) as info:
        robot.check_joints(q)
    err = info.value
    assert isinstance(err, StereotrackError)
    assert err.index == i and err.value_rad == q[i]
    assert (err.lower_rad, err.upper_rad) == (robot.lower_rad[i], robot.upper_rad[i])
    assert f"A{i + 1}" in str(err)


def test_check_joints_accepts_lists(robot):
    out = robot.check_joints([0.0, -1.0, 1.0, 0.0, 0.5, 0.0])
    assert isinstance(out, np.ndarray) and out.dtype == float


@pytest.mark.parametrize(
    "T",
    [np.eye(3), np.full((4, 4), np.nan), np.diag([1.0, 1.0, -1.0, 1.0]), 2.0 * np.eye(4)],
    ids=["shape", "nan", "reflection", "scaled"],
)
def test_bad_transforms(T):
    with pytest.raises(InvalidInputError):
        load_robot("kr16_2", T_world_base=T)
    with pytest.raises(InvalidInputError):
        load_robot("kr16_2", camera_link="flange", T_link_camera=T)
    with pytest.raises(InvalidInputError):
        load_robot("kr16_2").placed(T)


def test_unknown_robot():
    with pytest.raises(UnknownNameError) as info:
        load_robot("kr6_r900")
    assert "kr16_2" in str(info.value) and info.value.kind.startswith("robot")
    with pytest.raises(InvalidInputError, match="no such file"):  # a path: said so
        load_robot("/nonexistent/arm.urdf")


def test_unknown_frames():
    with pytest.raises(UnknownNameError) as info:
        load_robot("kr16_2", camera_frame="camera_optical")
    assert "tool0" in info.value.known and "camera_optical" in str(info.value)
    with pytest.raises(UnknownNameError):
        load_robot("kr16_2", camera_link="link_7", T_link_camera=np.eye(4))
    with pytest.raises(UnknownNameError):
        load_robot("kr16_2", camera_frame=None)


def test_load_from_urdf_path():
    urdf = resources.files("stereotrack") / "robots" / "kr16_2.urdf"
    with resources.as_file(urdf) as path:
        r = load_robot(path)
    q = np.radians([10, -80, 100, 20, 30, 40])
    np.testing.assert_allclose(r.camera_pose(q)[0], load_robot("kr16_2").camera_pose(q)[0])


def test_an_invalid_urdf_is_one_error_with_urdfdoms_words_and_nothing_on_stderr(tmp_path, capfd):
    """urdfdom prints its parse errors to file descriptor 2; they go into our error instead."""
    bad = tmp_path / "bad.urdf"
    bad.write_text('<robot name="r"><link name="a"/><joint name="j" type="revolute">'
                   '<parent link="a"/><child link="missing"/></joint></robot>')
    with pytest.raises(InvalidInputError) as info:
        load_robot(bad)
    out, err = capfd.readouterr()
    assert err == "" and out == ""
    assert str(bad) in str(info.value)
    # the descriptor is back: C-level writes reach stderr again
    import os

    os.write(2, b"after\n")
    assert capfd.readouterr().err == "after\n"
