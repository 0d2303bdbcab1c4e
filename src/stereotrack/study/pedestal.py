"""The pedestal a placement's follower stands on, as a fixed collision object of its cell.

A placement (:class:`~stereotrack.study.placements.Placement`) raises the follower's base by
``height_m`` above the floor. The pedestal is the box under it, world frame, z up, metres:

    centre  (x_m, y_m, floor_z + height_m / 2)
    sides   (PEDESTAL_SIDE_M, PEDESTAL_SIDE_M, height_m)   turned by the base's yaw_deg

from the floor to the base's mounting face: a square column ``PEDESTAL_SIDE_M`` a side,
inscribed in the base's footprint disc (:data:`~stereotrack.study.placements.
FOOTPRINT_RADIUS_M`: half its diagonal, 0.346 m, is inside the disc's 0.35 m), so a placement
that :func:`~stereotrack.study.placements.blocked_by` lets stand has its pedestal clear of the
walls and fixed boxes too. A placement on the floor (height 0) has none.

:func:`with_pedestal` adds it to the cell as a box named :data:`PEDESTAL_NAME`
(``cell/follower_pedestal`` in the collision model): the follower's capsules are checked
against it as against any fixed object (the follower's avoidance keeps clear of it, and it is in
the run's clearance), except the base (standing on it) and link_1 (turning about the vertical
above its top: a constant 0.21 m with the fitted capsules), which
:data:`~stereotrack.collision.model.DEFAULT_EXCLUDED_PAIRS` leaves out. The leader's distance to
it, and the line of sight past it, are taken after each run
(:meth:`~stereotrack.study.placement_run.PlacedFollower.pedestal_clearance_m`,
:mod:`stereotrack.study.sight_line`).
"""

from __future__ import annotations

from stereotrack.collision.cell_file import CellBox, CellDescription
from stereotrack.study.placements import Placement

__all__ = ["PEDESTAL_NAME", "PEDESTAL_SIDE_M", "pedestal_box", "with_pedestal"]

PEDESTAL_SIDE_M = 0.49
"""Side of the pedestal's square section (m): inscribed in the footprint disc."""
PEDESTAL_NAME = "follower_pedestal"
"""Its name in the cell (``cell/follower_pedestal`` in the collision model)."""
MIN_HEIGHT_M = 1e-3
"""A pedestal lower than this (m) is no pedestal: the base is on the floor."""


def pedestal_box(placement: Placement, floor_z_m: float = 0.0) -> CellBox | None:
    """The placement's pedestal (module docstring), None on the floor."""
    h = float(placement.height_m)
    if h < MIN_HEIGHT_M:
        return None
    return CellBox(PEDESTAL_NAME, (PEDESTAL_SIDE_M, PEDESTAL_SIDE_M, h),
                   (float(placement.x_m), float(placement.y_m), floor_z_m + 0.5 * h),
                   (0.0, 0.0, float(placement.yaw_deg)), "boxes")


def with_pedestal(cell: CellDescription, placement: Placement) -> CellDescription:
    """The cell with the placement's pedestal among its boxes (the cell itself on the floor)."""
    floor = cell.floor_z_m if cell.floor_z_m is not None else 0.0
    box = pedestal_box(placement, floor)
    if box is None:
        return cell
    return cell._replace(boxes=(*cell.boxes, box))
