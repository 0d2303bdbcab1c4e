"""The video's messages, written by the recording's writer from the packets
:class:`~stereotrack.recording.video_recording.VideoRecording` sends.

Per frame (log time its capture time on the run clock, ``clock_offset_ns + t_capture_s 1e9``):

* ``/follower/camera/<eye>/video`` (``foxglove.CompressedVideo``, ``format`` h264, ``frame_id``
  the eye's optical frame ``follower/camera/<eye>``): that eye's picture, one frame of Annex B;
* ``/follower/camera/tf`` (``foxglove.FrameTransforms``): ``world`` -> ``follower/camera``, the
  follower's camera pose at the capture time, T_world_camera = T_world_base T_base_camera(q),
  q the follower's measured joints linearly interpolated between the recorded cycles around
  the capture time (a frame waits for the first cycle after it until the video is ``wait_s``
  of capture time further, then takes the last cycle's; a frame older than the ``history_s``
  kept takes the first kept; no transform without a follower);

at the start, each second of capture time and at the start of each piece of a split recording:
``/follower/camera/<eye>/calibration`` (``foxglove.CameraCalibration``) and, on
``/follower/camera/tf``, ``follower/camera`` -> ``follower/camera/<eye>`` (``T_camera_eye``);
each presented-frame report: ``/follower/camera/latency``; each second and at the end:
``/follower/camera/status`` (frames, key frames, dropped, rejected, reports).
"""

from __future__ import annotations

import base64
import math
from collections import deque
from typing import Any

import numpy as np

from stereotrack.recording.video_calibration import (
    CAMERA_FRAME,
    calibration_message,
    eye_frame,
    eye_names,
    transform_message,
)

__all__ = ["VideoWriter"]


