"""The camera rig: each eye's projection (OpenCV's model) in the camera frame the controller
points, the stereo baseline along image x."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from stereotrack.calibration.marker import CameraIntrinsics
from stereotrack.calibration.projection import project_points
from stereotrack.cell.cell_file import default_cell_file, parse_cell_file
from stereotrack.errors import InvalidInputError
from stereotrack.video.rig import CameraRig, EyeModel

MONO = ('[follower]\nrobot_ip = "10.0.0.2"\n[leader]\nrobot_ip = "10.0.0.3"\nport = 49153\n'
        'base_xyz_m = [3.8, 0.0, 2.6]\nbase_rpy_deg = [180.0, 0.0, 180.0]\n')


def test_the_shipped_rig_is_the_papers_stereo_pair():
    rig = CameraRig.from_cell(default_cell_file())
    assert len(rig.eyes) == 2 and rig.baseline_m == pytest.approx(0.12)
    assert rig.fps == 30.0 and rig.size_px == (1920, 1440)
    left, right = rig.eyes
    assert left.offset_x_m == pytest.approx(-0.06) and right.offset_x_m == pytest.approx(0.06)
    # the rig's centre midway between the eyes, both view axes along e3
    centre = 0.5 * (left.T_camera_eye[:3, 3] + right.T_camera_eye[:3, 3])
    assert np.allclose(centre, 0.0)
    for e in rig.eyes:
        assert np.allclose(e.T_camera_eye[:3, 2], (0, 0, 1))
        assert e.roll_deg == pytest.approx(-90.0)


def test_a_mono_cell_file_is_one_eye_and_the_view_axis_meets_the_principal_point():
    rig = CameraRig.from_cell(parse_cell_file(MONO))
    (eye,) = rig.eyes
    assert rig.baseline_m == 0.0
    u, v = eye.project(np.array([0.0, 0.0, 2.5]))
    assert (u, v) == pytest.approx((eye.cx_px, eye.cy_px), abs=1e-9)


@settings(max_examples=60, deadline=None)
@given(z=st.floats(0.2, 50.0), x=st.floats(-0.5, 0.5), y=st.floats(-0.5, 0.5),
       b=st.floats(0.01, 0.5), roll=st.floats(-180.0, 180.0))
def test_disparity_is_fx_b_over_z(z, x, y, b, roll):
    intr = CameraIntrinsics(640, 480, 500.0, 500.0, 319.5, 239.5, roll_deg=roll)
    rig = CameraRig((EyeModel.from_intrinsics(intr, -b / 2), EyeModel.from_intrinsics(intr, b / 2)),
                    30.0, b)
    # a point at depth Z, written in the rig frame through the eyes' image axes
    R = rig.eyes[0].T_camera_eye[:3, :3]
    p = R @ np.array([x * z, y * z, z])
    (ul, vl), (ur, vr) = (e.project(p) for e in rig.eyes)
    assert all(math.isfinite(c) for c in (ul, vl, ur, vr))
    assert ul - ur == pytest.approx(500.0 * b / z, rel=1e-9, abs=1e-9)
    assert vl == pytest.approx(vr, abs=1e-9)  # rectified: same row


def test_projection_agrees_with_the_calibrations_model_with_distortion():
    intr = CameraIntrinsics(1280, 720, 900.0, 910.0, 630.0, 370.0,
                            (-0.2, 0.05, 0.001, -0.002, 0.01), roll_deg=-90.0)
    eye = EyeModel.from_intrinsics(intr)
    rng = np.random.default_rng(3)
    for _ in range(50):
        p_opt = np.array([*rng.uniform(-0.4, 0.4, 2), 1.0]) * rng.uniform(0.5, 5.0)
        p_cam = intr.T_camera_optical()[:3, :3] @ p_opt
        assert eye.project(p_cam) == pytest.approx(tuple(project_points(intr, p_opt)), abs=1e-9)


def test_points_behind_or_at_the_eye_have_no_projection():
    eye = EyeModel.from_intrinsics(CameraIntrinsics(), 0.06)
    assert eye.project(np.array([0.0, 0.0, -1.0])) is None
    assert eye.project(eye.T_camera_eye[:3, 3]) is None
    assert eye.project(np.array([0.0, 0.0, 1e-6])) is not None


def test_scaling_keeps_the_view():
    eye = EyeModel.from_intrinsics(CameraIntrinsics(), -0.06)
    small = eye.scaled((640, 480))
    p = np.array([0.1, -0.2, 3.0])
    u, v = eye.project(p)
    us, vs = small.project(p)
    assert (us, vs) == pytest.approx(((u + 0.5) / 3 - 0.5, (v + 0.5) / 3 - 0.5), abs=1e-9)
    assert small.offset_x_m == pytest.approx(-0.06)


def test_bad_rigs_are_refused():
    eye = EyeModel.from_intrinsics(CameraIntrinsics())
    with pytest.raises(InvalidInputError, match="baseline_m"):
        CameraRig((eye, eye), 30.0, 0.0)
    with pytest.raises(InvalidInputError, match="baseline_m"):
        CameraRig((eye,), 30.0, 0.1)
    with pytest.raises(InvalidInputError, match="fps"):
        CameraRig((eye,), float("nan"), 0.0)
    with pytest.raises(InvalidInputError, match="one size"):
        CameraRig((eye, eye.scaled((640, 480))), 30.0, 0.1)
    with pytest.raises(InvalidInputError, match="T_camera_eye"):
        EyeModel(640, 480, 500.0, 500.0, 319.5, 239.5, (0.0,) * 5, np.eye(3))
    with pytest.raises(InvalidInputError, match="fx_px"):
        EyeModel(640, 480, -1.0, 500.0, 319.5, 239.5, (0.0,) * 5, np.eye(4))
    assert not eye.T_camera_eye.flags.writeable
