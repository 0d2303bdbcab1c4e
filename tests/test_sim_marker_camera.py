"""The simulator's camera on the leader's marker: the measurement in the world and the picture's
angle error, and what it refuses (covered, two markers of the id, one eye only, the border)
never reaching the estimator."""

from __future__ import annotations

import math

import numpy as np
import pytest

from stereotrack.cell import default_cell_file
from stereotrack.estimation import FusedTargetEstimator, UpdateResult
from stereotrack.sim.marker_camera import MarkerCamera
from stereotrack.video.simulated_source import simulated_rig
from stereotrack.vision import tracked_point_in_marker_m


@pytest.fixture(scope="module")
def camera() -> MarkerCamera:
    cell = default_cell_file()
    return MarkerCamera(simulated_rig(cell), cell.marker,
                        tracked_point_in_marker_m(cell.marker, cell.target_point_m), seed=3)


def _facing(camera: MarkerCamera, p_camera_m) -> tuple[np.ndarray, np.ndarray]:
    """The tool0 pose (world = rig frame here) that puts the tracked point (tool0's origin)
    at p_camera_m with the marker's face toward the camera."""
    T_marker = np.eye(4)
    T_marker[:3, :3] = np.diag([1.0, -1.0, -1.0])  # marker z toward the camera (-e3)
    T_tool0 = T_marker @ np.linalg.inv(camera.marker.T_tool0_marker())
    T_tool0[:3, 3] += np.asarray(p_camera_m, dtype=float) - T_tool0[:3, 3]
    return T_tool0[:3, 3], T_tool0[:3, :3]


CAMERA_AT_ORIGIN = (np.zeros(3), np.eye(3))


def test_on_axis_the_picture_shows_no_error_and_the_point_is_right(camera) -> None:
    cap = camera.capture(0.5, CAMERA_AT_ORIGIN, _facing(camera, [0.0, 0.0, 1.5]))
    assert cap.measurement.ok and cap.measurement.eyes_used == (0, 1)
    err = cap.p_world_m - [0.0, 0.0, 1.5]
    assert float(err @ np.linalg.solve(cap.cov_world_m2, err)) < 16.3  # chi^2, 3 dof
    assert math.degrees(cap.image_error_rad) < 0.1
    lo, hi = camera.latency_s
    assert lo <= cap.t_arrival_s - 0.5 <= hi


def test_off_axis_the_picture_shows_the_angle(camera) -> None:
    p = np.array([0.0, 0.05, 1.5])
    cap = camera.capture(0.0, CAMERA_AT_ORIGIN, _facing(camera, p))
    assert cap.image_error_rad == pytest.approx(math.atan2(0.05, 1.5), abs=2e-3)


def test_covered_and_two_markers_of_the_id_are_refused_and_not_fed(camera) -> None:
    tool0 = _facing(camera, [0.0, 0.0, 1.5])
    covered = camera.capture(0.0, CAMERA_AT_ORIGIN, tool0, covered=True)
    assert covered.measurement.rejected == "not_found"
    assert np.all(np.isnan(covered.p_world_m)) and math.isnan(covered.image_error_rad)
    decoy = np.eye(4)
    decoy[:3, :3], decoy[:3, 3] = np.diag([1.0, -1.0, -1.0]), [0.0, 0.3, 1.6]
    twice = camera.capture(0.0, CAMERA_AT_ORIGIN, tool0, decoys_world=(decoy,))
    assert twice.measurement.rejected == "duplicate_id"
    est = FusedTargetEstimator()
    assert est.update_vision(0.0, twice.p_world_m, twice.cov_world_m2) is \
        UpdateResult.SKIPPED_NONFINITE
    assert est.predict(0.0) is None


def test_one_eye_only_at_the_image_edge_gives_that_eyes_measurement(camera) -> None:
    """The marker slid along the baseline until one eye loses it at the image's edge (its
    corners at the border or out of view): the other eye measures it, with the larger
    covariance of one eye."""
    both = camera.capture(0.0, CAMERA_AT_ORIGIN, _facing(camera, [0.0, 0.0, 1.5]))
    left = camera.rig.eyes[0]
    i_x = left.T_camera_eye[:3, 0]  # the baseline's direction
    for s in np.linspace(0.0, 0.6, 61):
        cap = camera.capture(0.0, CAMERA_AT_ORIGIN, _facing(camera, s * i_x + [0, 0, 1.5]))
        if cap.measurement.ok and len(cap.measurement.eyes_used) == 1:
            break
    else:
        pytest.fail("no offset with one eye only")
    assert np.trace(cap.cov_world_m2) > np.trace(both.cov_world_m2)
    err = cap.p_world_m - (s * i_x + [0, 0, 1.5])
    assert float(err @ np.linalg.solve(cap.cov_world_m2, err)) < 16.3
