"""Section 7's real parts: the shipped panel and pipe elbow, and a mesh of a sphere against the
analytic sphere (:mod:`stereotrack.sim.mesh_sphere`), each run by the report itself.

Each part: its sample's pose, chart and patch (``size="small"``: a 100 x 60 mm patch), raster
passes 50 mm apart at 200 mm/s, the 0.25 m stand-off, the default spray cone, simulated at 4 ms
with every command through the RSI safety layer (:func:`~stereotrack.sim.surface_path_run.
run_surface_path`). Figures: the normal and stand-off errors along the path, and the paint's
thickness over the patch (relative to its mean) as a colour map in the chart's coordinates
(:mod:`stereotrack.paint_map`, as ``surface run --png`` draws it).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from stereotrack.report.section import Size
from stereotrack.sim.surface_path_run import SurfacePathRun

__all__ = ["run_parts", "run_sphere", "summary_row"]

PARTS = ("panel", "elbow")
SMALL_PATCH_M = (0.1, 0.06)


def summary_row(name: str, run: SurfacePathRun) -> tuple[Any, ...]:
    """One table row: normal error max / RMS over the patch and the path, stand-off max / RMS,
    speed error RMS, coverage min / max / std, path length, cycle p99."""
    s = run.summary()
    patch = s["over_patch"]
    return (name, patch["normal_error_deg"]["max"], patch["normal_error_deg"]["rms"],
            s["normal_error_deg"]["max"], patch["standoff_error_mm"]["max"],
            s["standoff_error_mm"]["max"], s["speed_error_pct"]["rms"], s["coverage"]["min"],
            s["coverage"]["max"], s["coverage"]["std"], s["path_length_m"],
            s["cycle_us"]["median"])


def run_parts(out_dir: Path, size: Size) -> tuple[dict[str, SurfacePathRun], Path]:
    """Both shipped parts, and their figure (module docstring)."""
    import matplotlib.pyplot as plt

    from stereotrack.mesh_samples import SAMPLES, load_sample
    from stereotrack.paint_map import draw_paint_map
    from stereotrack.robot import load_robot
    from stereotrack.rsi.pc.factory import T_from_xyz_rpy
    from stereotrack.sim.surface_path_run import run_surface_path
    from stereotrack.tool_path import Chart, patch_vertices, raster_path

    robot = load_robot("kr16_2")
    runs: dict[str, SurfacePathRun] = {}
    fig, axes = plt.subplots(2, 3, figsize=(13, 6.5))
    for row, name in zip(axes, PARTS, strict=True):
        sample = SAMPLES[name]
        surface = load_sample(name, T_from_xyz_rpy(sample.pose_xyz_m, sample.pose_rpy_deg))
        chart = Chart.in_part(surface, sample.chart_centre_part_m, sample.chart_view_part,
                              sample.chart_u_part)
        L, W = (np.asarray(sample.patch_mm) / 1e3 if size == "full" else SMALL_PATCH_M)
        path = raster_path(surface, chart, L, W, 0.05, 0.03)
        patch = patch_vertices(surface, chart, L, W)
        run = run_surface_path(robot, surface, path, patch, np.radians(sample.q0_deg))
        runs[name] = run
        on = run.on_path
        row[0].plot(run.t_s[on], run.normal_error_deg[on], lw=0.8, label="whole path")
        over = np.where(run.over_patch, run.normal_error_deg, np.nan)
        row[0].plot(run.t_s, over, lw=0.8, label="over the patch")
        row[0].set_ylabel(f"{name}: normal error [deg]")
        row[1].plot(run.t_s[on], 1e3 * run.standoff_error_m[on], lw=0.8)
        row[1].set_ylabel("stand-off error [mm]")
        sc = draw_paint_map(row[2], chart, surface, patch, run.thickness, path)
        fig.colorbar(sc, ax=row[2], label="paint / mean")
        for ax in row[:2]:
            ax.grid(True, alpha=0.3)
            ax.set_xlabel("time [s]")
        row[0].legend(fontsize=7)
    axes[0][0].set_title("the tool normal to the part (eq 25), 200 mm/s")
    axes[0][2].set_title("paint over the patch")
    fig.tight_layout()
    path_png = out_dir / "surface_parts.png"
    fig.savefig(path_png, dpi=110)
    plt.close(fig)
    return runs, path_png


def run_sphere(out_dir: Path, size: Size) -> tuple[dict[str, SurfacePathRun], Path]:
    """The icosphere (k = 4) against the analytic sphere, and their figure side by side."""
    import matplotlib.pyplot as plt

    from stereotrack.sim.mesh_sphere import compare_mesh_sphere

    runs = compare_mesh_sphere(4, (0.2, 0.14) if size == "full" else SMALL_PATCH_M)
    fig, axes = plt.subplots(1, 4, figsize=(14, 3.4))
    for name, run in runs.items():
        on = run.on_path
        axes[0].plot(run.t_s[on], run.normal_error_deg[on], lw=0.8, label=name)
        axes[1].plot(run.t_s[on], 1e3 * run.standoff_error_m[on], lw=0.8, label=name)
        V = run.settings.speed_m_s
        speed = np.where(on & run.over_patch, 100 * (run.foot_speed_m_s - V) / V, np.nan)
        axes[2].plot(run.t_s, speed, lw=0.8, label=name)
        axes[3].hist(run.thickness / run.thickness.mean(), bins=20, histtype="step", label=name)
    for ax, label in zip(axes, ("normal error [deg]", "stand-off error [mm]",
                                "speed error over the patch [%]", "vertices"), strict=True):
        ax.set_ylabel(label)
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=7)
        ax.set_xlabel("time [s]")
    axes[3].set_xlabel("paint / mean")
    axes[0].set_title("icosphere (5120 faces) against the sphere", fontsize=9)
    fig.tight_layout()
    path_png = out_dir / "surface_mesh_sphere.png"
    fig.savefig(path_png, dpi=110)
    plt.close(fig)
    return runs, path_png
