"""The cell's side of the link: subscribes to the operator's set-points (into the
:class:`~stereotrack.remote.remote_input.RemoteOperatorInput` the leader drive reads), and
publishes, each in a thread of its own (never in the control loop):

* the status and the state (both robots' joints, the target) at ``status_hz`` (10 Hz);
* with ``video`` (a :class:`~stereotrack.video.rtc_sender.VideoSender`), the live video: its
  signalling on the link (:class:`~stereotrack.remote.cell_video.CellVideo`), its figures in
  the status, a key frame as soon as the station's set-points come back after a silence of
  over a second (the link's return: sooner than the viewers' next receiver report); the JPEG
  image is then not sent;
* without (no ``--video``, or the ``video`` extra missing), the follower camera's image (JPEG,
  a fallback of a few frames a second), its rate, size and quality adaptive to the link
  (:mod:`stereotrack.remote.image_rate`), rendered from the follower's measured joints and the
  leader's (:class:`stereotrack.view.camera_image.CameraImageRenderer`).

The control loop only hands over its state through :meth:`CellLink.snapshot` (a callable
returning :class:`CellSnapshot`), read by these threads.
"""

from __future__ import annotations

import io
import logging
import math
import threading
import time
from typing import Any, NamedTuple

import numpy as np

from stereotrack.remote.codec import (
    CellState,
    CellStatus,
    ImageFrame,
    ImageSettings,
    LinkQuality,
    VideoStatus,
    encode,
)
from stereotrack.remote.image_rate import AdaptiveImageRate
from stereotrack.remote.keys import link_keys
from stereotrack.remote.session import best_effort_publisher

__all__ = ["CellLink", "CellSnapshot", "snapshot_of"]

log = logging.getLogger(__name__)


class CellSnapshot(NamedTuple):
    t_s: float
    q_follower_rad: tuple[float, ...] | None
    q_leader_rad: tuple[float, ...] | None
    pointing_error_deg: float | None
    clamps: int
    faults: tuple[str, ...]


def snapshot_of(sessions: Any, clock: Any = time.perf_counter) -> CellSnapshot:
    """The newest figures of both sessions (:class:`stereotrack.cell.assemble.CellSessions`)."""
    f, ld = sessions.follower, sessions.leader
    lf, ll = f.last, ld.last
    err = None
    if lf is not None and math.isfinite(lf.angle_error_rad):
        err = math.degrees(lf.angle_error_rad)
    clamps = sum(f.stats.clamps.values()) + sum(ld.stats.clamps.values())
    faults = tuple(x for x in (f.fault, ld.fault, sessions.drive.lost) if x)
    return CellSnapshot(clock(), lf.q_measured_rad if lf else None,
                        ll.q_measured_rad if ll else None, err, int(clamps), faults)


