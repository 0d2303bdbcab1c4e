"""Calibration of the leader's base (in the follower's frame) and of the camera on the follower's
flange from the follower camera's own pictures of a marker on the leader's tool
(``stereotrack cell calibrate``). The solve is :func:`stereotrack.calibration.solver.solve`,
the whole procedure :func:`stereotrack.calibration.procedure.calibrate_frames` (kept out of
this package's namespace: the cell file imports the marker's types from here, and they must
stay light to import)."""

from stereotrack.calibration.errors import (
    CalibrationError,
    DegeneratePosesError,
    TooFewImagesError,
)
from stereotrack.calibration.marker import CameraIntrinsics, MarkerSpec

__all__ = [
    "CalibrationError",
    "CameraIntrinsics",
    "DegeneratePosesError",
    "MarkerSpec",
    "TooFewImagesError",
]
