"""Shared by the surface-run tests: the shipped pipe elbow with a small patch, and a person's
enabling input (a test double of :class:`stereotrack.cell.operator_input.OperatorInput`)."""

from __future__ import annotations

import numpy as np

from stereotrack.cell.operator_input import InputLostError, OperatorSample
from stereotrack.mesh_samples import SAMPLES, load_sample
from stereotrack.rsi.pc.factory import T_from_xyz_rpy
from stereotrack.tool_path import Chart, patch_vertices, raster_path


def elbow(pose=None):  # noqa: ANN001, ANN201
    sample = SAMPLES["elbow"]
    T = T_from_xyz_rpy(*(pose or (sample.pose_xyz_m, sample.pose_rpy_deg)))
    surface = load_sample("elbow", T)
    chart = Chart.in_part(surface, sample.chart_centre_part_m, sample.chart_view_part,
                          sample.chart_u_part)
    path = raster_path(surface, chart, 0.1, 0.06, 0.05, 0.03)
    return surface, path, patch_vertices(surface, chart, 0.1, 0.06)


class Hand:
    """A person's enabling input (OperatorInput): held, but released over ``released_s`` and
    gone (InputLostError) from ``lost_at_s``, on the planner's clock."""

    def __init__(self, released_s: tuple[float, float] = (0.0, 0.0),
                 lost_at_s: float = float("inf")) -> None:
        self.released_s = released_s
        self.lost_at_s = lost_at_s
        self.seq = 0

    def sample(self, t_s: float):  # noqa: ANN201
        if t_s >= self.lost_at_s:
            raise InputLostError("the gamepad was unplugged")
        self.seq += 1
        held = not (self.released_s[0] <= t_s < self.released_s[1])
        return OperatorSample(np.zeros(3), held, t_s, self.seq)

    def close(self) -> None:
        return None
