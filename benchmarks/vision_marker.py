"""The cost of measuring the marker per stereo pair (detection in both eyes + triangulation and
fit): ``python benchmarks/vision_marker.py [--pairs 200] [--dictionary DICT_APRILTAG_36h11]``.

The shipped cell's stereo rig scaled to 2 x 640x480 and 2 x 1280x720; a 0.15 m marker at
random poses 0.7-2 m in front of it, drawn with 0.5 px corner noise
(:class:`stereotrack.vision.MarkerPairRenderer`, 20 pictures made before the clock starts and
measured in turn: :mod:`stereotrack.vision.pair_cost`, which ``stereotrack bench`` times at
the simulated camera's size). Per size and OpenCV thread setting it prints the wall time per pair
(median and p99 of ``--pairs``), the process CPU per pair (all threads, median), and the
split: both eyes' detection against the rest (epipolar check, triangulation, Gauss-Newton,
covariance; median wall). The load average (``os.getloadavg``) before and after: on a shared
machine read the figures with it.
"""

from __future__ import annotations

import argparse
import os

import numpy as np

from stereotrack.calibration.marker import MarkerSpec
from stereotrack.cell import default_cell_file
from stereotrack.video.simulated_source import simulated_rig
from stereotrack.vision.pair_cost import time_pairs

SIZES = ((640, 480), (1280, 720))


def measure(rig, marker: MarkerSpec, pairs: int) -> dict:  # noqa: ANN001
    t = time_pairs(rig, marker, pairs, split=True)
    ms = 1e3
    return {"median": ms * np.median(t.wall_s), "p99": ms * np.percentile(t.wall_s, 99),
            "cpu": ms * np.median(t.cpu_s), "detect": ms * np.median(t.detect_s),
            "rest": ms * np.median(t.fit_s), "accepted": t.accepted}


def main() -> None:
    import cv2

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--pairs", type=int, default=200, help="pairs timed per case (200)")
    ap.add_argument("--dictionary", default="DICT_APRILTAG_36h11")
    args = ap.parse_args()
    marker = MarkerSpec(args.dictionary, 3, 0.15)
    cell = default_cell_file()
    threads0 = cv2.getNumThreads()
    print(f"load average before: {' '.join(f'{v:.2f}' for v in os.getloadavg())}, "
          f"{os.cpu_count()} CPUs, OpenCV {cv2.__version__}, {args.dictionary}")
    print(f"{'per eye':>10} {'cv2 threads':>11} {'median ms':>10} {'p99 ms':>8} "
          f"{'CPU ms':>7} {'detect ms':>10} {'fit ms':>7} {'accepted':>9}")
    for size in SIZES:
        rig = simulated_rig(cell, size_px=size)
        for threads in (threads0, 1):
            cv2.setNumThreads(threads)
            r = measure(rig, marker, args.pairs)
            print(f"{size[0]:>5}x{size[1]:<4} {threads:>11d} {r['median']:10.2f} "
                  f"{r['p99']:8.2f} {r['cpu']:7.2f} {r['detect']:10.2f} {r['rest']:7.2f} "
                  f"{r['accepted']:>5d}/{args.pairs}", flush=True)
        cv2.setNumThreads(threads0)
    print(f"load average after: {' '.join(f'{v:.2f}' for v in os.getloadavg())}")


if __name__ == "__main__":
    main()
