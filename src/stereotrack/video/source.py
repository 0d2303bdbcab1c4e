"""What every camera source is (a V4L2 device, a GStreamer pipeline, a plug-in, the simulated
stereo camera, the synthetic test pattern): frames with their capture time on the cell PC's
clock (:class:`~stereotrack.video.frame.VideoFrame`).

``read(timeout_s)`` blocks until the next frame, returns it, or returns None when none came
within ``timeout_s`` (a camera that stops delivering is not an exception: the caller says so and
goes on). ``close()`` releases the device; a source is a context manager.
"""

from __future__ import annotations

from typing import Protocol, runtime_checkable

from stereotrack.video.frame import VideoFrame

__all__ = ["CameraSource"]


@runtime_checkable
class CameraSource(Protocol):
    fps: float
    """The rate the source delivers at, frames per second."""
    eyes: int
    """1 (mono) or 2 (a stereo pair)."""
    size_px: tuple[int, int]
    """One eye's (width, height)."""

    def read(self, timeout_s: float) -> VideoFrame | None: ...

    def close(self) -> None: ...

    def __enter__(self) -> CameraSource: ...

    def __exit__(self, *exc: object) -> None: ...
