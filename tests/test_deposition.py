"""The spray cone's deposition: the flow conserved over the footprint, uniform under a flat
profile, zero behind the tool, bad settings refused."""

from __future__ import annotations

import numpy as np
import pytest

import stereotrack as st
from stereotrack.deposition import SprayCone, deposit, uniformity

GRID = np.stack(np.meshgrid(np.linspace(-0.2, 0.2, 201), np.linspace(-0.2, 0.2, 201)),
                -1).reshape(-1, 2)
PLANE = np.column_stack([GRID, np.zeros(len(GRID))])
UP = np.tile([0.0, 0.0, 1.0], (len(PLANE), 1))


@pytest.mark.parametrize("beta", [1.0, 2.0, 4.0])
def test_the_flow_lands_on_the_footprint(beta: float) -> None:
    cone = SprayCone(20.0, beta, flow=2.0)
    x = np.array([[0.0, 0.0, 0.25]])
    t = deposit(PLANE, UP, x, np.array([[0.0, 0.0, -1.0]]), np.array([True]), 0.5, cone)
    cell_m2 = 0.002**2
    assert t.sum() * cell_m2 == pytest.approx(2.0 * 0.5, rel=0.02)
    R = cone.footprint_radius_m(0.25)
    assert np.all(t[np.linalg.norm(GRID, axis=1) > R + 1e-9] == 0)
    behind = deposit(PLANE, UP, x, np.array([[0.0, 0.0, 1.0]]), np.array([True]), 0.5, cone)
    assert np.all(behind == 0)


def test_flat_profile_is_uniform_inside_and_uniformity_reads_it() -> None:
    cone = SprayCone(20.0, 1.0)
    t = deposit(PLANE, UP, np.array([[0.0, 0.0, 0.25]]), np.array([[0.0, 0.0, -1.0]]),
                np.array([True]), 1.0, cone)
    inside = t[np.linalg.norm(GRID, axis=1) < 0.05]
    u = uniformity(inside)
    assert u.min == pytest.approx(1.0) and u.max == pytest.approx(1.0) and u.std < 1e-12
    with pytest.raises(st.InvalidInputError, match="no thickness"):
        uniformity(np.zeros(5))


def test_bad_cones_are_refused() -> None:
    for kwargs in ({"half_angle_deg": 0.0}, {"half_angle_deg": 85.0}, {"beta": 0.5},
                   {"flow": float("nan")}):
        with pytest.raises(st.InvalidInputError):
            SprayCone(**kwargs)
