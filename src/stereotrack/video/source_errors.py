"""Errors of the camera sources (subclasses of the package's base)."""

from __future__ import annotations

from stereotrack.errors import StereotrackError

__all__ = ["CameraSourceError"]


class CameraSourceError(StereotrackError, RuntimeError):
    """A camera source that cannot be opened as asked: a missing device, a resolution the
    device does not give, a plug-in that returns something else than a source, a spec that
    names no source.

    Attributes:
        source: the source as given (a spec, a device, a pipeline).
        reason: what is wrong and what was expected, in words.
    """

    def __init__(self, source: str, reason: str) -> None:
        super().__init__(f"camera source {source!r}: {reason}")
        self.source = source
        self.reason = reason
