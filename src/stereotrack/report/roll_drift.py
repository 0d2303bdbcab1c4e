"""Report section 5: the choice of coordinates and the camera-roll drift (paper, Section V).

With the projection in camera coordinates (eq 14) the last joint, which rolls the camera about
its axis, moves although that does not change the pointing error (eq 24: dPsi/dq_n != 0); with
the projection in world coordinates (eq 22) it does not (dPsi_n/dq_n = 0). Measured on the
same approach runs: the drift of q6 and the change of the image roll (the angle of world-up
in the image, :func:`~stereotrack.objectives.camera_roll_rad`). The two fixes: a weighted
pseudoinverse that keeps q6 still (weight 1e4 on q6), and the null-space roll lock.
Objectives other than the roll lock are off, so that only the task moves the joints.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from stereotrack.objectives import RollLock, camera_roll_rad
from stereotrack.report.section import Section, Size, markdown_table
from stereotrack.robot import load_robot
from stereotrack.sim import SimConfig, SimResult, simulate, summarize

__all__ = ["VARIANTS", "roll_figures", "run"]

STARTS_DEG = ((160.0, -90.0, 90.0, 0.0, 30.0, 0.0), (110.0, -80.0, 90.0, 0.0, 50.0, 0.0))
VARIANTS = ("camera frame (eq 14)", "world frame (eq 22)", "eq 14 + weighted pinv",
            "eq 14 + roll lock")


def roll_figures(result: SimResult) -> tuple[float, float, np.ndarray]:
    """(max |q6 - q6(0)| deg, final image-roll change deg, image roll over time deg)."""
    robot = load_robot("kr16_2")
    q6 = np.degrees(result.q_rad[:, 5] - result.q_rad[0, 5])
    rolls = np.unwrap([camera_roll_rad(robot.camera_pose(q)[1]) for q in result.q_rad])
    roll_deg = np.degrees(rolls - rolls[0])
    return float(np.abs(q6).max()), float(roll_deg[-1]), roll_deg


def _config(variant: str, q0: tuple[float, ...], duration: float) -> SimConfig:
    base = dict(scenario="approach", q0_deg=q0, duration_s=duration,
                joint_centring_gain_per_s=0.0, stand_off_m=None)
    if variant == VARIANTS[1]:
        return SimConfig(task="stereographic_world", **base)
    if variant == VARIANTS[2]:
        return SimConfig(task="stereographic", joint_weights=(1, 1, 1, 1, 1, 1e4), **base)
    if variant == VARIANTS[3]:
        robot = load_robot("kr16_2")
        roll0 = camera_roll_rad(robot.camera_pose(np.radians(q0))[1])
        return SimConfig(task="stereographic", extra_objectives=(RollLock(2.0, roll0),), **base)
    return SimConfig(task="stereographic", **base)


def run(out_dir: Path, size: Size = "full") -> Section:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    duration = 10.0 if size == "full" else 4.0
    starts = STARTS_DEG if size == "full" else STARTS_DEG[:1]
    rows = []
    drift: dict[tuple[int, str], tuple[float, float]] = {}
    fig, ax = plt.subplots(figsize=(7, 3.6))
    for i, q0 in enumerate(starts):
        for variant in VARIANTS:
            res = simulate(_config(variant, q0, duration))
            q6_max, roll_end, roll_deg = roll_figures(res)
            s = summarize(res)
            drift[(i, variant)] = (q6_max, roll_end)
            rows.append((i + 1, variant, q6_max, roll_end, s.final_error_deg))
            if i == 0:
                ax.plot(res.t_s, np.degrees(res.q_rad[:, 5] - res.q_rad[0, 5]), label=variant)
    ax.set_xlabel("time [s]")
    ax.set_ylabel("q6 - q6(0) [deg]")
    ax.set_title("camera roll joint q6 during the approach (start 1)")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    out_dir.mkdir(parents=True, exist_ok=True)
    path = out_dir / "roll_drift.png"
    fig.savefig(path, dpi=120)
    plt.close(fig)
    cam = [drift[(i, VARIANTS[0])][0] for i in range(len(starts))]
    world = [drift[(i, VARIANTS[1])][0] for i in range(len(starts))]
    weighted = [drift[(i, VARIANTS[2])][0] for i in range(len(starts))]
    locked = [abs(drift[(i, VARIANTS[3])][1]) for i in range(len(starts))]
    agrees = min(cam) > 1.0 and max(world) < 1e-6 and max(weighted) < 0.01 and max(locked) < 0.5
    measured = markdown_table(["start", "variant", "max q6 drift [deg]",
                               "image roll change at the end [deg]", "final error [deg]"], rows)
    return Section(
        title="5. Choice of coordinates: camera roll (Section V)",
        claim="With the camera-frame projection the controller also rolls the camera about its "
              "axis (q_n drifts, eq 24), with the world-frame projection it does not; a weighted "
              "pseudoinverse or a null-space term can suppress it.",
        measured=measured + "\n\nThe image roll changes in every variant without the lock, "
        "because pointing a camera through a large angle turns the image with it; only the "
        "roll lock holds it (at the start value).",
        agrees=agrees,
        verdict=(f"q6 drifts {min(cam):.1f}-{max(cam):.1f} deg with eq 14 and "
                 f"{max(world):.1g} deg with eq 22; the weighted pseudoinverse keeps q6 within "
                 f"{max(weighted):.2g} deg and the roll lock ends within {max(locked):.2g} deg of "
                 "the start roll." if agrees else "see the table: a variant did not behave as "
                 "Section V says."),
        figures=(path,),
        numbers={"q6_drift_camera_deg": cam, "q6_drift_world_deg": world,
                 "q6_drift_weighted_deg": weighted, "roll_lock_final_deg": locked},
    )
