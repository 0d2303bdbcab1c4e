"""Cameras through OpenCV: a V4L2 / UVC device (an index or a path such as ``/dev/video0``), a
video file, or a GStreamer pipeline (``gst:PIPELINE``, only where OpenCV was built with
GStreamer: the PyPI wheels are not, and the source says so).

Stereo: two devices (``devices=[left, right]``, grabbed together, then decoded: the two
exposures as close as the devices allow), or one device delivering both eyes side by side
(``eyes=2`` with one device, as common USB stereo cameras do: the picture's left half is the left
eye). The eyes come out RGB.

Resolution: a device is asked for ``size_px`` per eye (the cell file's intrinsics' size; twice
the width side by side) and ``fps``; one that delivers another size is refused at open
(:class:`~stereotrack.video.source_errors.CameraSourceError` naming the device, the size asked
and the size given): the cell's intrinsics hold only at their own resolution. A file is
refused likewise when a size was asked.

Time: ``t_capture_s`` is ``clock()`` (the cell's ``time.perf_counter``) when the grab returns
(the left device's, for a pair): the exposure ended a frame's transfer earlier, which this does
not correct. A live device is read by a :class:`~stereotrack.video.grab_loop.GrabLoop` that
drops old frames (a slow reader sees a gap in ``seq``); one that stops delivering makes
``read`` return None, and after a second of failed grabs it is opened again (unplugged and
plugged back). A file is played at its frame rate with ``realtime`` (the default), or as fast
as it is read without (every frame, in order: tests), once or in a ``loop``.
"""

from __future__ import annotations

import logging
import math
import os
import stat
import time
from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np

from stereotrack.video.frame import VideoFrame
from stereotrack.video.grab_loop import END, GrabLoop, SourceStats
from stereotrack.video.source_errors import CameraSourceError

__all__ = ["OpenCVSource", "has_gstreamer"]

log = logging.getLogger(__name__)

_RETRY_S = 0.05
_REOPEN_AFTER = 20
"""Grabs failed in a row (at ``_RETRY_S``: a second) before a device is opened again."""


def has_gstreamer() -> bool:
    """Whether this OpenCV was built with GStreamer."""
    import cv2

    for line in cv2.getBuildInformation().splitlines():
        if line.strip().startswith("GStreamer:"):
            return line.split(":", 1)[1].strip().upper().startswith("YES")
    return False


def _is_device(path: str) -> bool:
    try:
        return stat.S_ISCHR(os.stat(path).st_mode)
    except OSError:
        return False


class _Capture:
    """One cv2.VideoCapture: what it is (device, file, pipeline) and how it was opened."""

    def __init__(self, device: str | int, size_px: tuple[int, int] | None, fps: float | None
                 ) -> None:
        import cv2

        self.name = str(device)
        self.live = True
        self._args = (device, size_px, fps)
        if isinstance(device, int) or (isinstance(device, str) and device.isdigit()):
            index = int(device)
            self.name = f"device {index} (/dev/video{index})"
            if not _is_device(f"/dev/video{index}"):
                raise CameraSourceError(str(device), f"no such camera: /dev/video{index} does "
                                                     "not exist")
            cap = cv2.VideoCapture(index)
        elif device.startswith("gst:"):
            if not has_gstreamer():
                raise CameraSourceError(device, "this OpenCV has no GStreamer (cv2."
                                                "getBuildInformation(): GStreamer NO; the PyPI "
                                                "wheels have none): use a device or a file, or "
                                                "an OpenCV built with GStreamer")
            cap = cv2.VideoCapture(device[4:], cv2.CAP_GSTREAMER)
        else:
            if not Path(device).exists():
                raise CameraSourceError(device, "no such device or file")
            self.live = _is_device(device)
            cap = cv2.VideoCapture(device)
        if not cap.isOpened():
            raise CameraSourceError(self.name, "OpenCV cannot open it (busy, not a camera, or "
                                               "not a video it can decode)")
        self.cap = cap
        if self.live and size_px is not None:
            cap.set(cv2.CAP_PROP_FRAME_WIDTH, size_px[0])
            cap.set(cv2.CAP_PROP_FRAME_HEIGHT, size_px[1])
        if self.live and fps is not None:
            cap.set(cv2.CAP_PROP_FPS, fps)
        self.size_px = (int(cap.get(cv2.CAP_PROP_FRAME_WIDTH)),
                        int(cap.get(cv2.CAP_PROP_FRAME_HEIGHT)))
        f = cap.get(cv2.CAP_PROP_FPS)
        self.fps = float(f) if math.isfinite(f) and 0.0 < f <= 1000.0 else None

    def reopen(self) -> None:
        """Open the device again (it was unplugged, or its driver gave up)."""
        self.cap.release()
        try:
            self.cap = _Capture(*self._args).cap
        except CameraSourceError as exc:
            log.info("%s: not back yet: %s", self.name, exc.reason)

    def rewind(self) -> bool:
        import cv2

        return bool(self.cap.set(cv2.CAP_PROP_POS_FRAMES, 0))


