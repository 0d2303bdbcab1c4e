"""The believed leader base (``--leader-base-error MM DEG``) and the fused estimator's
correction of it: the conventions agree."""

from __future__ import annotations

import math

import numpy as np
import pytest

from stereotrack.errors import InvalidInputError
from stereotrack.sim.base_error import BaseError

C_M = np.array([3.8, 0.0, 2.6])


def test_believed_points_move_and_turn_about_the_true_base() -> None:
    b = BaseError(0.02, 2.0, C_M)
    assert b.believed_points(C_M) == pytest.approx(C_M + [0.02, 0.0, 0.0])
    p = C_M + [-1.0, 0.0, -1.2]
    pb = b.believed_points(p)
    assert np.linalg.norm(pb - b.pivot_world_m) == pytest.approx(np.linalg.norm(p - C_M))
    assert b.believed_vectors(np.array([1.0, 0.0, 0.0])) == pytest.approx(
        [math.cos(math.radians(2.0)), math.sin(math.radians(2.0)), 0.0])
    rows = np.stack([p, p + 0.1])
    assert b.believed_points(rows)[1] == pytest.approx(b.believed_points(p + 0.1))


def test_the_fusion_models_correction_is_minus_the_error() -> None:
    """fusion_model eq 1, p = p_b + dt + dth x (p_b - c_b), with dt = -MM e_x and
    dth = -DEG e_z gives the true point back to second order (within DEG^2 r: 0.6 mm at
    2 deg and 1.5 m)."""
    b = BaseError(0.02, 2.0, C_M)
    dt = np.array([-0.02, 0.0, 0.0])
    dth = np.array([0.0, 0.0, -math.radians(2.0)])
    rng = np.random.default_rng(0)
    for p in C_M + rng.uniform(-1.5, 1.5, (20, 3)):
        pb = b.believed_points(p)
        back = pb + dt + np.cross(dth, pb - b.pivot_world_m)
        assert np.linalg.norm(back - p) < math.radians(2.0) ** 2 * np.linalg.norm(pb - C_M)


def test_bad_errors_are_refused() -> None:
    with pytest.raises(InvalidInputError):
        BaseError(float("nan"), 0.0, C_M)
    with pytest.raises(InvalidInputError):
        BaseError(0.0, 90.0, C_M)
    assert BaseError(0.0, 0.0, C_M).is_zero
