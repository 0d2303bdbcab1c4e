"""The mesh surface's query time against the 4 ms RSI cycle.

For each shipped part, N random tool positions at the stand-off (0.15 to 0.35 m off the patch's
points, along their normals): the closest triangle alone (coal's BVH), the whole query
(compiled: closest point, blended normal, derivative, signed distance) and its numpy reference.
Prints one line per part and kind: median and 99th percentile in microseconds, and the share
of a 4 ms cycle the median takes. Run: ``PYTHONPATH=src python benchmarks/mesh_surface.py``.
"""

from __future__ import annotations

import time

import numpy as np

from stereotrack.mesh_samples import SAMPLES, load_sample
from stereotrack.rsi.pc.factory import T_from_xyz_rpy

N = 2000
CYCLE_US = 4000.0


def timed(fn, points: np.ndarray, surface) -> np.ndarray:  # noqa: ANN001
    out = np.empty(len(points))
    for i, x in enumerate(points):
        surface._last_x = None  # no cache hit: every query from scratch
        t0 = time.perf_counter()
        fn(x)
        out[i] = (time.perf_counter() - t0) * 1e6
    return out


def main() -> None:
    rng = np.random.default_rng(0)
    for name, sample in SAMPLES.items():
        surface = load_sample(name, T_from_xyz_rpy(sample.pose_xyz_m, sample.pose_rpy_deg))
        idx = rng.integers(0, len(surface.vertices_m), N)
        points = (surface.vertices_m[idx]
                  + rng.uniform(0.15, 0.35, (N, 1)) * surface.vertex_normals[idx])
        surface.normal(points[0])  # compile or load the cached kernel
        for kind, fn in (("closest triangle (coal BVH)", surface.closest_triangle),
                         ("normal, compiled", surface.normal),
                         ("normal, numpy reference", surface.normal_reference)):
            us = timed(fn, points, surface)
            med = float(np.median(us))
            print(f"{name:6s} {surface.faces.shape[0]:5d} triangles  {kind:28s} median "
                  f"{med:7.1f} us  p99 {np.percentile(us, 99):7.1f} us  "
                  f"{100 * med / CYCLE_US:4.1f} % of 4 ms")


if __name__ == "__main__":
    main()
