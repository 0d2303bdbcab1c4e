"""The follower's loop when its target comes from its own camera: ``simulate --target vision``
(the images alone) or ``--target fused`` (the images, the leader's joints on the believed base
and its commanded motion, in one filter: :class:`~stereotrack.estimation.FusedTargetEstimator`).

What the camera sees depends on where the follower points it, so this loop runs cycle by
cycle (:func:`~stereotrack.sim.follower.run_follower_online`, the reference controller). Cycle
k, at t_k:

1. every ``camera_period_s`` a capture at t_k from the follower's joints q_k and the leader's
   (:class:`~stereotrack.sim.marker_camera.MarkerCamera`); its result is due ``latency`` later;
2. the results due by t_k go to the filter, in the order they arrive (not the order of
   capture), stamped with their capture;
3. ``fused``, unless the leader's link is cut (``leader_data_cut_s``): the leader's joints
   measurement of this cycle (the simulator's measurement model:
   p(t_k - delay) + noise, stamped t_k - delay) on the believed base
   (:class:`~stereotrack.sim.base_error.BaseError`), and the commanded velocity r_dot(t_k)
   (the leader's reference motion, turned likewise);
4. the filter's prediction to t_k is the controller's target (p, p_dot); before the first
   estimate the follower stays at rest.

The image processing runs here at its capture on simulated time; the control cycle only takes
the results due (a real cell runs the measurement in its own thread or process).

Latency (``ImageRun.latency_s``): per accepted image, t_k - t_capture, t_k the first cycle
whose target (the filter's prediction) includes it. On simulated time this is the drawn
capture-to-result latency rounded up to the control cycle, not this machine's processing time
(which the simulator does not wait for; ``stereotrack bench`` times it, and ``cell check
--target vision`` measures the latency over loopback).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import NamedTuple

import numpy as np

from stereotrack.controller import PointingController
from stereotrack.estimation import (
    FusedStatus,
    FusedTargetEstimator,
    FusionSettings,
    UpdateResult,
)
from stereotrack.robot import Robot
from stereotrack.sim.base_error import BaseError
from stereotrack.sim.follower import FollowerRun, run_follower_online
from stereotrack.sim.marker_camera import MarkerCamera, MarkerCapture
from stereotrack.sim.measurement import Measurements

__all__ = ["IMAGE_TARGETS", "STATUS_CODES", "ImageRun", "VISION_SNAP_PSD_M2_S7",
           "run_image_target"]

IMAGE_TARGETS = ("vision", "fused")
_TAKEN = (UpdateResult.ACCEPTED, UpdateResult.REACQUIRED)
STATUS_CODES = {s: i for i, s in enumerate(FusedStatus)}
"""Integer code of each FusedStatus in ImageRun.estimate_status."""

VISION_SNAP_PSD_M2_S7 = 300.0
"""The filter's snap PSD on the images alone (every 36 ms, 40-80 ms late, 1-5 mm noise): tuned
in this loop on the tracking scenario (seeds 0 and 1, 8 s): maximum / RMS error after the
first second 0.31 / 0.11 deg, against 0.45 / 0.15 with 30, 0.36 / 0.12 with 100, 0.28 / 0.12
with 1000 and 0.35 / 0.14 with 3000 (mean of the two seeds)."""


class ImageRun(NamedTuple):
    follower: FollowerRun
    p_target_world_m: np.ndarray
    """(K, 3) the target given to the controller (NaN before the first estimate)."""
    estimate_status: np.ndarray
    """(K,) STATUS_CODES (-1 before the first estimate)."""
    vision_age_s: np.ndarray
    """(K,) t_k minus the last accepted image's capture (inf before one)."""
    image_error_rad: np.ndarray
    """(K+1,) the angle error the picture shows, at the capture cycles (NaN elsewhere and
    where the frame was refused)."""
    frames: int
    accepted: int
    rejections: dict[str, int]
    """The frames the measurement refused, by its reason, and those the filter did not take
    (``gate``, ``too_old``)."""
    base_error_m: np.ndarray
    """The filter's estimate of the believed base's translation error at the end."""
    base_error_rad: np.ndarray
    latency_s: np.ndarray = np.zeros(0)
    """Per accepted image, capture to the first target that includes it (module docstring)."""


