"""The cost of measuring the marker per stereo pair (detection in both eyes + triangulation and
fit): ``python benchmarks/vision_marker.py [--pairs 200] [--dictionary DICT_APRILTAG_36h11]``.

The shipped cell's stereo rig scaled to 2 x 640x480 and 2 x 1280x720; a 0.15 m marker at
random poses 0.7-2 m in front of it, drawn with 0.5 px corner noise
(:class:`stereotrack.vision.MarkerPairRenderer`, 20 pictures made before the clock starts and
measured in turn). Per size and OpenCV thread setting it prints the wall time per pair
(median and p99 of ``--pairs``), the process CPU per pair (all threads, median), and the
split: both eyes' detection against the rest (epipolar check, triangulation, Gauss-Newton,
covariance; median wall). The load average (``os.getloadavg``) before and after: on a shared
machine read the figures with it.
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np

from stereotrack.calibration.marker import MarkerSpec
from stereotrack.calibration.transforms import T_from_xyz_rpy
from stereotrack.cell import default_cell_file
from stereotrack.video.frame import VideoFrame
from stereotrack.video.simulated_source import simulated_rig
from stereotrack.vision import MarkerMeasurer, MarkerPairRenderer

SIZES = ((640, 480), (1280, 720))
POSES = 20


def pictures(rig, marker: MarkerSpec) -> list[VideoFrame]:  # noqa: ANN001
    """POSES stereo frames, the marker whole in both eyes."""
    rng = np.random.default_rng(1)
    renderer = MarkerPairRenderer(rig, marker, seed=1)
    frames: list[VideoFrame] = []
    w, h = rig.size_px
    while len(frames) < POSES:
        d = rng.uniform(0.7, 2.0)
        T = T_from_xyz_rpy((rng.uniform(-0.25, 0.25) * d, rng.uniform(-0.2, 0.2) * d, d),
                           (180.0 + rng.uniform(-30, 30), rng.uniform(-30, 30),
                            rng.uniform(0, 360)))
        pair = renderer.render([T], corner_noise_px=0.5, intensity_noise=2.0)
        corners = [c[0] for c in pair.corners_px]
        if all(c is not None and np.all((c > 20) & (c < (w - 21, h - 21))) for c in corners):
            frames.append(VideoFrame(len(frames) + 1, 0.0, pair.eyes))
    return frames


def measure(rig, marker: MarkerSpec, pairs: int) -> dict:  # noqa: ANN001
    measurer = MarkerMeasurer(rig, marker, sigma_px=0.6)
    frames = pictures(rig, marker)
    detector = measurer._detector  # the measurer's own detector, for the split
    for f in frames:  # warm up
        measurer.measure(f)
    wall, cpu, detect, rest, accepted = [], [], [], [], 0
    for k in range(pairs):
        f = frames[k % len(frames)]
        t0, c0 = time.perf_counter(), time.process_time()
        m = measurer.measure(f)
        wall.append(time.perf_counter() - t0)
        cpu.append(time.process_time() - c0)
        accepted += m.ok
        t0 = time.perf_counter()
        dets = [detector.detect(e) for e in f.eyes]
        t1 = time.perf_counter()
        measurer.measure_corners(f.t_capture_s, [None if d is None else d.corners_px
                                                 for d in dets])
        detect.append(t1 - t0)
        rest.append(time.perf_counter() - t1)
    ms = 1e3
    return {"median": ms * np.median(wall), "p99": ms * np.percentile(wall, 99),
            "cpu": ms * np.median(cpu), "detect": ms * np.median(detect),
            "rest": ms * np.median(rest), "accepted": accepted}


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
