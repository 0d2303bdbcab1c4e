"""H.264 for live video: x264 through PyAV (preset ultrafast, tune zerolatency: no frame held
back, one slice per frame), one picture per :class:`~stereotrack.video.frame.VideoFrame` (the
eyes side by side, left first), scaled to ``output_size_px`` first when that differs.

Rate: average bitrate ``bitrate_bps`` with a VBV buffer of ``vbv_s`` of it (frames never far
over their share, so one frame never floods the link); a key frame every ``keyint_s`` and on
request (:meth:`H264Encoder.request_key_frame`: a receiver's picture loss indication).
libx264 takes a new bitrate or size only when opened, so a change (``bitrate_bps``,
``output_size_px`` setters) reopens the encoder at the next frame, which is then a key frame:
rate control should change either seldom (seconds apart), as the congestion control does.

Timestamps: ``pts`` in ``TIME_BASE`` (90 kHz, RTP's video clock) from the frame's capture time
on the cell's clock, ``pts = round(t_capture_s * 90000)``; the packet carries ``seq`` and
``t_capture_s`` unchanged. Cost on this machine (``../shared/reference/video.md``): 1 ms per
640x480, 3 ms per 1280x720, 6 ms per 2560x720 of CPU, one thread.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from fractions import Fraction

import numpy as np

from stereotrack.errors import InvalidInputError
from stereotrack.video.frame import VideoFrame

__all__ = ["TIME_BASE", "EncodedFrame", "H264Encoder"]

TIME_BASE = Fraction(1, 90000)


@dataclass(frozen=True)
class EncodedFrame:
    seq: int
    t_capture_s: float
    pts: int
    """In ``TIME_BASE`` (90 kHz)."""
    data: bytes
    """H.264 Annex B (start codes), SPS/PPS in front of every key frame."""
    key: bool
    size_px: tuple[int, int]
    """The encoded picture's (width, height): all eyes side by side."""
    eyes: int


def _check_size(name: str, size_px: tuple[int, int]) -> tuple[int, int]:
    w, h = (int(v) for v in size_px)
    if not (16 <= w <= 8192 and 16 <= h <= 4320 and w % 2 == 0 and h % 2 == 0):
        raise InvalidInputError(name, "even width and height, 16..8192 x 16..4320", f"{size_px}")
    return w, h


class H264Encoder:
    """Module docstring. Not thread-safe: one thread encodes."""

    def __init__(self, output_size_px: tuple[int, int], fps: float, bitrate_bps: float,
                 keyint_s: float = 2.0, vbv_s: float = 0.1, threads: int = 1) -> None:
        import av  # the video extra

        self._av = av
        if not (math.isfinite(fps) and 1.0 <= fps <= 240.0):
            raise InvalidInputError("fps", "1..240 frames per second", f"{fps}")
        if not (math.isfinite(keyint_s) and keyint_s > 0):
            raise InvalidInputError("keyint_s", "> 0 s", f"{keyint_s}")
        self.fps = float(fps)
        self.keyint_s = float(keyint_s)
        self.vbv_s = float(vbv_s)
        self.threads = int(threads)
        self._size = _check_size("output_size_px", output_size_px)
        self._bitrate = self._check_bitrate(bitrate_bps)
        self._ctx = None
        self._key_requested = True
        self.frames = 0
        self.key_frames = 0
        self.bytes = 0

    @staticmethod
    def _check_bitrate(bitrate_bps: float) -> int:
        if not (math.isfinite(bitrate_bps) and 50e3 <= bitrate_bps <= 200e6):
            raise InvalidInputError("bitrate_bps", "50 kbit/s .. 200 Mbit/s", f"{bitrate_bps}")
        return int(bitrate_bps)

    @property
    def bitrate_bps(self) -> int:
        return self._bitrate

    @bitrate_bps.setter
    def bitrate_bps(self, value: float) -> None:
        b = self._check_bitrate(value)
        if b != self._bitrate:
            self._bitrate, self._ctx = b, None

    @property
    def output_size_px(self) -> tuple[int, int]:
        return self._size

    @output_size_px.setter
    def output_size_px(self, value: tuple[int, int]) -> None:
        s = _check_size("output_size_px", value)
        if s != self._size:
            self._size, self._ctx = s, None

    def request_key_frame(self) -> None:
        """The next frame is a key frame (a receiver lost the picture)."""
        self._key_requested = True

    def _open(self):  # noqa: ANN202 (a PyAV codec context)
        av = self._av
        ctx = av.CodecContext.create("libx264", "w")
        ctx.width, ctx.height = self._size
        ctx.pix_fmt = "yuv420p"
        ctx.framerate = Fraction(self.fps).limit_denominator(1001)
        ctx.time_base = TIME_BASE
        ctx.bit_rate = self._bitrate
        ctx.thread_count = self.threads
        kbit = max(1, self._bitrate // 1000)
        keyint = max(1, round(self.keyint_s * self.fps))
        ctx.options = {
            "preset": "ultrafast", "tune": "zerolatency", "profile": "baseline",
            "x264-params": (f"keyint={keyint}:min-keyint={keyint}:scenecut=0:repeat-headers=1:"
                            f"vbv-maxrate={kbit}:vbv-bufsize={max(1, round(kbit * self.vbv_s))}:"
                            "nal-hrd=none:annexb=1"),
        }
        ctx.open()
        self._key_requested = True
        return ctx

    def _yuv(self, rgb: np.ndarray):  # noqa: ANN202 (a PyAV frame)
        w, h = self._size
        if rgb.shape[1] != w or rgb.shape[0] != h:
            import cv2

            rgb = cv2.resize(rgb, (w, h), interpolation=cv2.INTER_AREA)
        try:
            import cv2

            yuv = cv2.cvtColor(np.ascontiguousarray(rgb), cv2.COLOR_RGB2YUV_I420)
            return self._av.VideoFrame.from_ndarray(yuv, format="yuv420p")
        except ImportError:
            return self._av.VideoFrame.from_ndarray(rgb, format="rgb24").reformat(
                format="yuv420p")

    def encode(self, frame: VideoFrame) -> list[EncodedFrame]:
        """The frame's packets (one with zero latency; none only if x264 held it back)."""
        if self._ctx is None:
            self._ctx = self._open()
        pic = self._yuv(frame.side_by_side())
        pts = round(frame.t_capture_s * 90000)
        pic.pts = pts
        if self._key_requested:
            pic.pict_type = self._av.video.frame.PictureType.I
            self._key_requested = False
        out = []
        for p in self._ctx.encode(pic):
            data = bytes(p)
            out.append(EncodedFrame(frame.seq, frame.t_capture_s, pts if p.pts is None
                                    else int(p.pts), data, bool(p.is_keyframe), self._size,
                                    len(frame.eyes)))
            self.frames += 1
            self.key_frames += bool(p.is_keyframe)
            self.bytes += len(data)
        return out