class CellLink:
    """Args:
        session: the Zenoh session (listening on the cell's endpoint).
        cell: the cell file (its name, robots and target point).
        remote: the remote operator input (fed by the set-point subscriber).
        recorder: the leader's :class:`~stereotrack.remote.applied.AppliedRecorder`.
        snapshot: the control loop's newest state.
        image: publish the camera image (JPEG; not with ``video``).
        video: the live video's sender (started and closed with the link), or None.
    """

    def __init__(self, session: Any, cell: Any, remote: Any, recorder: Any, snapshot: Any, *,
                 status_hz: float = 10.0, image: bool = True, video: Any = None,
                 clock: Any = time.perf_counter) -> None:
        self.session = session
        self.cell = cell
        self.keys = link_keys(cell.name)
        self.remote = remote
        self.recorder = recorder
        self.snapshot = snapshot
        self.status_period_s = 1.0 / status_hz
        self.clock = clock
        self.rate = AdaptiveImageRate()
        self.images_sent = 0
        self._stop = threading.Event()
        self._threads: list[threading.Thread] = []
        self._seq = {"status": 0, "state": 0, "image": 0}
        self._pub = {k: best_effort_publisher(session, getattr(self.keys, k), express=k != "image")
                     for k in ("status", "state", "image")}
        self._sub = session.declare_subscriber(
            self.keys.setpoint, lambda s: self.remote.receive(s.payload.to_bytes()))
        self._leader = cell.leader_robot()
        self._leader_image = cell.leader_robot()  # own Pinocchio data per thread
        self._point = np.array(cell.target_point_m, dtype=float)
        self._image_enabled = image and video is None
        self.video = video
        self.video_signal: Any = None
        if video is not None:
            from stereotrack.remote.cell_video import CellVideo

            self.video_signal = CellVideo(session, self.keys, cell.name, video, clock=clock)

    def start(self) -> CellLink:
        if self.video is not None:
            self.video.start()
        loops = [self._status_loop] + ([self._image_loop] if self._image_enabled else [])
        for loop in loops:
            th = threading.Thread(target=loop, name=f"cell-link-{loop.__name__}", daemon=True)
            th.start()
            self._threads.append(th)
        return self

    def close(self) -> None:
        self._stop.set()
        for th in self._threads:
            th.join(timeout=3.0)
        if self.video is not None:
            self.video_signal.close()
            self.video.close()
        for p in (self._sub, *self._pub.values()):
            try:
                p.undeclare()
            except Exception as exc:  # noqa: BLE001 (zenoh raises its own ZError on a closed session)
                log.debug("undeclare: %s", exc)

    def __enter__(self) -> CellLink:
        return self.start()

    def __exit__(self, *exc: object) -> None:
        self.close()

    def _next(self, kind: str) -> int:
        self._seq[kind] += 1
        return self._seq[kind]

    # -- status and state --------------------------------------------------------------------
    def status(self, now: float) -> CellStatus:
        snap = self.snapshot()
        est = self.remote.estimator
        rec = self.recorder
        lvl = self.rate.level
        mode = "stopped" if rec.stop_reason is not None else "following"
        return CellStatus(
            self.cell.name, self._next("status"), now, mode, rec.stop_reason,
            snap.pointing_error_deg, snap.clamps, snap.faults, rec.applied_seq,
            rec.t_applied_s, len(rec.drive.dead_man.stops),
            LinkQuality(est.transit_min_s, est.offset_s, est.one_way_delay_s,
                        self.remote.newest_age_ms(now), self.remote.loss_fraction(),
                        dict(self.remote.dropped)),
            ImageSettings(lvl.fps, lvl.width_px, lvl.height_px, lvl.quality),
            self._video_status())

    def _video_status(self) -> VideoStatus | None:
        if self.video is None:
            return None
        f = self.video.figures()
        return VideoStatus(f["viewers"], f["fps"], f["bitrate_bps"], tuple(f["size_px"]),
                           f["eyes"], f["latency_ms"], f["camera_age_s"],
                           f["target_bitrate_bps"], f["frames_encoded"], f["key_frames"],
                           f["encode_cpu_ms"])

    def _status_loop(self) -> None:
        t_next = self.clock()
        age_before = None
        while not self._stop.is_set():
            now = self.clock()
            if self.video is not None:
                age = self.remote.newest_age_ms(now)
                if age is not None and age < 500.0 and (age_before or 0.0) > 1000.0:
                    self.video.request_key_frame()  # the link is back: the viewers need one
                age_before = age
            try:
                self._pub["status"].put(encode(self.status(now)))
                snap = self.snapshot()
                if snap.q_follower_rad is not None and snap.q_leader_rad is not None:
                    x, R = self._leader.camera_pose(np.asarray(snap.q_leader_rad))
                    p = x + R @ self._point
                    self._pub["state"].put(encode(CellState(
                        self.cell.name, self._next("state"), now, tuple(snap.q_follower_rad),
                        tuple(snap.q_leader_rad), tuple(float(v) for v in p))))
            except Exception as exc:  # noqa: BLE001 (a publisher error must not end the thread)
                log.warning("cell link: status not sent: %s", exc)
            t_next += self.status_period_s
            self._stop.wait(max(0.0, t_next - self.clock()))

    # -- the image ---------------------------------------------------------------------------
    def _renderer(self, level: Any, cache: dict) -> Any:
        key = (level.width_px, level.height_px)
        if key not in cache:
            from stereotrack.sim import Cell
            from stereotrack.view.camera_image import CameraImageRenderer
            from stereotrack.view.pinhole import PinholeCamera

            try:
                from stereotrack.view.robot_meshes import robot_meshes

                meshes = robot_meshes(self.cell.leader.model)
            except Exception as exc:  # noqa: BLE001 (no meshes: boxes along the links)
                log.info("camera image without meshes: %s", exc)
                meshes = None
            cell = Cell(self.cell.follower_robot(), self.cell.leader_robot())
            cache[key] = CameraImageRenderer(cell, PinholeCamera(*key), meshes)
        return cache[key]

    def _image_loop(self) -> None:
        from PIL import Image

        cache: dict = {}
        t_next = self.clock()
        while not self._stop.is_set():
            now = self.clock()
            view, t_view = self.remote.station_view()
            level = self.rate.update(now, view, t_view, self.remote.estimator.one_way_delay_s)
            snap = self.snapshot()
            if snap.q_follower_rad is not None:
                try:
                    img = self._renderer(level, cache).render(
                        np.asarray(snap.q_follower_rad), None if snap.q_leader_rad is None
                        else np.asarray(snap.q_leader_rad), self._target(snap))
                    buf = io.BytesIO()
                    Image.fromarray(img).save(buf, format="JPEG", quality=level.quality)
                    frame = ImageFrame(self.cell.name, self._next("image"), self.clock(),
                                       snap.t_s, level.width_px, level.height_px,
                                       buf.getvalue())
                    self._pub["image"].put(encode(frame))
                    self.images_sent += 1
                except Exception as exc:  # noqa: BLE001 (a frame lost, never the thread)
                    log.warning("cell link: image not sent: %s", exc)
            t_next = max(t_next + 1.0 / level.fps, self.clock())
            self._stop.wait(max(0.0, t_next - self.clock()))

    def _target(self, snap: CellSnapshot) -> np.ndarray | None:
        if snap.q_leader_rad is None:
            return None
        x, R = self._leader_image.camera_pose(np.asarray(snap.q_leader_rad))
        return x + R @ self._point
