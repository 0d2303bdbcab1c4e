"""Plots of runs in the style of the paper's Fig. 4 (approach) and Fig. 5 (tracking).

matplotlib with the Agg backend (no display needed); each function writes a PNG and returns its
path.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

from stereotrack.sim.simulator import SimResult

__all__ = ["plot_angle_error", "plot_tracking"]


def _pyplot():  # noqa: ANN202
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def plot_angle_error(
    runs: Sequence[SimResult], labels: Sequence[str], path: Path, title: str = "", log: bool = False
) -> Path:
    """Angle error acos(e3 . (p - x)/|p - x|) over time for several runs (Fig. 4a)."""
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(7, 3.6))
    for run, label in zip(runs, labels, strict=True):
        ax.plot(run.t_s, np.degrees(run.angle_error_rad), label=label, lw=1.2)
    ax.set_xlabel("time [s]")
    ax.set_ylabel("angle error [deg]")
    if log:
        ax.set_yscale("log")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title(title or "angle error")
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def plot_tracking(run: SimResult, path: Path, title: str = "") -> Path:
    """Fig. 5: angle error with a scaled |p - p0| dotted (a), and p(t) - p(0) per axis (b)."""
    plt = _pyplot()
    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(7, 5.4), sharex=True)
    deg = np.degrees(run.angle_error_rad)
    dp = run.p_world_m - run.p_world_m[0]
    norm = np.linalg.norm(dp, axis=1)
    ax1.plot(run.t_s, deg, lw=1.0, label="angle error [deg]")
    if norm.max() > 0:
        ax1.plot(run.t_s, norm / norm.max() * max(deg.max(), 1e-9), ":", lw=1.0,
                 label="|p - p0| (scaled)")
    ax1.set_ylabel("angle error [deg]")
    ax1.grid(True, alpha=0.3)
    ax1.legend(fontsize=8)
    ax1.set_title(title or "tracking")
    for i, axis in enumerate("xyz"):
        ax2.plot(run.t_s, dp[:, i], lw=1.0, label=f"p_{axis} - p0_{axis}")
    ax2.set_xlabel("time [s]")
    ax2.set_ylabel("leader end effector [m]")
    ax2.grid(True, alpha=0.3)
    ax2.legend(fontsize=8)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path