class OpenCVSource:
    """Module docstring. Args: devices: one or two (an index, a path, a file, ``gst:...``);
    eyes: 2 with one device splits it side by side (default: one eye per device); size_px: one
    eye's (width, height) to ask for and insist on (None: what the device gives); fps: the rate
    to ask for (None: the device's; 30 if it says none)."""

    def __init__(self, devices: Sequence[str | int], *, eyes: int | None = None,
                 size_px: tuple[int, int] | None = None, fps: float | None = None,
                 realtime: bool = True, loop: bool = False,
                 clock: Callable[[], float] = time.perf_counter) -> None:
        devices = list(devices)
        if not 1 <= len(devices) <= 2:
            raise CameraSourceError(",".join(map(str, devices)),
                                    "expected one device or two (left, right)")
        self.eyes = len(devices) if eyes is None else int(eyes)
        if self.eyes not in (1, 2) or (len(devices) == 2 and self.eyes != 2):
            raise CameraSourceError(",".join(map(str, devices)),
                                    f"expected 1 or 2 eyes ({len(devices)} devices), got {eyes}")
        self._split = self.eyes == 2 and len(devices) == 1
        ask = None if size_px is None else (int(size_px[0]) * (2 if self._split else 1),
                                             int(size_px[1]))
        self._caps: list[_Capture] = []
        try:
            for d in devices:
                self._caps.append(_Capture(d, ask, fps))
            self._check_sizes(ask)
        except BaseException:
            self._release()
            raise
        w, h = self._caps[0].size_px
        self.size_px = (w // 2, h) if self._split else (w, h)
        self.fps = float(fps or self._caps[0].fps or 30.0)
        self._clock = clock
        self._loop_file = loop
        self._failed = 0
        live = any(c.live for c in self._caps)
        name = " + ".join(c.name for c in self._caps)
        self._grabber = GrabLoop(name, self._grab, self._check_frame, drop_old=live,
                                 period_s=None if live or not realtime else 1.0 / self.fps,
                                 release=self._release, clock=clock)

    def _check_sizes(self, ask: tuple[int, int] | None) -> None:
        sizes = {c.size_px for c in self._caps}
        if len(sizes) > 1:
            raise CameraSourceError(" + ".join(c.name for c in self._caps),
                                    f"expected both eyes of one size, got {sorted(sizes)}")
        for c in self._caps:
            if ask is not None and c.size_px != ask:
                what = "per eye side by side, " if self._split else ""
                raise CameraSourceError(
                    c.name, f"gives {c.size_px[0]}x{c.size_px[1]}, the cell file's camera is "
                            f"{ask[0] // (2 if self._split else 1)}x{ask[1]} {what}"
                            "(follower.camera.intrinsics width_px, height_px): set the cell "
                            "file to what the camera gives (and calibrate it there), or the "
                            "camera to what the cell file says")
        if self._split and self._caps[0].size_px[0] % 2:
            raise CameraSourceError(self._caps[0].name, "expected an even width to split side "
                                                        f"by side, got {self._caps[0].size_px}")

    @property
    def stats(self) -> SourceStats:
        return self._grabber.stats

    def _grab(self) -> object:
        import cv2

        ok = [c.cap.grab() for c in self._caps]
        t = self._clock()
        if not all(ok):
            if self._caps[0].live:
                self._failed += 1
                time.sleep(_RETRY_S)
                if self._failed % _REOPEN_AFTER == 0:
                    for c in self._caps:
                        c.reopen()
                return None
            if self._loop_file and all(c.rewind() for c in self._caps):
                return None
            return END
        self._failed = 0
        images = []
        for c in self._caps:
            ok_r, bgr = c.cap.retrieve()
            if not ok_r or bgr is None:
                return None
            images.append(cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB))
        if self._split:
            w = images[0].shape[1] // 2
            images = [np.ascontiguousarray(images[0][:, :w]),
                      np.ascontiguousarray(images[0][:, w:2 * w])]
        return tuple(images), t

    def _check_frame(self, frame: VideoFrame) -> str | None:
        if frame.size_px != self.size_px or len(frame.eyes) != self.eyes:
            return (f"expected {self.eyes} x {self.size_px[0]}x{self.size_px[1]}, got "
                    f"{len(frame.eyes)} x {frame.size_px[0]}x{frame.size_px[1]}")
        return None

    def _release(self) -> None:
        for c in self._caps:
            c.cap.release()

    def read(self, timeout_s: float) -> VideoFrame | None:
        return self._grabber.read(timeout_s)

    def close(self) -> None:
        self._grabber.close()

    def __enter__(self) -> OpenCVSource:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
