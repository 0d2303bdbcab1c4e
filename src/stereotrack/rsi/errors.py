"""Errors of the RSI interface (all :class:`~stereotrack.errors.StereotrackError`)."""

from __future__ import annotations

from stereotrack.errors import StereotrackError

__all__ = ["DatagramError"]


class DatagramError(StereotrackError, ValueError):
    """A datagram that is not a valid RSI message.

    Attributes:
        reason: a short code for counting ("too_large", "not_xml", "missing_aipos", ...).
        detail: what was expected and what came, in words.
    """

    def __init__(self, reason: str, detail: str) -> None:
        super().__init__(f"rejected datagram ({reason}): {detail}")
        self.reason = reason
        self.detail = detail
