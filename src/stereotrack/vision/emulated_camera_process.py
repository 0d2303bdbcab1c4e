"""The emulated follower camera in a worker process of its own: each capture rendered in both
eyes from the robots' poses at its instant, the marker measured in the pair and turned into the
world, off the RSI answer path (``cell check --target vision|fused``, ``cell run --simulated``).

Frames: world (the follower's base), the follower's camera (rig) frame T_world_camera and the
leader's tool0 T_world_tool0 at the capture (each robot's forward kinematics at its measured
joints), the marker on tool0 at T_tool0_marker (the cell file's ``[leader.marker]``):

    T_camera_marker = T_world_camera^-1 T_world_tool0 T_tool0_marker,

drawn by :class:`~stereotrack.vision.MarkerPairRenderer` (corner noise; the grey-level noise
from a bank drawn once, :class:`~stereotrack.vision.grey_noise_bank.GreyNoiseBank`), measured
by :class:`~stereotrack.vision.MarkerMeasurer` and turned into the world with the camera's pose
at the capture (:func:`~stereotrack.vision.world_measurement.in_world`).

The control side never waits (:meth:`EmulatedCameraProcess.submit`, :meth:`results`): a
capture is a few hundred bytes over a pipe; one is measured at a time, and one more waits on
this side, a newer one replacing it (``dropped`` counts the replaced: the newest picture is the
useful one, as :class:`~stereotrack.vision.MarkerWorker` has it). The process runs niced (+10)
with OpenCV on one thread, so that on a machine shared with the server and the emulated
controllers it takes the idle CPU, not the answer path's. Each result carries the process's
render and measure times (the measure time is the detection + triangulation + fit of one
stereo pair).

``wait`` (simulated time: ``cell check --in-process``) blocks until the pair in measurement is
done: the run goes on in lockstep with the process's results.
"""

from __future__ import annotations

import contextlib
import logging
import time
from typing import Any, NamedTuple

import numpy as np

from stereotrack.errors import StereotrackError

__all__ = ["CameraResult", "EmulatedCameraProcess"]

log = logging.getLogger(__name__)

_START_TIMEOUT_S = 60.0
"""A spawned process imports numpy, OpenCV and the package: seconds on a loaded machine."""
_NICE = 10


class CameraResult(NamedTuple):
    """One capture, measured."""

    seq: int
    world: Any
    """The :class:`~stereotrack.vision.world_measurement.WorldMarkerMeasurement`."""
    render_s: float
    """The process's time drawing the pair (wall)."""
    measure_s: float
    """Its time measuring the pair: detection in both eyes, triangulation, fit (wall)."""


Pose = tuple[np.ndarray, np.ndarray]


def _pose4(pose: Pose) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = np.asarray(pose[1], float), np.asarray(pose[0], float)
    return T


def _camera_main(conn: Any, rig: Any, marker: Any, p_marker_point_m: np.ndarray, seed: int,
                 corner_noise_px: float, intensity_noise: float, sigma_px: float) -> None:
    """The process: build the renderer and measurer, say "ready", then measure each capture
    sent until None (or the pipe closes)."""
    import os

    with contextlib.suppress(OSError):  # a platform without nice
        os.nice(_NICE)
    from stereotrack.calibration.render import import_cv2
    from stereotrack.video.frame import VideoFrame
    from stereotrack.vision import MarkerMeasurer, MarkerPairRenderer
    from stereotrack.vision.grey_noise_bank import GreyNoiseBank
    from stereotrack.vision.world_measurement import in_world

    import_cv2().setNumThreads(1)
    renderer = MarkerPairRenderer(rig, marker, seed=seed)
    noise = GreyNoiseBank(rig.size_px, intensity_noise, seed=seed + 1) \
        if intensity_noise > 0 else None
    measurer = MarkerMeasurer(rig, marker, p_marker_point_m, sigma_px=sigma_px)
    T_tool0_marker = marker.T_tool0_marker()
    conn.send("ready")
    while True:
        try:
            msg = conn.recv()
        except (EOFError, OSError):
            return
        if msg is None:
            return
        seq, t_capture_s, camera_pose, tool0_pose = msg
        t0 = time.perf_counter()
        T = np.linalg.inv(_pose4(camera_pose)) @ _pose4(tool0_pose) @ T_tool0_marker
        eyes = renderer.render([T], corner_noise_px=corner_noise_px).eyes
        if noise is not None:
            eyes = tuple(noise.add(e) for e in eyes)
        t1 = time.perf_counter()
        m = measurer.measure(VideoFrame(seq, t_capture_s, eyes))
        t2 = time.perf_counter()
        try:
            conn.send(CameraResult(seq, in_world(m, camera_pose), t1 - t0, t2 - t1))
        except (BrokenPipeError, OSError):
            return


