"""The leader estimator on positions alone in the simulator's closed loop:
``python benchmarks/leader_estimate.py [--seeds 0 1 2 3]``.

Three figures, each with the report's settings (12 ms period, 36 ms delay, 0.5 mm noise):

* tracking: ``simulate --scenario tracking --estimator kalman`` per seed, the maximum and RMS
  angle error after settling (deg), beside the exact target motion (``--estimator exact``);
* static target: the approach scenario (the leader at rest), the time to 0.1 deg and the RMS
  and maximum error over its last 5 s (the estimate's noise seen as pointing jitter);
* noise: the tracking scenario at 2 mm measurement noise, max / RMS after settling per seed.

The load average (``os.getloadavg``) before and after: the figures do not depend on it (the
simulator runs on simulated time), only the wall time does.
"""

from __future__ import annotations

import argparse
import os

import numpy as np

from stereotrack.sim import SimConfig, simulate, summarize

REPORT = dict(period_s=0.012, delay_s=0.036, noise_m=0.0005)


def tracking(seed: int, estimator: str, noise_m: float = 0.0005) -> tuple[float, float]:
    cfg = SimConfig(scenario="tracking", estimator=estimator, seed=seed,
                    **{**REPORT, "noise_m": noise_m})
    s = summarize(simulate(cfg))
    return s.max_error_deg_after_settle, s.rms_error_deg_after_settle


def static(seed: int) -> tuple[float | None, float, float]:
    r = simulate(SimConfig(scenario="approach", estimator="kalman", seed=seed, **REPORT))
    deg = np.degrees(r.angle_error_rad)
    tail = deg[r.t_s > r.t_s[-1] - 5.0]
    return (summarize(r).time_to_0_1deg_s, float(np.sqrt(np.mean(tail**2))),
            float(tail.max()))


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2, 3])
    args = p.parse_args()
    print(f"load before {os.getloadavg()}")
    for seed in args.seeds:
        k, e = tracking(seed, "kalman"), tracking(seed, "exact")
        print(f"tracking seed {seed}: kalman max {k[0]:.4f} rms {k[1]:.4f} deg; "
              f"exact max {e[0]:.4f} rms {e[1]:.4f} deg")
    for seed in args.seeds[:2]:
        t01, rms, mx = static(seed)
        print(f"static (approach) seed {seed}: to 0.1 deg {t01} s; last 5 s rms {rms:.5f} "
              f"max {mx:.5f} deg")
    for seed in args.seeds:
        n = tracking(seed, "kalman", noise_m=0.002)
        print(f"noise 2 mm, tracking seed {seed}: max {n[0]:.4f} rms {n[1]:.4f} deg")
    print(f"load after {os.getloadavg()}")


if __name__ == "__main__":
    main()