def run_image_target(
    target: str,
    controller: PointingController,
    leader: Robot,
    q0_rad: np.ndarray,
    t_s: np.ndarray,
    q_leader_rad: np.ndarray,
    joints: Measurements,
    r_dot_world_m_s: np.ndarray | None,
    camera: MarkerCamera,
    base: BaseError,
    camera_period_s: float,
    joints_noise_m: float,
    covered: Callable[[float], bool],
    progress: Callable[[int, int], None] | None = None,
    leader_silent: Callable[[float], bool] = lambda t: False,
) -> ImageRun:
    """The run of the module docstring over the K = len(t_s) - 1 cycles; while
    ``leader_silent(t_k)`` no joints and no command reach the filter (the leader's link
    cut)."""
    K = t_s.size - 1
    fused = target == "fused"
    stale_s = camera_period_s + camera.latency_s[1] + 0.03  # an image late, not missing
    settings = (FusionSettings(joints_noise_m=joints_noise_m, stale_s=stale_s,
                               pivot_world_m=tuple(base.pivot_world_m)) if fused
                else FusionSettings(snap_psd_m2_s7=VISION_SNAP_PSD_M2_S7, stale_s=stale_s))
    est = FusedTargetEstimator(settings)
    every = max(int(round(camera_period_s / float(t_s[1] - t_s[0]))), 1)
    follower = controller.robot
    pending: list[MarkerCapture] = []
    p_target = np.full((K, 3), np.nan)
    status = np.full(K, -1, dtype=np.int8)
    vision_age = np.full(K, np.inf)
    image_error = np.full(K + 1, np.nan)
    rejections: dict[str, int] = {}
    counts = {"frames": 0, "accepted": 0}
    latency: list[float] = []
    joints_b = base.believed_points(joints.p_world_m) if fused else None
    command_b = (None if not fused or r_dot_world_m_s is None
                 else base.believed_vectors(r_dot_world_m_s))

    def capture(k: int, q: np.ndarray) -> None:
        t = float(t_s[k])
        cap = camera.capture(t, follower.camera_pose(q), leader.camera_pose(q_leader_rad[k]),
                             covered=covered(t))
        counts["frames"] += 1
        image_error[k] = cap.world.image_error_rad
        if cap.world.measurement.ok:
            pending.append(cap)
        else:
            reason = str(cap.world.measurement.rejected)
            rejections[reason] = rejections.get(reason, 0) + 1

    def target_at(k: int, q: np.ndarray) -> tuple[np.ndarray | None, np.ndarray | None]:
        t = float(t_s[k])
        if k % every == 0:
            capture(k, q)
        due = sorted((c for c in pending if c.t_arrival_s <= t), key=lambda c: c.t_arrival_s)
        for c in due:
            pending.remove(c)
            w = c.world
            got = est.update_vision(w.t_capture_s, w.p_world_m, w.cov_world_m2)
            if got in _TAKEN:
                counts["accepted"] += 1
                latency.append(t - w.t_capture_s)
            else:
                reason = str(got).removeprefix("rejected_")
                rejections[reason] = rejections.get(reason, 0) + 1
        silent = leader_silent(t)
        if joints_b is not None and not silent:
            est.update_joints(float(joints.t_measured_s[k]), joints_b[k])
        if command_b is not None and not silent:
            est.update_command(t, command_b[k])
        e = est.predict(t)
        if e is None:
            return None, None
        p_target[k] = e.p_world_m
        status[k] = STATUS_CODES[e.status]
        vision_age[k] = e.vision_age_s
        return e.p_world_m, e.v_world_m_s

    run = run_follower_online(controller, q0_rad, K, target_at, progress)
    if K % every == 0:
        capture(K, run.q_rad[K])
    last = est.predict(float(t_s[-1]))
    zero = np.zeros(3)
    return ImageRun(run, p_target, status, vision_age, image_error, counts["frames"],
                    counts["accepted"], rejections,
                    zero if last is None else last.base_error_m,
                    zero if last is None else last.base_error_rad, np.array(latency))


def image_errors_deg_after(t_s: np.ndarray, image_error_rad: np.ndarray,
                           settle_s: float) -> tuple[float | None, float | None]:
    """(max, rms) of the picture's angle error over the captures after settle_s (deg)."""
    deg = np.degrees(image_error_rad[t_s >= settle_s])
    deg = deg[np.isfinite(deg)]
    if not deg.size:
        return None, None
    return float(deg.max()), float(math.sqrt(float(np.mean(deg * deg))))


def simulate_image_target(config, controller: PointingController, leader: Robot,  # noqa: ANN001
                          q0_rad: np.ndarray, t_s: np.ndarray, q_leader_rad: np.ndarray,
                          joints: Measurements, r_dot_world_m_s: np.ndarray | None,
                          progress: Callable[[int, int], None] | None = None) -> ImageRun:
    """:func:`run_image_target` for a :class:`~stereotrack.sim.SimConfig`: the shipped cell
    file's camera (scaled to 640 px wide) and marker, the tracked point its target point."""
    from stereotrack.cell import default_cell_file
    from stereotrack.video.simulated_source import simulated_rig
    from stereotrack.vision import tracked_point_in_marker_m

    cell_file = default_cell_file()
    camera = MarkerCamera(simulated_rig(cell_file), cell_file.marker,
                          tracked_point_in_marker_m(cell_file.marker, cell_file.target_point_m),
                          latency_s=config.vision_latency_s, seed=config.seed)
    mm, deg = config.leader_base_error
    base = BaseError(mm * 1e-3, deg, leader.T_world_base[:3, 3])
    lo, hi = config.marker_covered_s if config.marker_covered_s is not None else (0.0, 0.0)
    c0, c1 = config.leader_data_cut_s if config.leader_data_cut_s is not None else (0.0, 0.0)
    return run_image_target(config.target, controller, leader, q0_rad, t_s, q_leader_rad,
                            joints, r_dot_world_m_s, camera, base, config.camera_period_s,
                            max(config.noise_m, 1e-4), lambda t: lo <= t < hi, progress,
                            leader_silent=lambda t: c0 <= t < c1)
