"""Candidate follower placements on the cell's floor: where the base could be bolted.

A placement is the follower base's pose in the world (cell) frame, z up: its floor position
(x_m, y_m), its yaw about the vertical (deg) and the height of the pedestal it stands on
(height_m, 0: on the floor):

    T_world_base = [[Rz(yaw), (x, y, floor_z + height)], [0, 1]]

Candidates come from a region (x range, y range, yaw range, height range): seeded uniform
samples (:func:`sampled_placements`) or a grid (:func:`grid_placements`); the cell file's own
placement (:func:`cell_placement`) is always a candidate, with ``index`` 0.

A placement is blocked (:func:`blocked_by`) when the base's footprint (a disc of
``FOOTPRINT_RADIUS_M`` about (x, y), from the floor to the base's top, ``height_m +
BASE_HEIGHT_M``) meets a wall's solid side or a fixed box of the collision cell: the collision
model leaves the fixed base out of its pairs (its distances to the cell are constants), so this
is checked here, once per candidate. Tilted bases (roll, pitch) are not candidates.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from stereotrack.errors import InvalidInputError

__all__ = ["BASE_HEIGHT_M", "FOOTPRINT_RADIUS_M", "Placement", "PlacementRegion", "blocked_by",
           "cell_placement", "default_region", "grid_placements", "sampled_placements"]

FOOTPRINT_RADIUS_M = 0.35
"""Radius of the base's footprint (a KR 16's base plate is about 0.6 m across) and of its
pedestal."""
BASE_HEIGHT_M = 0.4
"""Height of the base above its mounting face (the KR 16's base and A1 housing)."""


class Placement(NamedTuple):
    """One candidate: the base at (x_m, y_m) on a pedestal of height_m, turned by yaw_deg."""

    index: int
    """0: the cell file's own placement; 1..N: the candidates."""
    x_m: float
    y_m: float
    yaw_deg: float
    height_m: float

    def T_world_base(self, floor_z_m: float = 0.0) -> np.ndarray:
        """The module docstring's transform."""
        c, s = math.cos(math.radians(self.yaw_deg)), math.sin(math.radians(self.yaw_deg))
        T = np.eye(4)
        T[:2, :2] = [[c, -s], [s, c]]
        T[:3, 3] = (self.x_m, self.y_m, floor_z_m + self.height_m)
        return T


class PlacementRegion(NamedTuple):
    """Ranges (lo, hi) of the candidates' coordinates; lo == hi fixes a coordinate."""

    x_m: tuple[float, float]
    y_m: tuple[float, float]
    yaw_deg: tuple[float, float] = (-180.0, 180.0)
    height_m: tuple[float, float] = (0.0, 0.6)

    def checked(self) -> PlacementRegion:
        for name, (lo, hi) in zip(self._fields, self, strict=True):
            if not (math.isfinite(lo) and math.isfinite(hi) and lo <= hi):
                raise InvalidInputError(f"placement region {name}", "finite lo <= hi",
                                        f"{lo}, {hi}")
        if self.height_m[0] < 0:
            raise InvalidInputError("placement region height_m", "pedestal heights >= 0 m",
                                    f"{self.height_m}")
        return self


def default_region(cell, workspace_min_m: tuple[float, float, float],  # noqa: ANN001
                   workspace_max_m: tuple[float, float, float]) -> PlacementRegion:
    """The floor inside the cell's vertical walls, less the footprint's radius (where a wall
    is missing on a side: the workspace box's side + 3 m); any yaw, pedestals up to 0.6 m."""
    lo = [workspace_min_m[0] - 3.0, workspace_min_m[1] - 3.0]
    hi = [workspace_max_m[0] + 3.0, workspace_max_m[1] + 3.0]
    for wall in cell.walls:
        n = np.asarray(wall.normal, dtype=float)
        for axis in (0, 1):
            if abs(abs(n[axis]) - 1.0) < 1e-9:  # a wall normal to x or y
                at = wall.point_m[axis]
                if n[axis] > 0:
                    lo[axis] = at + FOOTPRINT_RADIUS_M
                else:
                    hi[axis] = at - FOOTPRINT_RADIUS_M
    return PlacementRegion((lo[0], hi[0]), (lo[1], hi[1]))


def sampled_placements(region: PlacementRegion, n: int, seed: int) -> list[Placement]:
    """``n`` seeded candidates, uniform in the region (indices 1..n)."""
    if not (isinstance(n, int) and n >= 1):
        raise InvalidInputError("placements", "a number >= 1", f"{n!r}")
    region = region.checked()
    rng = np.random.default_rng([seed, 0x1A40])
    lo = np.array([r[0] for r in region])
    hi = np.array([r[1] for r in region])
    u = rng.uniform(size=(n, 4))
    rows = lo + u * (hi - lo)
    return [Placement(i + 1, *(float(v) for v in row)) for i, row in enumerate(rows)]


def grid_placements(region: PlacementRegion, counts: tuple[int, int, int, int]) -> list[Placement]:
    """A grid of counts[i] values per coordinate (x, y, yaw, height), each range's ends
    included (a count of 1: the range's middle; a yaw range of 360 deg: its start only once)."""
    region = region.checked()
    if len(counts) != 4 or not all(isinstance(c, int) and c >= 1 for c in counts):
        raise InvalidInputError("grid", "4 counts >= 1 (x, y, yaw, height)", f"{counts}")
    axes = []
    for (lo, hi), c, name in zip(region, counts, region._fields, strict=True):
        if c == 1:
            axes.append(np.array([0.5 * (lo + hi)]))
        elif name == "yaw_deg" and math.isclose(hi - lo, 360.0):
            axes.append(lo + (hi - lo) * np.arange(c) / c)
        else:
            axes.append(np.linspace(lo, hi, c))
    mesh = np.meshgrid(*axes, indexing="ij")
    rows = np.column_stack([m.ravel() for m in mesh])
    return [Placement(i + 1, *(float(v) for v in row)) for i, row in enumerate(rows)]


def cell_placement(T_world_base: np.ndarray, floor_z_m: float = 0.0) -> Placement:
    """The cell file's follower base as a placement (index 0): its yaw, its height above the
    floor; a base that is not upright is refused."""
    T = np.asarray(T_world_base, dtype=float)
    if not np.allclose(T[:3, 2], (0.0, 0.0, 1.0), atol=1e-9):
        raise InvalidInputError("follower base_rpy_deg", "an upright base (roll = pitch = 0)",
                                f"a base z axis {np.round(T[:3, 2], 6).tolist()}")
    yaw = math.degrees(math.atan2(T[1, 0], T[0, 0]))
    return Placement(0, float(T[0, 3]), float(T[1, 3]), yaw, float(T[2, 3] - floor_z_m))


def blocked_by(placement: Placement, cell) -> str | None:  # noqa: ANN001 (a CellDescription)
    """The name of the first wall or fixed box the base's footprint meets (module docstring),
    or None. Boxes are taken by their axis-aligned bounds (a rotated box, conservatively)."""
    floor = cell.floor_z_m if cell.floor_z_m is not None else 0.0
    x, y, r = placement.x_m, placement.y_m, FOOTPRINT_RADIUS_M
    top = floor + placement.height_m + BASE_HEIGHT_M
    for wall in cell.walls:
        n = np.asarray(wall.normal, dtype=float)
        horizontal = math.hypot(n[0], n[1])
        # the lowest signed distance over the footprint's cylinder (z from floor to top)
        d = n[0] * x + n[1] * y - wall.offset_m - r * horizontal + min(n[2] * floor, n[2] * top)
        if d < 0.0:
            return wall.name
    for box in cell.boxes:
        half = 0.5 * np.abs(box.rotation()) @ np.asarray(box.size_m, dtype=float)
        c = np.asarray(box.center_m, dtype=float)
        if c[2] - half[2] >= top or c[2] + half[2] <= floor:
            continue
        dx = max(abs(x - c[0]) - half[0], 0.0)
        dy = max(abs(y - c[1]) - half[1], 0.0)
        if dx * dx + dy * dy < r * r:
            return box.name
    return None
