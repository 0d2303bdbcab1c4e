"""Raster paths: passes spaced as asked over the whole patch, turnarounds with the spray off,
on the surface; a CSV path; bad input."""

from __future__ import annotations

import numpy as np
import pytest

import stereotrack as st
from stereotrack.mesh_samples import SAMPLES, load_sample
from stereotrack.rsi.pc.factory import T_from_xyz_rpy
from stereotrack.tool_path import Chart, patch_vertices, path_from_csv, raster_path

SAMPLE = SAMPLES["panel"]
PANEL = load_sample("panel", T_from_xyz_rpy(SAMPLE.pose_xyz_m, SAMPLE.pose_rpy_deg))
CHART = Chart.in_part(PANEL, SAMPLE.chart_centre_part_m, SAMPLE.chart_view_part,
                      SAMPLE.chart_u_part, 30.0)


def test_raster_covers_the_patch_with_the_spacing() -> None:
    L, W, spacing = 0.3, 0.2, 0.04
    path = raster_path(PANEL, CHART, L, W, spacing, margin_m=0.02, step_m=0.002)
    assert np.all(np.abs([PANEL.signed_distance_m(p) for p in path.points_world_m[::25]])
                  < 1e-5)  # chords between ray hits 2 mm apart
    steps = np.linalg.norm(np.diff(path.points_world_m, axis=0), axis=1)
    assert steps.max() < 0.0021
    uv = CHART.coordinates(path.points_world_m)
    on = uv[path.spray_on]
    passes = np.unique(np.round(on[:, 1] / spacing * 2) / 2)
    assert np.diff(passes) == pytest.approx(np.ones(len(passes) - 1))  # spaced as asked
    assert on[:, 1].min() <= -W / 2 + 1e-9 and on[:, 1].max() >= W / 2 - 1e-9
    assert np.abs(uv[~path.spray_on][:, 0]).min() > L / 2 + 0.02 - 1e-6  # turnarounds outside
    vertices = CHART.coordinates(PANEL.vertices_m[patch_vertices(PANEL, CHART, L, W)])
    for p in vertices:  # every patch vertex within half a spacing of a pass, across
        gap = np.min(np.linalg.norm(on - p, axis=1))
        assert gap <= spacing / 2 + 0.002


def test_path_from_csv_lies_on_the_surface(tmp_path) -> None:
    csv = tmp_path / "path.csv"
    csv.write_text("x_mm,y_mm,z_mm,spray\n-100,0,50,1\n100,0,80,1\n100,50,80,0\n")
    path = path_from_csv(PANEL, csv, step_m=0.005)
    assert path.length_m == pytest.approx(0.25, abs=0.01)
    assert abs(PANEL.signed_distance_m(path.points_world_m[10])) < 1e-5
    assert path.spray_on[0] and not path.spray_on[-1]


def test_bad_paths_are_refused(tmp_path) -> None:
    with pytest.raises(st.InvalidInputError, match="off it"):
        raster_path(PANEL, CHART, 2.0, 0.05, 0.05)  # longer than the part: off it
    for spacing in (0.0, -1.0, float("nan")):
        with pytest.raises(st.InvalidInputError, match="spacing"):
            raster_path(PANEL, CHART, 0.2, 0.1, spacing)
    with pytest.raises(st.InvalidInputError, match="not found"):
        path_from_csv(PANEL, tmp_path / "none.csv")
    bad = tmp_path / "bad.csv"
    bad.write_text("x,y,z\n1,2,nan\n")
    with pytest.raises(st.InvalidInputError, match="two or more rows"):
        path_from_csv(PANEL, bad)
