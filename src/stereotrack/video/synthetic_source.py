"""A synthetic camera: a moving, textured test pattern for measuring the video chain.

The picture is a camera-like texture (smoothed noise at three scales, a colour gradient: it
compresses like a photograph, not like white noise or a flat test card), seen through a window
that pans on a circle of ``pan_px`` radius once every ``pan_period_s``, with a bright bar
sweeping across; the right eye (``eyes=2``) sees the same texture ``disparity_px`` further
left, as a stereo pair sees a far wall. Each frame's left eye carries the
:mod:`~stereotrack.video.pixel_stamp` (its ``seq`` and capture time), so a viewer reads back
which frame it shows and when it was taken.

Timing: frame ``k`` is due at ``t0 + k / fps`` (``time.perf_counter``, the cell's clock);
:meth:`SyntheticSource.read` waits for the next due instant, then stamps and returns the frame
with ``t_capture_s`` the instant it was made. A reader more than a frame late skips the frames
it missed (``seq`` jumps, as a camera's counter does when its buffer overflows). ``hold()``
stops the delivery (a camera that stops: :meth:`read` returns None after its timeout) until
``hold(False)``.
"""

from __future__ import annotations

import math
import threading
import time

import numpy as np

from stereotrack.errors import InvalidInputError
from stereotrack.video.frame import VideoFrame
from stereotrack.video.pixel_stamp import stamp

__all__ = ["SyntheticSource"]


def _texture(h: int, w: int, seed: int) -> np.ndarray:
    """Smoothed noise at three scales plus a gradient, uint8 RGB (h, w, 3)."""
    import cv2

    rng = np.random.default_rng(seed)
    acc = np.zeros((h, w, 3), np.float32)
    for cell_px, weight in ((64, 0.55), (12, 0.3), (3, 0.15)):
        small = rng.random((max(2, h // cell_px), max(2, w // cell_px), 3), dtype=np.float32)
        acc += weight * cv2.resize(small, (w, h), interpolation=cv2.INTER_CUBIC)
    ramp = np.linspace(0.0, 1.0, w, dtype=np.float32)[None, :, None]
    acc = 0.75 * acc + 0.25 * ramp * np.array([1.0, 0.6, 0.2], np.float32)
    return np.clip(acc * 255.0, 0, 255).astype(np.uint8)


class SyntheticSource:
    """Module docstring. Args: size_px: one eye's (width, height), even, width >= 128;
    eyes: 1 or 2; fps: frames per second (1..240); stamp_both: the stamp in the right eye too
    (a recording's check of each eye's video), not only in the left."""

    def __init__(self, size_px: tuple[int, int] = (640, 480), eyes: int = 2, fps: float = 30.0,
                 *, pan_px: int = 48, pan_period_s: float = 8.0, disparity_px: int = 16,
                 seed: int = 0, stamp_both: bool = False) -> None:
        w, h = (int(v) for v in size_px)
        if not (128 <= w <= 8192 and 16 <= h <= 4320 and w % 2 == 0 and h % 2 == 0):
            raise InvalidInputError("size_px", "even, 128..8192 x 16..4320", f"{size_px}")
        if eyes not in (1, 2):
            raise InvalidInputError("eyes", "1 (mono) or 2 (stereo)", f"{eyes}")
        if not (math.isfinite(fps) and 1.0 <= fps <= 240.0):
            raise InvalidInputError("fps", "1..240 frames per second", f"{fps}")
        self.size_px = (w, h)
        self.eyes = int(eyes)
        self.fps = float(fps)
        self.pan_px = int(pan_px)
        self.pan_period_s = float(pan_period_s)
        self.disparity_px = int(disparity_px)
        self.stamp_both = bool(stamp_both)
        self._tex = _texture(h + 2 * self.pan_px, w + 2 * self.pan_px + self.disparity_px, seed)
        self._t0 = time.perf_counter()
        self._k = 0
        self._seq = 0
        self._held = threading.Event()
        self._closed = threading.Event()

    def hold(self, on: bool = True) -> None:
        """Stop delivering frames (a camera that stops), or start again."""
        if on:
            self._held.set()
        else:
            self._held.clear()
            self._t0, self._k = time.perf_counter(), 0

    def read(self, timeout_s: float) -> VideoFrame | None:
        """The next frame when it is due, or None if it is not within ``timeout_s`` (held,
        closed)."""
        t_end = time.perf_counter() + timeout_s
        period = 1.0 / self.fps
        while True:
            if self._closed.is_set():
                return None
            now = time.perf_counter()
            if self._held.is_set():
                if now >= t_end:
                    return None
                self._closed.wait(min(0.05, t_end - now))
                continue
            due = self._t0 + (self._k + 1) * period
            if now >= due:
                break
            if due > t_end:
                self._closed.wait(max(0.0, t_end - now))
                return None
            self._closed.wait(due - now)
        missed = int((now - due) / period)
        self._k += 1 + missed
        self._seq += 1 + missed
        return self.frame(self._seq, time.perf_counter())

    def frame(self, seq: int, t_capture_s: float) -> VideoFrame:
        """Frame ``seq`` (from 1) as if captured at ``t_capture_s``, without waiting: the
        picture of ``seq / fps`` s into the motion, ``seq`` and ``t_capture_s`` in the left eye's
        stamp (what :meth:`read` returns when it is due; a recording's stand-in camera)."""
        w, h = self.size_px
        t_s = seq / self.fps
        a = 2.0 * math.pi * t_s / self.pan_period_s
        x = int(round(self.pan_px * (1.0 + math.cos(a)))) + self.disparity_px
        y = int(round(self.pan_px * (1.0 + math.sin(a))))
        left = self._tex[y:y + h, x:x + w].copy()
        bar = int((t_s * 0.25 % 1.0) * w)  # a bright bar across in 4 s
        left[:, bar:bar + max(2, w // 80)] = (250, 240, 200)
        eyes = [left]
        if self.eyes == 2:
            xr = x - self.disparity_px
            right = self._tex[y:y + h, xr:xr + w].copy()
            right[:, max(0, bar - self.disparity_px):max(2, bar - self.disparity_px + w // 80)] \
                = (250, 240, 200)
            eyes.append(right)
        for eye in eyes if self.stamp_both else eyes[:1]:
            stamp(eye, seq, t_capture_s)
        return VideoFrame(seq, t_capture_s, tuple(eyes))

    def close(self) -> None:
        self._closed.set()

    def __enter__(self) -> SyntheticSource:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
