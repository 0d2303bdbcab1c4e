"""The cost of measuring the marker in one stereo pair: detection in both eyes, then the
epipolar check, triangulation, Gauss-Newton fit and covariance
(:meth:`~stereotrack.vision.MarkerMeasurer.measure`), timed per pair (``stereotrack bench``,
``benchmarks/vision_marker.py``).

The pictures: the marker at ``POSES`` random poses in front of the rig (rig frame: e3 the view
axis),

    T_camera_marker = (R, t),  t = (u d, v d, d),  d ~ U(0.7, 2) m,  u ~ U(-0.25, 0.25),
    v ~ U(-0.2, 0.2),  R = R_xyz(180 + U(-30, 30), U(-30, 30), U(0, 360)) deg

(its face toward the rig, tilted up to 30 deg), drawn with 0.5 px corner noise and grey noise
2 (:class:`~stereotrack.vision.MarkerPairRenderer`), kept only where the marker is whole in
both eyes, 20 px inside their edges; made before the clock starts and measured in turn after
one warm-up pass. Each pair is timed on its own (``perf_counter``: wall; ``process_time``:
the process's CPU, all threads).
"""

from __future__ import annotations

import time
from typing import Any, NamedTuple

import numpy as np

from stereotrack.calibration.marker import MarkerSpec
from stereotrack.calibration.transforms import T_from_xyz_rpy
from stereotrack.video.frame import VideoFrame
from stereotrack.video.rig import CameraRig
from stereotrack.vision.latency_figures import percentiles_ms
from stereotrack.vision.marker_measurement import MarkerMeasurer
from stereotrack.vision.marker_render import MarkerPairRenderer

__all__ = ["POSES", "PairTimes", "pair_cost", "stereo_pairs", "time_pairs"]

POSES = 20
_EDGE_PX = 20


class PairTimes(NamedTuple):
    wall_s: list[float]
    """Per pair: the whole measurement (wall)."""
    cpu_s: list[float]
    """Per pair: the process's CPU time for it."""
    detect_s: list[float]
    """Per pair: both eyes' detection alone (wall; with ``split``)."""
    fit_s: list[float]
    """Per pair: the rest from the corners (wall; with ``split``)."""
    accepted: int


def stereo_pairs(rig: CameraRig, marker: MarkerSpec, count: int = POSES,
                 seed: int = 1) -> list[VideoFrame]:
    """``count`` stereo frames of the marker whole in both eyes (module docstring)."""
    rng = np.random.default_rng(seed)
    renderer = MarkerPairRenderer(rig, marker, seed=seed)
    frames: list[VideoFrame] = []
    w, h = rig.size_px
    while len(frames) < count:
        d = rng.uniform(0.7, 2.0)
        T = T_from_xyz_rpy((rng.uniform(-0.25, 0.25) * d, rng.uniform(-0.2, 0.2) * d, d),
                           (180.0 + rng.uniform(-30, 30), rng.uniform(-30, 30),
                            rng.uniform(0, 360)))
        pair = renderer.render([T], corner_noise_px=0.5, intensity_noise=2.0)
        corners = [c[0] for c in pair.corners_px]
        if all(c is not None and np.all((c > _EDGE_PX) & (c < (w - _EDGE_PX - 1,
                                                                h - _EDGE_PX - 1)))
               for c in corners):
            frames.append(VideoFrame(len(frames) + 1, 0.0, pair.eyes))
    return frames


def time_pairs(rig: CameraRig, marker: MarkerSpec, pairs: int, *, split: bool = False,
               sigma_px: float = 0.6) -> PairTimes:
    """Time ``pairs`` measurements over the pictures of :func:`stereo_pairs` (module
    docstring); ``split`` also times the detection and the fit apart."""
    measurer = MarkerMeasurer(rig, marker, sigma_px=sigma_px)
    frames = stereo_pairs(rig, marker)
    detector = measurer._detector  # the measurer's own detector, for the split
    for f in frames:  # warm up
        measurer.measure(f)
    out = PairTimes([], [], [], [], 0)
    accepted = 0
    for k in range(pairs):
        f = frames[k % len(frames)]
        t0, c0 = time.perf_counter(), time.process_time()
        m = measurer.measure(f)
        out.wall_s.append(time.perf_counter() - t0)
        out.cpu_s.append(time.process_time() - c0)
        accepted += m.ok
        if split:
            t0 = time.perf_counter()
            dets = [detector.detect(e) for e in f.eyes]
            t1 = time.perf_counter()
            measurer.measure_corners(f.t_capture_s, [None if d is None else d.corners_px
                                                     for d in dets])
            out.detect_s.append(t1 - t0)
            out.fit_s.append(time.perf_counter() - t1)
    return out._replace(accepted=accepted)


def pair_cost(cell: Any, pairs: int) -> dict[str, Any]:
    """The cost per stereo pair at the simulated camera's resolution (the cell file's rig
    scaled as :func:`~stereotrack.video.simulated_source.simulated_rig` has it) with the cell
    file's marker: ``{"median", "p99", "count"}`` in ms (wall), the median CPU ms, the image
    size, the eyes and the pairs accepted."""
    from stereotrack.video.simulated_source import simulated_rig

    rig = simulated_rig(cell)
    t = time_pairs(rig, cell.marker, pairs)
    wall = percentiles_ms(t.wall_s)
    cpu = percentiles_ms(t.cpu_s)
    return {**(wall or {"median": None, "p99": None, "count": 0}),
            "cpu_median": None if cpu is None else cpu["median"],
            "size_px": list(rig.size_px), "eyes": len(rig.eyes), "accepted": t.accepted}
