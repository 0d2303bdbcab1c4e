"""Candidate placements: seeded samples, grids, the cell file's own, and bases in the way."""

from __future__ import annotations

import numpy as np
import pytest

from stereotrack.collision.cell_file import default_cell
from stereotrack.errors import InvalidInputError
from stereotrack.study.placements import (
    Placement,
    PlacementRegion,
    blocked_by,
    cell_placement,
    default_region,
    grid_placements,
    sampled_placements,
)

REGION = PlacementRegion((-1.0, 1.0), (-2.0, 2.0), (-90.0, 90.0), (0.0, 0.5))


def test_samples_are_seeded_inside_the_region_and_numbered_from_one():
    a, b = sampled_placements(REGION, 50, 3), sampled_placements(REGION, 50, 3)
    assert a == b and a != sampled_placements(REGION, 50, 4)
    assert [p.index for p in a] == list(range(1, 51))
    rows = np.array([p[1:] for p in a])
    lo, hi = np.array([r[0] for r in REGION]), np.array([r[1] for r in REGION])
    assert np.all(rows >= lo) and np.all(rows <= hi)


def test_a_grid_has_its_counts_and_a_full_turn_of_yaw_once():
    grid = grid_placements(PlacementRegion((0.0, 1.0), (0.0, 1.0), (-180.0, 180.0), (0.2, 0.2)),
                           (3, 2, 4, 1))
    assert len(grid) == 24
    assert sorted({p.yaw_deg for p in grid}) == [-180.0, -90.0, 0.0, 90.0]
    assert {p.height_m for p in grid} == {0.2}


def test_bad_regions_and_counts_are_refused():
    with pytest.raises(InvalidInputError):
        sampled_placements(PlacementRegion((1.0, 0.0), (0.0, 1.0)), 3, 0)
    with pytest.raises(InvalidInputError):
        sampled_placements(REGION, 0, 0)
    with pytest.raises(InvalidInputError):
        grid_placements(REGION, (2, 2, 0, 1))


def test_the_transform_and_the_cell_files_own_placement_round_trip():
    p = Placement(0, 0.4, -1.2, 30.0, 0.25)
    T = p.T_world_base(floor_z_m=0.1)
    assert np.allclose(T[:3, 3], (0.4, -1.2, 0.35))
    back = cell_placement(T, floor_z_m=0.1)
    assert np.allclose(back[1:], p[1:])
    tilted = T.copy()
    tilted[:3, :3] = [[1, 0, 0], [0, 0, -1], [0, 1, 0]]
    with pytest.raises(InvalidInputError, match="upright"):
        cell_placement(tilted)


def test_walls_and_fixed_boxes_block_a_base_overhead_ones_do_not():
    cell = default_cell()
    assert blocked_by(Placement(1, 0.0, 0.0, 0.0, 0.0), cell) is None
    assert blocked_by(Placement(1, 2.2, 0.0, 0.0, 0.0), cell) == "table"
    assert blocked_by(Placement(1, 1.5, 0.0, 0.0, 0.0), cell) == "table"  # the footprint's edge
    assert blocked_by(Placement(1, -2.2, 0.0, 0.0, 0.0), cell) == "fence_back"
    assert blocked_by(Placement(1, 1.05, 2.45, 0.0, 0.0), cell) == "leg_left_near"
    assert blocked_by(Placement(1, 2.7, 2.45, 0.0, 0.0), cell) is None  # under the rail


def test_the_default_region_is_inside_the_fence():
    cell = default_cell()
    r = default_region(cell, (2.37, -0.8, 0.938), (3.37, 0.8, 1.938))
    assert r.x_m == pytest.approx((-2.05, 4.45)) and r.y_m == pytest.approx((-2.55, 2.55))
