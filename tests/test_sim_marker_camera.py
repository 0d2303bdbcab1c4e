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
    assert cap.world.measurement.ok and cap.world.measurement.eyes_used == (0, 1)
    err = cap.world.p_world_m - [0.0, 0.0, 1.5]
    assert float(err @ np.linalg.solve(cap.world.cov_world_m2, err)) < 16.3  # chi^2, 3 dof
    assert math.degrees(cap.world.image_error_rad) < 0.1
    lo, hi = camera.latency_s
    assert lo <= cap.t_arrival_s - 0.5 <= hi


def test_off_axis_the_picture_shows_the_angle(camera) -> None:
    p = np.array([0.0, 0.05, 1.5])
    cap = camera.capture(0.0, CAMERA_AT_ORIGIN, _facing(camera, p))
    assert cap.world.image_error_rad == pytest.approx(math.atan2(0.05, 1.5), abs=2e-3)


def test_covered_and_two_markers_of_the_id_are_refused_and_not_fed(camera) -> None:
    tool0 = _facing(camera, [0.0, 0.0, 1.5])
    covered = camera.capture(0.0, CAMERA_AT_ORIGIN, tool0, covered=True)
    assert covered.world.measurement.rejected == "not_found"
    assert np.all(np.isnan(covered.world.p_world_m)) and math.isnan(covered.world.image_error_rad)
    decoy = np.eye(4)
    decoy[:3, :3], decoy[:3, 3] = np.diag([1.0, -1.0, -1.0]), [0.0, 0.3, 1.6]
    twice = camera.capture(0.0, CAMERA_AT_ORIGIN, tool0, decoys_world=(decoy,))
    assert twice.world.measurement.rejected == "duplicate_id"
    est = FusedTargetEstimator()
    assert est.update_vision(0.0, twice.world.p_world_m, twice.world.cov_world_m2) is \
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
        if cap.world.measurement.ok and len(cap.world.measurement.eyes_used) == 1:
            break
    else:
        pytest.fail("no offset with one eye only")
    assert np.trace(cap.world.cov_world_m2) > np.trace(both.world.cov_world_m2)
    err = cap.world.p_world_m - (s * i_x + [0, 0, 1.5])
    assert float(err @ np.linalg.solve(cap.world.cov_world_m2, err)) < 16.3


def test_the_worker_thread_measures_off_the_cycle(camera) -> None:
    """Frames handed to the worker come back as world measurements with their capture
    times; a frame replaced before it was started is counted as dropped (waits for the
    worker's state, not for wall time)."""
    import threading

    from stereotrack.video.frame import VideoFrame
    from stereotrack.vision import MarkerMeasurer
    from stereotrack.vision.marker_worker import MarkerWorker

    tool0 = _facing(camera, [0.0, 0.0, 1.5])
    pair = camera._renderer.render([_pose4(*tool0) @ camera.marker.T_tool0_marker()])
    started, gate = threading.Event(), threading.Event()
    measurer = MarkerMeasurer(camera.rig, camera.marker,
                              tracked_point_in_marker_m(camera.marker, (0.0, 0.0, 0.0)))
    real = measurer.measure

    def held(frame):  # the first measurement waits until frames 2 and 3 are queued
        started.set()
        gate.wait(10.0)
        return real(frame)

    measurer.measure = held
    with MarkerWorker(measurer) as worker:
        worker.submit(VideoFrame(1, 0.1, pair.eyes), CAMERA_AT_ORIGIN)
        assert started.wait(10.0)
        for seq in (2, 3):
            worker.submit(VideoFrame(seq, 0.1 * seq, pair.eyes), CAMERA_AT_ORIGIN)
        gate.set()
        got = []
        for _ in range(400):
            got += worker.results()
            if len(got) == 2:
                break
            threading.Event().wait(0.025)
    assert [w.t_capture_s for w in got] == pytest.approx([0.1, 0.3])
    assert worker.dropped == 1 and worker.measured == 2
    assert all(w.measurement.ok for w in got)
    assert got[0].p_world_m[2] == pytest.approx(1.5, abs=0.02)


def _pose4(x, R):
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = R, x
    return T
