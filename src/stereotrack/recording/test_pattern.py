"""A stereo test pattern to record where no camera is (``simulate --record-video``, the tests):
a textured picture panning a few pixels a frame, the same in both eyes shifted by a constant
disparity, each frame's number and capture time in its pixel stamp
(:mod:`stereotrack.video.pixel_stamp`), so that a recording's video can be checked frame by
frame after H.264.

The texture is smooth noise (a camera's picture, not white noise that no encoder compresses):
uniform noise averaged over 5 x 5 pixels, on a slow gradient.
"""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np

from stereotrack.errors import InvalidInputError
from stereotrack.video.frame import VideoFrame
from stereotrack.video.pixel_stamp import stamp

__all__ = ["TestPattern"]


class TestPattern:
    """Args: size_px: one eye's (width, height); eyes: 1 or 2; pan_px: the pan per frame;
    disparity_px: the right eye's shift; seed: the texture's."""

    __test__ = False  # not a pytest class

    def __init__(self, size_px: tuple[int, int], eyes: int = 2, pan_px: int = 3,
                 disparity_px: int = 12, seed: int = 0) -> None:
        w, h = (int(v) for v in size_px)
        if not (128 <= w <= 4096 and 64 <= h <= 4096) or eyes not in (1, 2):
            raise InvalidInputError("test pattern", "one or two eyes of >= 128 x 64 px",
                                    f"{eyes} of {size_px}")
        self.size_px, self.eyes, self.pan_px, self.disparity_px = (w, h), eyes, pan_px, disparity_px
        rng = np.random.default_rng(seed)
        width = 4 * w
        noise = rng.uniform(0, 255, (h + 4, width + 4, 3))
        c = noise.cumsum(0).cumsum(1)
        c = np.pad(c, ((1, 0), (1, 0), (0, 0)))
        box = (c[5:, 5:] - c[:-5, 5:] - c[5:, :-5] + c[:-5, :-5]) / 25.0
        ramp = np.linspace(-60, 60, width)[None, :, None]
        self._texture = np.clip(128 + 2.5 * (box - 127.5) + ramp, 0, 255).astype(np.uint8)

    def frame(self, seq: int, t_capture_s: float) -> VideoFrame:
        """Frame ``seq`` (from 1) captured at ``t_capture_s``."""
        w, _ = self.size_px
        span = self._texture.shape[1] - w - self.disparity_px
        x = (seq * self.pan_px) % span
        eyes = [np.ascontiguousarray(self._texture[:, x + k * self.disparity_px:
                                                   x + k * self.disparity_px + w])
                for k in range(self.eyes)]
        for e in eyes:
            stamp(e, seq, t_capture_s)
        return VideoFrame(seq, t_capture_s, tuple(eyes))

    def frames(self, t0_s: float, fps: float, n: int) -> Iterator[VideoFrame]:
        """``n`` frames from ``t0_s`` at ``fps``, numbered from 1."""
        for k in range(n):
            yield self.frame(k + 1, t0_s + k / fps)
