"""The follower's camera measures its target: a marker seen by one or both eyes of the rig,
the tracked point's position in the camera frame with its covariance
(:mod:`stereotrack.vision.marker_measurement`), in the world with the picture's angle error
(:mod:`stereotrack.vision.world_measurement`), in its own thread off the control cycle
(:mod:`stereotrack.vision.marker_worker`), the emulated camera in a process of its own, drawing
and measuring each capture off the RSI answer path (:mod:`stereotrack.vision.
emulated_camera_process`: ``cell check --target vision|fused``), the rendered truth it is
checked against (:mod:`stereotrack.vision.marker_render`) and the cost per stereo pair
(:mod:`stereotrack.vision.pair_cost`: ``stereotrack bench``)."""

from stereotrack.vision.marker_measurement import (
    REJECTIONS,
    MarkerMeasurement,
    MarkerMeasurer,
    tracked_point_in_marker_m,
)
from stereotrack.vision.marker_render import MarkerPairRenderer, RenderedPair
from stereotrack.vision.marker_worker import MarkerWorker
from stereotrack.vision.world_measurement import WorldMarkerMeasurement, in_world

__all__ = [
    "REJECTIONS",
    "MarkerMeasurement",
    "MarkerMeasurer",
    "MarkerPairRenderer",
    "MarkerWorker",
    "RenderedPair",
    "WorldMarkerMeasurement",
    "in_world",
    "tracked_point_in_marker_m",
]
