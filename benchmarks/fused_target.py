"""The follower's target from the leader's joints (Kalman), from its camera alone and fused:
``python benchmarks/fused_target.py [--duration-s 20] [--seed 0]``.

The tracking scenario with the report's settings (12 ms period, the leader's data 36 ms late
with 0.5 mm noise, the leader at up to 0.5 m/s; the camera every 36 ms, results 40-80 ms
late). Per target: the pointing error after the first second against the true point (max /
RMS, deg) and as the picture shows it (the marker's direction against the view axis). Then
the same with the leader's base believed 20 mm / 2 deg off (``--leader-base-error 20 2``), and
the marker covered for 1 s mid-run: the error during the gap and the time from the cover's
end to the estimate tracking the images again; and the leader's joints and commands cut for
5 s (the images alone carry the fused estimate).

The figures come from simulated time and do not depend on the machine; the wall time and the
load average (``os.getloadavg``, before and after) say what the run cost.
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np

from stereotrack.estimation import FusedStatus
from stereotrack.sim import SimConfig, simulate, summarize
from stereotrack.sim.image_target_run import STATUS_CODES

REPORT = dict(scenario="tracking", period_s=0.012, delay_s=0.036, noise_m=0.0005,
              estimator="kalman")


def row(name: str, **kw) -> None:
    t0 = time.perf_counter()
    r = simulate(SimConfig(**{**REPORT, **kw}))
    s = summarize(r)
    img = ("" if s.image_max_error_deg_after_settle is None else
           f"; picture max {s.image_max_error_deg_after_settle:.4f} rms "
           f"{s.image_rms_error_deg_after_settle:.4f}; images {s.vision_accepted}/"
           f"{s.vision_frames}")
    print(f"{name:34s} max {s.max_error_deg_after_settle:.4f} rms "
          f"{s.rms_error_deg_after_settle:.4f} deg{img} ({time.perf_counter() - t0:.0f} s wall)",
          flush=True)
    return r


def covered(name: str, start_s: float, **kw) -> None:
    end_s = start_s + 1.0
    r = simulate(SimConfig(**{**REPORT, **kw}, marker_covered_s=(start_s, end_s)))
    deg = np.degrees(r.angle_error_rad)
    gap = (r.t_s >= start_s) & (r.t_s < end_s)
    t = r.t_s[:-1]
    if kw["target"] == "vision":
        ok = r.image.estimate_status == STATUS_CODES[FusedStatus.TRACKING]
    else:  # fused: tracking throughout on the joints; re-acquired when the images are fresh
        ok = r.image.vision_age_s <= 0.15
    back = t[(t >= end_s) & ok]
    reacquire = back[0] - end_s if back.size else float("nan")
    after = (r.t_s >= end_s + reacquire + 0.5)
    s = summarize(r)
    print(f"{name:34s} gap max {deg[gap].max():.4f} rms {np.sqrt(np.mean(deg[gap] ** 2)):.4f} "
          f"deg; re-acquired {reacquire * 1e3:.0f} ms after the cover; then max "
          f"{deg[after].max():.4f} deg; coasting {s.coasting_s:.3f} s, holding "
          f"{s.holding_s:.3f} s", flush=True)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--duration-s", type=float, default=20.0)
    p.add_argument("--seed", type=int, default=0)
    a = p.parse_args()
    kw = dict(duration_s=a.duration_s, seed=a.seed)
    print(f"load before {os.getloadavg()}")
    for bias in ((0.0, 0.0), (20.0, 2.0)):
        label = "" if bias == (0.0, 0.0) else " base 20 mm / 2 deg off"
        for target in ("leader", "vision", "fused"):
            row(f"{target}{label}", target=target, leader_base_error=bias, **kw)
    mid = round(0.5 * a.duration_s)
    for target in ("vision", "fused"):
        covered(f"{target}, marker covered {mid}-{mid + 1} s", float(mid), target=target, **kw)
    c0 = round(0.25 * a.duration_s)
    r = simulate(SimConfig(**{**REPORT, **kw}, target="fused",
                           leader_data_cut_s=(float(c0), c0 + 5.0)))
    deg = np.degrees(r.angle_error_rad)
    cut = (r.t_s >= c0) & (r.t_s < c0 + 5.0)
    print(f"{f'fused, leader data cut {c0}-{c0 + 5} s':34s} cut max {deg[cut].max():.4f} rms "
          f"{np.sqrt(np.mean(deg[cut] ** 2)):.4f} deg; coasting "
          f"{summarize(r).coasting_s:.3f} s", flush=True)
    print(f"load after {os.getloadavg()}")


if __name__ == "__main__":
    main()
