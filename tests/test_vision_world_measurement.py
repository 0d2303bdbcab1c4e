"""A marker measurement turned into the world, and the picture's angle error."""

from __future__ import annotations

import math

import numpy as np
import pytest

from stereotrack.vision import MarkerMeasurement, in_world


def _measured(p_camera_m, cov=None, rejected=None) -> MarkerMeasurement:
    p = np.asarray(p_camera_m, dtype=float)
    C = np.diag([1e-6, 4e-6, 9e-6]) if cov is None else cov
    return MarkerMeasurement(1.25, p, C, (0, 1), 0.3, rejected)


def test_the_point_and_its_covariance_turn_with_the_camera() -> None:
    th = math.radians(30.0)
    R = np.array([[math.cos(th), -math.sin(th), 0.0], [math.sin(th), math.cos(th), 0.0],
                  [0.0, 0.0, 1.0]])
    x = np.array([1.0, 2.0, 0.5])
    w = in_world(_measured([0.1, 0.0, 2.0]), (x, R))
    assert w.p_world_m == pytest.approx(x + R @ [0.1, 0.0, 2.0])
    assert w.cov_world_m2 == pytest.approx(R @ np.diag([1e-6, 4e-6, 9e-6]) @ R.T)
    assert np.trace(w.cov_world_m2) == pytest.approx(14e-6)
    assert w.t_capture_s == 1.25
    assert w.image_error_rad == pytest.approx(math.atan2(0.1, 2.0))


def test_on_the_view_axis_no_error_behind_it_pi() -> None:
    assert in_world(_measured([0.0, 0.0, 1.0]), (np.zeros(3), np.eye(3))).image_error_rad == 0.0
    assert in_world(_measured([0.0, 0.0, -1.0]),
                    (np.zeros(3), np.eye(3))).image_error_rad == pytest.approx(math.pi)


def test_a_refusal_stays_nan() -> None:
    m = MarkerMeasurement(0.0, np.full(3, np.nan), np.full((3, 3), np.nan), (), math.nan,
                          "not_found")
    w = in_world(m, (np.zeros(3), np.eye(3)))
    assert np.all(np.isnan(w.p_world_m)) and np.all(np.isnan(w.cov_world_m2))
    assert math.isnan(w.image_error_rad) and w.measurement is m
