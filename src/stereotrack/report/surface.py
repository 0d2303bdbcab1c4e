"""Report section 7: other tasks (paper, eq 25): a tool kept normal to a curved surface.

A sphere and a cylinder; the null space holds a 0.25 m stand-off and sweeps the tool along the
surface at 0.05 m/s (secondary tasks with strict priority, :mod:`stereotrack.surface_motion`).
Then real parts given as meshes (:mod:`stereotrack.report.surface_meshes`): the shipped panel
and pipe elbow along raster passes, with the paint's uniformity, and a mesh of a sphere against
the analytic sphere on one path.

Targets (the issue's, beyond the paper): over the patch the tool within 3 deg of the normal and
2 mm of the stand-off, the paint within 15 % (std / mean), no command beyond the safety layer's
limits; the mesh sphere's figures those of the analytic sphere but for its facets (normal error
RMS under 1 deg, the paint's std within 0.02).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from stereotrack.report.section import Section, Size, markdown_table
from stereotrack.report.surface_meshes import run_parts, run_sphere, summary_row
from stereotrack.robot import load_robot
from stereotrack.sim.surface_run import default_surfaces, run_surface_task

__all__ = ["run"]


def run(out_dir: Path, size: Size = "full") -> Section:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    duration = 15.0 if size == "full" else 5.0
    robot = load_robot("kr16_2")
    rows = []
    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(7, 5), sharex=True)
    worst_align, worst_dist = 0.0, 0.0
    for name, (surface, q0) in default_surfaces().items():
        r = run_surface_task(robot, surface, q0, duration_s=duration)
        late = r.t_s > 3.0
        a = float(r.alignment_error_deg[late].max())
        d = float(np.abs(r.distance_error_m[late]).max())
        worst_align, worst_dist = max(worst_align, a), max(worst_dist, d)
        rows.append((name, float(r.alignment_error_deg[0]), float(r.distance_error_m[0]), a, d,
                     float(r.path_length_m[-1])))
        ax1.semilogy(r.t_s, np.maximum(r.alignment_error_deg, 1e-8), label=name)
        ax2.plot(r.t_s, r.distance_error_m * 1000, label=name)
    ax1.set_ylabel("alignment error [deg]")
    ax2.set_ylabel("stand-off error [mm]")
    ax2.set_xlabel("time [s]")
    for ax in (ax1, ax2):
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8)
    ax1.set_title("tool normal to a surface, stand-off and sweep in the null space (eq 25)")
    fig.tight_layout()
    out_dir.mkdir(parents=True, exist_ok=True)
    path = out_dir / "surface_task.png"
    fig.savefig(path, dpi=120)
    plt.close(fig)
    analytic_ok = worst_align < 0.05 and worst_dist < 1e-3
    parts, parts_png = run_parts(out_dir, size)
    spheres, sphere_png = run_sphere(out_dir, size)
    part_rows = [summary_row(name, r) for name, r in parts.items()]
    sphere_rows = [summary_row(name, r) for name, r in spheres.items()]
    parts_ok = all(row[1] < 3.0 and row[4] < 2.0 and row[9] < 0.15 for row in part_rows) and all(
        r.commands_beyond_limits == 0 for r in parts.values())
    mesh, exact = (spheres[k].summary() for k in ("mesh", "analytic"))
    sphere_ok = (mesh["normal_error_deg"]["rms"] < 1.0 and exact["normal_error_deg"]["max"] < 0.05
                 and abs(mesh["coverage"]["std"] - exact["coverage"]["std"]) < 0.02)
    agrees = analytic_ok and parts_ok and sphere_ok
    header = ["part", "normal max, patch [deg]", "normal RMS, patch [deg]",
              "normal max, path [deg]", "stand-off max, patch [mm]", "stand-off max, path [mm]",
              "speed error RMS [%]", "paint min", "paint max", "paint std", "path [m]",
              "cycle median [us]"]
    measured = "\n\n".join([
        "Analytic surfaces (sweep at 0.05 m/s):",
        markdown_table(["surface", "initial alignment [deg]", "initial stand-off error [m]",
                        "max alignment after 3 s [deg]", "max |stand-off error| after 3 s [m]",
                        "path along the surface [m]"], rows),
        "The shipped parts (meshes), raster passes 50 mm apart at 200 mm/s, 0.25 m stand-off, "
        "simulated at 4 ms through the RSI safety layer (paint relative to its mean over the "
        "patch; `stereotrack surface run --sample NAME --simulate`):",
        markdown_table(header, part_rows),
        "A mesh of a sphere (icosphere, 5120 faces, r 0.35 m) against the analytic sphere, one "
        "path, both measured against the analytic sphere:",
        markdown_table(["surface", *header[1:]], sphere_rows),
    ])
    return Section(
        title="7. Other tasks: normal to a curved surface (eq 25)",
        claim="With y_spray the negative surface normal, eq 8 aligns the tool normal to the "
              "surface while the null space controls the distance and the motion along it; "
              "on real parts given as meshes too (the issue's targets: within 3 deg and 2 mm "
              "over the patch, paint within 15 %, the mesh sphere as the analytic one but for "
              "its facets).",
        measured=measured,
        agrees=agrees,
        verdict=(f"after 3 s the tool stays within {worst_align:.2g} deg of the analytic "
                 f"surfaces' normal and {worst_dist * 1000:.2g} mm of the stand-off; over the "
                 f"parts' patches within {max(r[1] for r in part_rows):.2g} deg and "
                 f"{max(r[4] for r in part_rows):.2g} mm, the paint's std "
                 f"{max(r[9] for r in part_rows):.2g} of its mean; the mesh sphere's normal "
                 f"error RMS {mesh['normal_error_deg']['rms']:.2g} deg against "
                 f"{exact['normal_error_deg']['rms']:.2g} deg (its facets' normals blended at "
                 f"the stand-off), its paint's std {mesh['coverage']['std']:.3g} against "
                 f"{exact['coverage']['std']:.3g}." if agrees else "see the tables."),
        figures=(path, parts_png, sphere_png),
        numbers={"max_alignment_deg": worst_align, "max_stand_off_error_m": worst_dist,
                 "parts": {name: r.summary() for name, r in parts.items()},
                 "mesh_sphere": {"mesh": mesh, "analytic": exact}},
    )
