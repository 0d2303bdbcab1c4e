"""Report section 2: tracking (paper, Fig. 5) and, beyond the paper, the leader estimator.

The follower tracks the leader's end effector under the seeded operator-like motion with only
delayed, noisy position measurements (12 ms period, 36 ms delay, 0.5 mm noise, leader speed up
to 0.5 m/s at about 1.5 m). The paper's controller has P = 0; stereotrack's ``kalman``
estimate predicts the leader across the delay and feeds its velocity into P (eq 19). Both run on
the same trajectory, seed, delay and noise. The sweep over the leader's top speed gives the
speed at which the paper's controller stays within its +-1 degree.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from stereotrack.report.section import Section, Size, markdown_table
from stereotrack.sim import SimConfig, simulate, summarize
from stereotrack.sim.plots import plot_tracking

__all__ = ["DEFAULTS", "run", "speed_sweep"]

DEFAULTS = dict(scenario="tracking", period_s=0.012, delay_s=0.036, noise_m=0.0005)


def speed_sweep(speeds_m_s: list[float], duration_s: float, seed: int = 0
                ) -> dict[str, list[float]]:
    """Maximum angle error after settling against the leader's top speed, per estimator."""
    out: dict[str, list[float]] = {"none": [], "kalman": []}
    for v in speeds_m_s:
        for est in out:
            s = summarize(simulate(SimConfig(**DEFAULTS, estimator=est, leader_speed_m_s=v,
                                             duration_s=duration_s, seed=seed)))
            out[est].append(float(s.max_error_deg_after_settle or np.nan))
    return out


def run(out_dir: Path, size: Size = "full") -> Section:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    duration = 30.0 if size == "full" else 8.0
    speeds = [0.05, 0.1, 0.15, 0.2, 0.3, 0.4, 0.5] if size == "full" else [0.1, 0.5]
    runs = {est: simulate(SimConfig(**DEFAULTS, estimator=est, duration_s=duration))
            for est in ("none", "kalman", "exact")}
    sums = {est: summarize(r) for est, r in runs.items()}
    fig_paper = plot_tracking(runs["none"], out_dir / "tracking_paper.png",
                              title="tracking, P = 0 (the paper's controller; cf. Fig. 5)")
    fig_kalman = plot_tracking(runs["kalman"], out_dir / "tracking_kalman.png",
                               title="tracking, Kalman estimate of the leader's velocity in P")
    sweep = speed_sweep(speeds, duration_s=min(duration, 20.0))
    fig, ax = plt.subplots(figsize=(7, 3.6))
    ax.semilogy(speeds, sweep["none"], "o-", label="P = 0 (paper)")
    ax.semilogy(speeds, sweep["kalman"], "s-", label="Kalman estimate in P")
    ax.axhline(1.0, color="k", lw=0.8, ls="--", label="1 deg")
    ax.set_xlabel("leader top speed [m/s]")
    ax.set_ylabel("max angle error after 1 s [deg]")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title("tracking error against leader speed (36 ms delay, 0.5 mm noise)")
    fig.tight_layout()
    path = out_dir / "tracking_vs_speed.png"
    fig.savefig(path, dpi=120)
    plt.close(fig)

    paper, kalman = sums["none"], sums["kalman"]
    ratio_max = paper.max_error_deg_after_settle / kalman.max_error_deg_after_settle
    ratio_rms = paper.rms_error_deg_after_settle / kalman.rms_error_deg_after_settle
    within = [v for v, e in zip(speeds, sweep["none"], strict=True) if e <= 1.0]
    fastest_within = max(within) if within else None
    rows = [(est, s.max_error_deg_after_settle, s.rms_error_deg_after_settle,
             s.max_joint_speed_ratio) for est, s in sums.items()]
    sweep_rows = [(v, a, b) for v, a, b in zip(speeds, sweep["none"], sweep["kalman"],
                                                strict=True)]
    measured = (
        markdown_table(["target estimate", "max error [deg]", "RMS error [deg]",
                        "max joint speed / limit"], rows)
        + f"\n\n{duration:g} s, errors after the first second. `exact` is an oracle (the true "
        "leader velocity, no delay), for reference. Improvement with the estimator: "
        f"max {ratio_max:.1f}x, RMS {ratio_rms:.1f}x.\n\n"
        + markdown_table(["leader top speed [m/s]", "P = 0: max error [deg]",
                          "Kalman: max error [deg]"], sweep_rows)
    )
    agrees = ratio_max >= 20.0 and ratio_rms >= 20.0
    verdict = (
        f"the paper's P = 0 controller stays within 1 deg up to a leader speed of "
        f"{fastest_within} m/s here (its experiment reports +-1 deg at operator speeds) and "
        f"reaches {paper.max_error_deg_after_settle:.2f} deg at 0.5 m/s; the leader estimate "
        f"cuts the maximum error {ratio_max:.0f}-fold and the RMS {ratio_rms:.0f}-fold "
        "(target: 20-fold)." if agrees else
        f"the estimator improved the error only {ratio_max:.1f}x (max) and {ratio_rms:.1f}x "
        "(RMS), short of the 20x target."
    )
    return Section(
        title="2. Tracking (Fig. 5) and the leader estimator",
        claim="With only delayed position measurements (P = 0) the tracking error is within "
              "+-1 deg; it is due to the unknown leader velocity. Target beyond the paper: an "
              "estimate of the leader's velocity in P lowers the maximum and RMS error at least "
              "20-fold on the same trajectory.",
        measured=measured,
        agrees=agrees,
        verdict=verdict,
        figures=(fig_paper, fig_kalman, path),
        numbers={"ratio_max": ratio_max, "ratio_rms": ratio_rms,
                 "paper_max_deg": paper.max_error_deg_after_settle,
                 "kalman_max_deg": kalman.max_error_deg_after_settle,
                 "fastest_within_1deg_m_s": fastest_within},
    )
