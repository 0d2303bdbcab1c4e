"""Report section 7: other tasks (paper, eq 25): a tool kept normal to a curved surface.

A sphere and a cylinder; the null space holds a 0.25 m stand-off and sweeps the tool along the
surface at 0.05 m/s (secondary tasks with strict priority, :mod:`stereotrack.surface_motion`).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from stereotrack.report.section import Section, Size, markdown_table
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
    agrees = worst_align < 0.05 and worst_dist < 1e-3
    return Section(
        title="7. Other tasks: normal to a curved surface (eq 25)",
        claim="With y_spray the negative surface normal, eq 8 aligns the tool normal to the "
              "surface while the null space controls the distance and the motion along it.",
        measured=markdown_table(["surface", "initial alignment [deg]", "initial stand-off error "
                                 "[m]", "max alignment after 3 s [deg]", "max |stand-off error| "
                                 "after 3 s [m]", "path along the surface [m]"], rows),
        agrees=agrees,
        verdict=(f"after 3 s the tool stays within {worst_align:.2g} deg of the normal and "
                 f"{worst_dist * 1000:.2g} mm of the stand-off while it sweeps along the "
                 "surface." if agrees else "see the table."),
        figures=(path,),
        numbers={"max_alignment_deg": worst_align, "max_stand_off_error_m": worst_dist},
    )
