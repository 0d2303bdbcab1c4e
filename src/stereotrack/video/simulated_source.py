"""The simulated stereo camera: each eye of the cell file's rig (:mod:`stereotrack.video.rig`)
rendered from the cell at the robots' current joints, by the viewer's renderer
(:class:`~stereotrack.view.camera_image.CameraImageRenderer`: the leader's meshes, the target
sphere, the gantry and the floor).

Each eye is the renderer moved to the eye: its pinhole ``fx`` (as a field of view) and roll at
the eye's centre, ``x_eye = x_camera + R_world_camera t_camera_eye`` with the camera's view
axis (parallel eyes, the baseline along image x). The renderer draws an ideal pinhole centred
in the picture with square pixels: an eye's ``fy``, principal point and distortion, where they
differ, are not drawn (logged once). No cross-hair: overlays are the station's.

Timing: every ``1 / fps`` the source calls ``joints()`` for ``(q_follower_rad, q_leader_rad)``
(``q_leader_rad`` None: no leader, no target), renders both eyes, and delivers the pair with
``t_capture_s`` the instant the joints were read (the simulated exposure). Slower rendering
gives fewer frames, never late ones (a :class:`~stereotrack.video.grab_loop.GrabLoop` drops the
oldest). ``joints`` None: the cell file's start positions, a still picture.

With ``stamp`` (the default) each frame carries the pixel stamp in its left eye's top-left band
(:mod:`stereotrack.video.pixel_stamp`: its number and capture time), as the synthetic pattern
does: the chain's latency, its lost frames and its recovery after a cut are read from what the
viewer shows. A real camera has no stamp; a simulated one is an instrument.

Cost: 12-14 ms of CPU per 640x480 eye with meshes (``../shared/reference/video.md``), so two
eyes in one thread reach ~35 fps only on an idle core. With ``processes`` (the default) each
eye renders in its own process (spawned: no fork of a threaded server), the meshes loaded and
the rasterizer compiled there once, the picture written into shared memory; the source sends
the joints to both and waits for both. The first frame waits for the workers to start (a few
seconds; ``wait_ready``). A worker that dies ends the source (``read`` returns None, logged).
"""

from __future__ import annotations

import contextlib
import logging
import math
import multiprocessing as mp
import time
from collections.abc import Callable
from multiprocessing.shared_memory import SharedMemory
from typing import Any

import numpy as np

from stereotrack.video.frame import VideoFrame
from stereotrack.video.grab_loop import END, GrabLoop, SourceStats
from stereotrack.video.rig import CameraRig, EyeModel
from stereotrack.video.source_errors import CameraSourceError

__all__ = ["DEFAULT_WIDTH_PX", "SimulatedSource", "simulated_rig"]

log = logging.getLogger(__name__)

DEFAULT_WIDTH_PX = 640
"""Without a size asked, the rig's eyes scaled to this width (the renderer's cost grows with
the pixels: the shipped camera's 1920x1440 would take ~100 ms per eye)."""
Joints = Callable[[], tuple[np.ndarray, np.ndarray | None]]


def simulated_rig(cell: Any, size_px: tuple[int, int] | None = None, eyes: int | None = None,
                  fps: float | None = None) -> CameraRig:
    """The rig the simulated camera renders: the cell file's, scaled to ``size_px`` (None:
    :data:`DEFAULT_WIDTH_PX` wide, the aspect kept); ``eyes=1`` of a stereo rig is one eye at
    its centre; ``eyes=2`` of a mono rig is refused."""
    rig = CameraRig.from_cell(cell)
    if eyes is not None and eyes not in (1, 2):
        raise CameraSourceError("simulated", f"expected 1 or 2 eyes, got {eyes}")
    if eyes == 2 and len(rig.eyes) == 1:
        raise CameraSourceError("simulated", "the cell file's camera is mono: give it a "
                                             "[follower.camera.stereo] baseline_m for two eyes")
    if eyes == 1 and len(rig.eyes) == 2:
        left = rig.eyes[0]
        T = left.T_camera_eye.copy()
        T[:3, 3] = 0.0
        rig = CameraRig((EyeModel(*(getattr(left, f) for f in (
            "width_px", "height_px", "fx_px", "fy_px", "cx_px", "cy_px", "distortion")), T),),
            rig.fps, 0.0)
    if size_px is None:
        w, h = rig.size_px
        size_px = (DEFAULT_WIDTH_PX, 2 * round(0.5 * DEFAULT_WIDTH_PX * h / w))
    w, h = (int(v) for v in size_px)
    if not (16 <= w <= 4096 and 16 <= h <= 4096):
        raise CameraSourceError("simulated", f"expected a size 16..4096 px, got {size_px}")
    rig = rig.scaled((w, h))
    if fps is not None:
        rig = CameraRig(rig.eyes, float(fps), rig.baseline_m)
    return rig


