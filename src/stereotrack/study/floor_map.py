"""The study's floor map: each placement's score seen from above, in the cell's world frame.

x, y in metres (the cell's world frame, z up, seen from above). Drawn: the walls (their planes'
traces, the solid side hatched), the fixed boxes and the leader's mount (their footprints), the
leader's workspace box (dashed), each candidate as a dot coloured by its score (0 to 1; a
small tick shows its yaw, the direction of the base's x axis), blocked candidates as grey
crosses, the cell file's own placement as a black square, the best ``BEST_MARKED``
placements ringed with their ranks. matplotlib with the Agg backend; writes a PNG.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

__all__ = ["BEST_MARKED", "plot_floor_map"]

BEST_MARKED = 5


def _pyplot():  # noqa: ANN202
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _box_footprint(box, T: np.ndarray | None = None) -> np.ndarray:  # noqa: ANN001
    """(5, 2) the box's outline seen from above (closed), world frame."""
    hx, hy, _ = 0.5 * np.asarray(box.size_m)
    corners = np.array([[-hx, -hy, 0], [hx, -hy, 0], [hx, hy, 0], [-hx, hy, 0], [-hx, -hy, 0]])
    p = corners @ box.rotation().T + np.asarray(box.center_m)
    if T is not None:
        p = p @ T[:3, :3].T + T[:3, 3]
    return p[:, :2]


def plot_floor_map(cell_file, placements: dict[str, np.ndarray], path: Path) -> Path:  # noqa: ANN001
    """The module docstring's map of ``placements`` (the study's per-placement table)."""
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(8, 6.4))
    cell = cell_file.collision
    x, y = placements["x_m"], placements["y_m"]
    pad = 0.5
    lo = np.array([min(x.min(), cell_file.operator.workspace_min_m[0]) - pad,
                   min(y.min(), cell_file.operator.workspace_min_m[1]) - pad])
    hi = np.array([max(x.max(), cell_file.operator.workspace_max_m[0]) + pad,
                   max(y.max(), cell_file.operator.workspace_max_m[1]) + pad])
    for wall in cell.walls:  # walls facing x or y within 10 m: in the picture
        for axis in (0, 1):
            at = wall.point_m[axis]
            if abs(abs(wall.normal[axis]) - 1.0) < 1e-9 and abs(at) < 10.0:
                lo[axis], hi[axis] = min(lo[axis], at - 0.3), max(hi[axis], at + 0.3)
    for wall in cell.walls:
        n = np.asarray(wall.normal[:2], dtype=float)
        if np.linalg.norm(n) < 1e-9:
            continue
        p0 = np.asarray(wall.point_m[:2], dtype=float)
        d = np.array([-n[1], n[0]]) / np.linalg.norm(n)
        ends = np.array([p0 - 20 * d, p0 + 20 * d])
        ax.plot(ends[:, 0], ends[:, 1], color="0.3", lw=2)
        ax.fill(*np.array([ends[0], ends[1], ends[1] - 0.15 * n, ends[0] - 0.15 * n]).T,
                hatch="///", fill=False, color="0.5", lw=0)
    for box in cell.boxes:
        outline = _box_footprint(box)
        ax.fill(outline[:, 0], outline[:, 1], color="0.75", alpha=0.8, zorder=1)
        ax.text(*outline[:4].mean(axis=0), box.name, fontsize=6, ha="center", va="center")
    T_leader = cell_file.leader.T_world_base()
    for box in cell.leader_mount:
        outline = _box_footprint(box, T_leader)
        ax.fill(outline[:, 0], outline[:, 1], color="0.85", alpha=0.6, zorder=1)
    wl, wh = cell_file.operator.workspace_min_m, cell_file.operator.workspace_max_m
    ax.add_patch(plt.Rectangle((wl[0], wl[1]), wh[0] - wl[0], wh[1] - wl[1], fill=False, ls="--",
                               color="tab:blue", lw=1.5, label="leader workspace", zorder=3))
    blocked = np.array([b != "" for b in placements["blocked"]])
    free = ~blocked
    dots = ax.scatter(x[free], y[free], c=placements["score"][free], cmap="viridis", vmin=0.0,
                      vmax=1.0, s=22, zorder=4, edgecolors="none")
    yaw = np.radians(placements["yaw_deg"])
    ax.quiver(x[free], y[free], np.cos(yaw[free]), np.sin(yaw[free]), color="0.2", scale=40,
              width=0.002, zorder=4)
    ax.scatter(x[blocked], y[blocked], marker="x", color="0.6", s=14, zorder=4, label="blocked")
    lab = placements["placement"] == 0
    ax.scatter(x[lab], y[lab], marker="s", facecolors="none", edgecolors="k", s=90, lw=1.5,
               zorder=5, label="cell file's placement")
    rank = placements["rank"]
    for i in np.flatnonzero((rank <= BEST_MARKED) & free):
        ax.scatter(x[i], y[i], s=160, facecolors="none", edgecolors="tab:red", lw=1.5, zorder=6)
        ax.annotate(str(int(rank[i])), (x[i], y[i]), xytext=(6, 6), textcoords="offset points",
                    color="tab:red", fontsize=8, zorder=6)
    fig.colorbar(dots, ax=ax, label="score (0 to 1)")
    ax.set_xlim(lo[0], hi[0])
    ax.set_ylim(lo[1], hi[1])
    ax.set_aspect("equal")
    ax.set_xlabel("x [m] (cell frame)")
    ax.set_ylabel("y [m]")
    ax.set_title(f"{cell_file.name}: where to bolt the follower (best {BEST_MARKED} ringed red)")
    ax.legend(fontsize=7, loc="upper right")
    ax.grid(True, alpha=0.3)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path
