"""Errors of the calibration (subclasses of the package's base)."""

from __future__ import annotations

from stereotrack.errors import StereotrackError

__all__ = ["CalibrationError", "DegeneratePosesError", "TooFewImagesError"]


class CalibrationError(StereotrackError, ValueError):
    """The calibration cannot be made from what it was given (the message says why)."""


class TooFewImagesError(CalibrationError):
    """The marker was seen in fewer images than the solve needs.

    Attributes:
        seen: images in which the marker was found (and its pose solved).
        needed: the least the solve accepts.
    """

    def __init__(self, seen: int, needed: int, total: int, detail: str = "") -> None:
        self.seen, self.needed, self.total = seen, needed, total
        what = "the marker was not seen in any image" if seen == 0 else (
            f"the marker was seen in {seen} of {total} images")
        super().__init__(f"{what}; the calibration needs it in at least {needed}"
                         + (f" ({detail})" if detail else ""))


class DegeneratePosesError(CalibrationError):
    """The images' poses do not determine the unknowns (one pose, a pure translation, ...)."""