class VideoWriter:
    """Args: writer: the :class:`~stereotrack.recording.writer.RecordingWriter` (its sink, its
    clock, the follower's stream); wait_s: how long a frame waits for a follower cycle after
    its capture; history_s: the follower's joints kept."""

    def __init__(self, writer: Any, wait_s: float = 0.5, history_s: float = 10.0) -> None:
        self.writer = writer
        self.wait_s = wait_s
        self.history_s = history_s
        self.eyes: tuple[Any, ...] = ()
        self.names: tuple[str, ...] = ()
        self.active = False
        self._pending: deque[tuple[Any, ...]] = deque()
        self._t: deque[np.ndarray] = deque()
        self._q: deque[np.ndarray] = deque()
        self._next_static = -math.inf
        self._next_status = -math.inf
        self._piece = -1
        self._t_last = -math.inf
        self.frames = self.key_frames = self.presented = self.dropped = self.rejected = 0
        self.bitrate_bps: float | None = None
        self.stats: Any = None
        self._camera: Any = None
        spec = writer.streams.get("follower")
        if spec is not None and spec.model is not None and getattr(spec, "camera_frame", None):
            import pinocchio as pin

            model = spec.model
            self._camera = (model, model.createData(), model.getFrameId(spec.camera_frame),
                            pin.SE3(np.asarray(spec.T_world_base, dtype=float)))

    # -- in -------------------------------------------------------------------------------------
    def rows(self, rows: np.ndarray) -> None:
        """The follower's rows (before they are written): their times and measured joints,
        kept from the start (the video may begin after cycles already in: its first frames
        still find their joints)."""
        if self._camera is None or rows.shape[0] == 0:
            return
        L = self.writer.layouts["follower"]
        self._t.append(rows[:, L.T_S].copy())
        self._q.append(rows[:, L.Q_MEASURED].copy())
        while len(self._t) > 1 and self._t[-1][-1] - self._t[0][-1] > self.history_s:
            self._t.popleft()
            self._q.popleft()

    def receive(self, message: tuple[Any, ...]) -> None:
        """A packet from the video recording (written at the next :meth:`drain`)."""
        if message[0] == "config":
            self.eyes, self.bitrate_bps = tuple(message[1]), message[3]
            self.names = eye_names(len(self.eyes))
            self.active = True
            self._next_static = -math.inf
        elif message[0] == "end":
            self.stats = message[1]
            self._pending.append(message)
        else:
            self._pending.append(message)

    # -- out ------------------------------------------------------------------------------------
    def drain(self, final: bool = False) -> None:
        """Write the packets whose joints are in (all of them when ``final``)."""
        t_joints = self._t[-1][-1] if self._t else -math.inf
        t_newest = max((m[2] for m in self._pending if m[0] == "frame"), default=-math.inf)
        while self._pending:
            m = self._pending[0]
            if (m[0] == "frame" and not final and self._camera is not None
                    and m[2] > t_joints and t_newest - m[2] < self.wait_s):
                break  # its follower cycle is not in yet (and the video not wait_s ahead)
            self._pending.popleft()
            if self.writer.sink.ended_early is not None:
                continue
            getattr(self, f"_{m[0]}")(*m[1:])
        if final and self.active:
            self.status(self._t_last)

    def _frame(self, seq: int, t_s: float, packets: tuple[tuple[bytes, bool], ...],
               dropped: int, rejected: int) -> None:
        sink, t_ns = self.writer.sink, self.writer.t_ns(t_s)
        self._t_last = max(self._t_last, t_s)
        self.dropped, self.rejected = dropped, rejected
        if t_s >= self._next_static or sink.pieces != self._piece:
            self._piece, self._next_static = sink.pieces, t_s + 1.0
            self._static(t_ns)
        camera = self._camera_pose(t_s)
        if camera is not None:
            sink.write("/follower/camera/tf", t_ns, {"transforms": [
                transform_message("world", CAMERA_FRAME, camera, t_ns)]})
        for name, (data, _key) in zip(self.names, packets, strict=True):
            sink.write(f"/follower/camera/{name}/video", t_ns, {
                "timestamp": {"sec": t_ns // 1_000_000_000, "nsec": t_ns % 1_000_000_000},
                "frame_id": eye_frame(name), "data": base64.b64encode(data).decode(),
                "format": "h264"})
        self.frames += 1
        self.key_frames += all(k for _, k in packets)
        if t_s >= self._next_status:
            self._next_status = t_s + 1.0
            self.status(t_s)

    def _static(self, t_ns: int) -> None:
        sink = self.writer.sink
        for k, name in enumerate(self.names):
            sink.write(f"/follower/camera/{name}/calibration", t_ns,
                       calibration_message(self.eyes, k, t_ns))
        sink.write("/follower/camera/tf", t_ns, {"transforms": [
            transform_message(CAMERA_FRAME, eye_frame(name), e.T_camera_eye, t_ns)
            for name, e in zip(self.names, self.eyes, strict=True)]})

    def _presented(self, seq: int, t_capture_s: float, t_presented_s: float,
                   latency_ms: float) -> None:
        self.presented += 1
        self.writer.sink.write("/follower/camera/latency", self.writer.t_ns(t_presented_s), {
            "seq": seq, "t_capture_s": t_capture_s, "t_presented_s": t_presented_s,
            "latency_ms": latency_ms})

    def _end(self, stats: Any) -> None:
        self.dropped, self.rejected = stats.dropped, sum(stats.rejected.values())

    def status(self, t_s: float) -> None:
        if not math.isfinite(t_s):
            return
        s = self.stats
        self.writer.sink.write("/follower/camera/status", self.writer.t_ns(t_s), {
            "t_s": t_s, "frames": self.frames, "key_frames": self.key_frames,
            "dropped": self.dropped, "rejected": self.rejected,
            "presented": self.presented,
            "encode_ms_per_frame": None if s is None else s.encode_ms_per_frame,
            "bitrate_bps": self.bitrate_bps})

    def _camera_pose(self, t_s: float) -> np.ndarray | None:
        """T_world_camera at ``t_s`` (module docstring); None: no follower joints."""
        if self._camera is None or not self._t:
            return None
        import pinocchio as pin

        t, q = np.concatenate(self._t), np.concatenate(self._q)
        ok = np.all(np.isfinite(q), axis=1)
        t, q = t[ok], q[ok]
        if t.size == 0:
            return None
        k = int(np.searchsorted(t, t_s))
        if k <= 0 or k >= t.size:
            q_s = q[0] if k <= 0 else q[-1]
        else:
            a = (t_s - t[k - 1]) / (t[k] - t[k - 1]) if t[k] > t[k - 1] else 1.0
            q_s = q[k - 1] + a * (q[k] - q[k - 1])
        model, data, fid, T_wb = self._camera
        pin.framesForwardKinematics(model, data, q_s)
        return (T_wb * data.oMf[fid]).homogeneous