class EmulatedCameraProcess:
    """The emulated camera's process (module docstring).

    Args:
        rig: the follower's camera (e.g. :func:`~stereotrack.video.simulated_source.
            simulated_rig` of the cell file).
        marker: the marker on the leader's tool0.
        p_marker_point_m: the tracked point in the marker frame.
        seed: the renderer's generator.
        corner_noise_px, intensity_noise: the renderer's defects.
        sigma_px: the measurer's corner noise (its covariance's scale).
    """

    def __init__(self, rig: Any, marker: Any, p_marker_point_m: np.ndarray, *, seed: int = 0,
                 corner_noise_px: float = 0.3, intensity_noise: float = 2.0,
                 sigma_px: float = 0.5) -> None:
        import multiprocessing as mp

        from stereotrack.rsi.cell_processes import start_process

        self._proc, self._conn = start_process(
            mp.get_context("spawn"), _camera_main, "stereotrack-camera", (), (
                rig, marker, np.asarray(p_marker_point_m, float), seed, corner_noise_px,
                intensity_noise, sigma_px))
        try:
            ready = self._conn.poll(_START_TIMEOUT_S) and self._conn.recv() == "ready"
        except (EOFError, OSError):
            ready = False
        if not ready:
            self.close()
            raise StereotrackError("the emulated camera's process did not start")
        self._seq = 0
        self._in_flight = False
        self.in_flight_t_s: float | None = None
        """The capture time of the capture being measured (None: none)."""
        self._waiting: tuple[Any, ...] | None = None
        self.submitted = 0
        self.dropped = 0
        self.measured = 0
        self.failed: str | None = None
        """Why the process stopped answering (None: it has not)."""

    def submit(self, t_capture_s: float, camera_pose_world: Pose, tool0_pose_world: Pose
               ) -> None:
        """A capture at t_capture_s with the follower's camera and the leader's tool0 at these
        poses ((x, R) in the world each); never blocks."""
        self._seq += 1
        self.submitted += 1
        msg = (self._seq, float(t_capture_s),
               tuple(np.asarray(a, float) for a in camera_pose_world),
               tuple(np.asarray(a, float) for a in tool0_pose_world))
        if self._in_flight:
            if self._waiting is not None:
                self.dropped += 1
            self._waiting = msg
            return
        self._send(msg)

    def _send(self, msg: tuple[Any, ...]) -> None:
        if self.failed is not None:
            return
        try:
            self._conn.send(msg)
            self._in_flight = True
            self.in_flight_t_s = msg[1]
        except (BrokenPipeError, OSError) as exc:
            self._fail(f"the emulated camera's process is gone ({exc})")

    def _fail(self, why: str) -> None:
        if self.failed is None:
            log.error("%s: no more images", why)
            self.failed = why
        self._in_flight = False
        self.in_flight_t_s = None

    def results(self) -> list[CameraResult]:
        """The captures measured since the last call (refusals included), oldest first; never
        blocks."""
        out: list[CameraResult] = []
        while self._in_flight:
            try:
                if not self._conn.poll(0.0):
                    break
                out.append(self._conn.recv())
            except (EOFError, OSError) as exc:
                self._fail(f"the emulated camera's process ended ({exc})")
                break
            self.measured += 1
            self._in_flight = False
            self.in_flight_t_s = None
            if self._waiting is not None:
                msg, self._waiting = self._waiting, None
                self._send(msg)
        return out

    def wait(self, timeout_s: float = 30.0) -> None:
        """Block until the capture in measurement is done (lockstep on simulated time)."""
        if self._in_flight and not self._conn.poll(timeout_s):
            self._fail(f"the emulated camera's process gave nothing in {timeout_s:g} s")

    def close(self) -> None:
        from stereotrack.stopping import end_worker

        with contextlib.suppress(BrokenPipeError, OSError):
            self._conn.send(None)
        end_worker(self._proc, 5.0)
        self._conn.close()

    def __enter__(self) -> EmulatedCameraProcess:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

