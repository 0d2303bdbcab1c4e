"""The follower's camera measures its target: a marker seen by one or both eyes of the rig,
the tracked point's position in the camera frame with its covariance
(:mod:`stereotrack.vision.marker_measurement`), and the rendered truth it is checked against
(:mod:`stereotrack.vision.marker_render`)."""

from stereotrack.vision.marker_measurement import (
    REJECTIONS,
    MarkerMeasurement,
    MarkerMeasurer,
    tracked_point_in_marker_m,
)
from stereotrack.vision.marker_render import MarkerPairRenderer, RenderedPair

__all__ = [
    "REJECTIONS",
    "MarkerMeasurement",
    "MarkerMeasurer",
    "MarkerPairRenderer",
    "RenderedPair",
    "tracked_point_in_marker_m",
]