def _eye_renderer_class() -> type:
    """The viewer's renderer at an eye: the camera's pose moved by the eye's offset (the view
    imported only where an eye renders)."""
    from stereotrack.view.camera_image import CameraImageRenderer

    class EyeRenderer(CameraImageRenderer):
        t_camera_eye_m = np.zeros(3)

        def camera_pose(self, q_follower_rad: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
            x, R = super().camera_pose(q_follower_rad)
            return x + R @ self.t_camera_eye_m, R

    return EyeRenderer


class _EyeScene:
    """One eye's renderer and what it needs: the target on the leader's tool."""

    def __init__(self, cell: Any, eye: EyeModel, meshes: bool) -> None:
        from stereotrack.sim.cell import Cell
        from stereotrack.view.pinhole import PinholeCamera

        leader_meshes = None
        if meshes:
            try:
                from stereotrack.view.robot_meshes import robot_meshes

                leader_meshes = robot_meshes(cell.leader.model)
            except Exception as exc:  # noqa: BLE001 (no meshes: boxes along the links)
                log.info("simulated camera without meshes: %s", exc)
        w = eye.width_px
        if (abs(eye.cx_px - 0.5 * (w - 1)) > 1.0 or abs(eye.cy_px - 0.5 * (eye.height_px - 1))
                > 1.0 or abs(eye.fy_px - eye.fx_px) > 1e-3 * eye.fx_px or any(eye.distortion)):
            log.info("simulated eye: drawn as an ideal pinhole (fx %.1f px, centred); fy, "
                     "the principal point and distortion are not drawn", eye.fx_px)
        pinhole = PinholeCamera(w, eye.height_px, math.degrees(2 * math.atan(0.5 * w / eye.fx_px)),
                                eye.roll_deg)
        self.leader = cell.leader_robot()
        self.point = np.asarray(cell.target_point_m, dtype=float)
        self.renderer = _eye_renderer_class()(Cell(cell.follower_robot(), self.leader),
                                              pinhole, leader_meshes, crosshair=False)
        self.renderer.t_camera_eye_m = eye.T_camera_eye[:3, 3].copy()

    def render(self, q_follower_rad: np.ndarray, q_leader_rad: np.ndarray | None) -> np.ndarray:
        p = None
        if q_leader_rad is not None:
            x, R = self.leader.camera_pose(q_leader_rad)
            p = x + R @ self.point
        return self.renderer.render(q_follower_rad, q_leader_rad, p)


def _eye_worker(conn: Any, shm_name: str, cell: Any, eye: EyeModel, meshes: bool,
                q0: tuple[np.ndarray, np.ndarray]) -> None:
    """One eye's process: render on request into the shared picture."""
    shm = SharedMemory(name=shm_name)
    out = np.ndarray((eye.height_px, eye.width_px, 3), np.uint8, shm.buf)
    try:
        scene = _EyeScene(cell, eye, meshes)
        scene.render(*q0)  # load and compile before the first frame
        conn.send(("ready", 0.0))
        while True:
            msg = conn.recv()
            if msg is None:
                break
            c0 = time.thread_time()
            out[...] = scene.render(*msg)
            conn.send(("done", time.thread_time() - c0))
    except (EOFError, KeyboardInterrupt, BrokenPipeError):
        pass
    except Exception as exc:  # noqa: BLE001 (reported to the source, which ends)
        conn.send(("error", f"{type(exc).__name__}: {exc}"))
    finally:
        del out
        shm.close()


class SimulatedSource:
    """Module docstring. Args: cell: the cell file (:class:`~stereotrack.cell.cell_file.
    CellFile`); joints: ``() -> (q_follower_rad, q_leader_rad)``; size_px, eyes, fps: as
    :func:`simulated_rig`; meshes: draw the leader's meshes (else boxes); processes: one
    process per eye (else both eyes in the source's thread); stamp: the pixel stamp in the
    left eye (module docstring)."""

    def __init__(self, cell: Any, joints: Joints | None = None, *,
                 size_px: tuple[int, int] | None = None, eyes: int | None = None,
                 fps: float | None = None, meshes: bool = True, processes: bool = True,
                 worker_timeout_s: float = 120.0, stamp: bool = True,
                 clock: Callable[[], float] = time.perf_counter) -> None:
        self.rig = simulated_rig(cell, size_px, eyes, fps)
        self.stamp = bool(stamp)
        self.fps, self.eyes, self.size_px = self.rig.fps, len(self.rig.eyes), self.rig.size_px
        self._cell, self._meshes, self._timeout_s = cell, meshes, worker_timeout_s
        q0 = (np.radians(cell.follower.start_deg), np.radians(cell.leader.start_deg))
        self._q0 = q0
        self._joints: Joints = joints if joints is not None else (lambda: q0)
        self._clock = clock
        self._scenes: list[_EyeScene] = []
        self._workers: list[tuple[Any, Any, SharedMemory]] = []
        self._views: list[np.ndarray] = []
        self._ready = False
        self._closing = False
        self.cpu_s_per_frame = 0.0
        """The last frame's render CPU, all eyes (seconds)."""
        if processes:
            self._start_workers()
        self._loop = GrabLoop("simulated camera", self._grab, period_s=1.0 / self.fps,
                              release=self._stop_workers, clock=clock)

    def _start_workers(self) -> None:
        ctx = mp.get_context("spawn")
        w, h = self.size_px
        try:
            for eye in self.rig.eyes:
                shm = SharedMemory(create=True, size=w * h * 3)
                parent, child = ctx.Pipe()
                proc = ctx.Process(target=_eye_worker, args=(
                    child, shm.name, self._cell, eye, self._meshes, self._q0),
                    name="simulated eye", daemon=True)
                proc.start()
                child.close()
                self._workers.append((proc, parent, shm))
                self._views.append(np.ndarray((h, w, 3), np.uint8, shm.buf))
        except BaseException:
            self._stop_workers()
            raise

    def _stop_workers(self) -> None:
        for _, conn, _ in self._workers:
            with contextlib.suppress(OSError, ValueError):
                conn.send(None)
        self._views.clear()  # the arrays over the shared memory go before it closes
        for proc, conn, shm in self._workers:
            proc.join(5.0)
            if proc.is_alive():
                proc.terminate()
                proc.join(2.0)
            conn.close()
            shm.close()
            shm.unlink()
        self._workers.clear()

    def _answer(self, conn: Any, proc: Any, timeout_s: float) -> tuple[str, Any]:
        deadline = time.monotonic() + timeout_s
        while not conn.poll(0.1):
            if self._closing:
                return "error", "closed"
            if not proc.is_alive():
                return "error", f"the eye's process ended (exit code {proc.exitcode})"
            if time.monotonic() > deadline:
                return "error", f"the eye's process gave no picture within {timeout_s:g} s"
        try:
            return conn.recv()
        except (EOFError, OSError) as exc:
            return "error", f"the eye's process is gone: {exc}"

    def wait_ready(self, timeout_s: float) -> bool:
        """Whether the renderers are up (loaded, compiled) within ``timeout_s``."""
        deadline = time.monotonic() + timeout_s
        while not self._ready and not self._loop.stats.ended:
            if time.monotonic() > deadline:
                return False
            time.sleep(0.02)
        return self._ready

    def _grab(self) -> object:
        if not self._ready:
            if self._workers:
                for proc, conn, _ in self._workers:
                    kind, what = self._answer(conn, proc, self._timeout_s)
                    if kind != "ready":
                        if not self._closing:
                            log.error("simulated camera: %s", what)
                        return END
            else:
                self._scenes = [_EyeScene(self._cell, e, self._meshes) for e in self.rig.eyes]
                for s in self._scenes:
                    s.render(*self._q0)
            self._ready = True
        q_f, q_l = self._joints()
        t = self._clock()
        q_f = np.asarray(q_f, dtype=float)
        q_l = None if q_l is None else np.asarray(q_l, dtype=float)
        if not self._workers:
            c0 = time.thread_time()
            images = tuple(s.render(q_f, q_l) for s in self._scenes)
            self.cpu_s_per_frame = time.thread_time() - c0
            return images, t
        for _, conn, _ in self._workers:
            conn.send((q_f, q_l))
        cpu = 0.0
        for proc, conn, _ in self._workers:
            kind, what = self._answer(conn, proc, self._timeout_s)
            if kind != "done":
                log.error("simulated camera: %s", what)
                return END
            cpu += what
        self.cpu_s_per_frame = cpu
        return tuple(view.copy() for view in self._views), t

    @property
    def stats(self) -> SourceStats:
        return self._loop.stats

    def read(self, timeout_s: float) -> VideoFrame | None:
        frame = self._loop.read(timeout_s)
        if frame is not None and self.stamp and frame.size_px[0] >= 128:  # the stamp's least
            from stereotrack.video.pixel_stamp import stamp

            stamp(frame.eyes[0], frame.seq, frame.t_capture_s)  # the frame's own copy
        return frame

    def close(self) -> None:
        self._closing = True  # a wait for the eyes' processes gives up at once
        # the loop's end stops the eyes' processes: each is joined up to 5 s, then terminated
        # and joined up to 2 s (still importing on a loaded machine), so wait for all of that
        self._loop.close(timeout_s=2 * 7.0 * max(1, len(self._workers)) + 5.0)

    def __enter__(self) -> SimulatedSource:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
