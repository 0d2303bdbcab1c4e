"""The painter's picture: the paint's thickness over the patch, relative to its mean, as a colour
map in the chart's coordinates (the plane the passes are laid in, seen along the tool), with the
tool path's sprayed stretches over it (``stereotrack surface run --png``, the report's section 7).

Each patch vertex is one dot coloured by thickness / mean (the deposition estimate of
:mod:`stereotrack.deposition`, integrated over the run); the colour scale is fixed to
``[0.6, 1.4]`` so that two maps compare at a glance; the title carries the uniformity figures
(min / max / standard deviation of the relative thickness).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from stereotrack.errors import InvalidInputError

__all__ = ["draw_paint_map", "save_paint_map"]

SCALE = (0.6, 1.4)
"""The colour scale's ends (paint / mean)."""


def draw_paint_map(ax: Any, chart: Any, surface: Any, patch_vertices: np.ndarray,
                   thickness: np.ndarray, path: Any = None) -> Any:
    """Draw on matplotlib axes ``ax``; returns the scatter (for a colour bar).

    Raises:
        InvalidInputError: no paint on the patch (a run that ended before it).
    """
    t = np.asarray(thickness, dtype=float)
    if t.size == 0 or not np.all(np.isfinite(t)) or t.mean() <= 0:
        raise InvalidInputError("thickness", "paint on the patch (a run that reached it)",
                                "none")
    uv = 1e3 * chart.coordinates(surface.vertices_m[patch_vertices])
    sc = ax.scatter(uv[:, 0], uv[:, 1], c=t / t.mean(), cmap="viridis", s=40, vmin=SCALE[0],
                    vmax=SCALE[1])
    if path is not None:
        p = 1e3 * chart.coordinates(path.points_world_m)
        on = np.asarray(path.spray_on, dtype=bool)
        ax.plot(np.where(on, p[:, 0], np.nan), np.where(on, p[:, 1], np.nan), color="tab:red",
                lw=0.7, alpha=0.6, label="the tool's path, spraying")
        ax.legend(fontsize=7, loc="upper right")
    ax.set_aspect("equal")
    ax.set_xlabel("along the passes [mm]")
    ax.set_ylabel("across [mm]")
    return sc


def save_paint_map(path_png: Path | str, chart: Any, surface: Any, patch_vertices: np.ndarray,
                   thickness: np.ndarray, path: Any = None, title: str = "") -> Path:
    """The map alone as a PNG (module docstring); returns its path."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from stereotrack.deposition import uniformity

    out = Path(path_png)
    if out.suffix.lower() != ".png":
        raise InvalidInputError("--png", "a file name ending in .png", str(out))
    u = uniformity(np.asarray(thickness, dtype=float))
    fig, ax = plt.subplots(figsize=(7.5, 5.0))
    try:
        sc = draw_paint_map(ax, chart, surface, patch_vertices, thickness, path)
        fig.colorbar(sc, ax=ax, label="paint / mean")
        ax.set_title(f"{title}{': ' if title else ''}paint over the patch, min {u.min:.2f} "
                     f"max {u.max:.2f} std {u.std:.3f}", fontsize=9)
        fig.tight_layout()
        fig.savefig(out, dpi=110)
    finally:
        plt.close(fig)
    return out
