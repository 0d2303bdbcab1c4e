"""Calibration of the leader's base (in the follower's frame) and of the camera on the follower's
flange from the follower camera's own pictures of a marker on the leader's tool
(``stereotrack cell calibrate``)."""

from stereotrack.calibration.errors import (
    CalibrationError,
    DegeneratePosesError,
    TooFewImagesError,
)
from stereotrack.calibration.marker import CameraIntrinsics, MarkerSpec
from stereotrack.calibration.observations import Observation
from stereotrack.calibration.solver import ImageResidual, Solution, solve

__all__ = [
    "CalibrationError",
    "CameraIntrinsics",
    "DegeneratePosesError",
    "ImageResidual",
    "MarkerSpec",
    "Observation",
    "Solution",
    "TooFewImagesError",
    "solve",
]
