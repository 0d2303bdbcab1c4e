"""``stereotrack demo``: the paper's two experiments on built-in defaults.

1. Approach (Fig. 4): three static-leader starts, one facing away, with the stereographic task,
   and the facing-away start with the orthographic task (which settles 180 degrees wrong).
2. Tracking (Fig. 5): the leader moves under an operator-like motion with delayed, noisy
   measurements; the paper's P = 0 controller, and the same run with the Kalman estimate of the
   leader's velocity in P (``tracking+KF``).

Prints a summary table and writes plots, CSVs and summary.json files to ``--out``.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

__all__ = ["register"]

APPROACH_STARTS_DEG = (
    (60.0, -70.0, 100.0, 30.0, 40.0, 0.0),
    (110.0, -80.0, 90.0, 0.0, 50.0, 0.0),
    (175.0, -90.0, 90.0, 0.0, 0.0, 0.0),
)


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("demo", help="run the paper's experiments on built-in defaults",
                       description="Approach and tracking runs of the leader-follower cell; "
                       "writes plots and CSVs.")
    p.add_argument("--out", type=Path, default=Path("out"), help="output folder (default out/)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from stereotrack.cli.arguments import output_dir
    from stereotrack.sim import SimConfig, simulate, summarize
    from stereotrack.sim.plots import plot_angle_error, plot_tracking
    from stereotrack.sim.record import write_csv

    out: Path = output_dir(args.out, "--out")
    rows = []
    approach_runs, labels = [], []
    for i, q0 in enumerate(APPROACH_STARTS_DEG):
        for task in ("stereographic",) + (("orthographic",) if i == 2 else ()):
            res = simulate(SimConfig(scenario="approach", task=task, q0_deg=q0))
            approach_runs.append(res)
            labels.append(f"{task}, start {i + 1}")
            rows.append((f"approach {i + 1}", res, summarize(res)))
            write_csv(res, out / f"approach_{i + 1}_{task}.csv")
    plot_angle_error(approach_runs, labels, out / "approach.png",
                     title="approach transients (cf. paper Fig. 4)")
    track = simulate(SimConfig(scenario="tracking", delay_s=0.036, noise_m=0.0005))
    rows.append(("tracking", track, summarize(track)))
    write_csv(track, out / "tracking.csv")
    plot_tracking(track, out / "tracking.png",
                  title="tracking, 36 ms delay, 0.5 mm noise, P = 0 (cf. paper Fig. 5)")
    kalman = simulate(SimConfig(scenario="tracking", delay_s=0.036, noise_m=0.0005,
                                estimator="kalman"))
    rows.append(("tracking+KF", kalman, summarize(kalman)))
    write_csv(kalman, out / "tracking_kalman.csv")
    plot_tracking(kalman, out / "tracking_kalman.png",
                  title="tracking, the same run with the Kalman estimate of the leader in P")
    summaries = [{"run": name, **s.to_dict()} for name, _, s in rows]
    (out / "summary.json").write_text(json.dumps(summaries, indent=2) + "\n")

    def fmt(v: float | None) -> str:
        return "-" if v is None else f"{v:.3f}"

    print(f"{'run':12s} {'task':15s} {'start [deg]':>11s} {'final [deg]':>11s} "
          f"{'t<1deg [s]':>10s} {'t<0.1deg':>9s} {'max after [deg]':>15s}")
    for name, _, s in rows:
        print(f"{name:12s} {s.task:15s} {s.initial_error_deg:11.2f} {s.final_error_deg:11.4f} "
              f"{fmt(s.time_to_1deg_s):>10s} {fmt(s.time_to_0_1deg_s):>9s} "
              f"{fmt(s.max_error_deg_after_settle):>15s}")
    print(f"wrote plots, CSVs and summary.json to {out}/")
    return 0
