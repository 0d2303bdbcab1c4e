"""Live video from the follower's camera to the operator (mono or a stereo pair): camera
sources, the frame type they deliver, and the pixel stamp that lets the chain be measured."""

from stereotrack.video.frame import VideoFrame
from stereotrack.video.pixel_stamp import read_stamp, stamp
from stereotrack.video.source import CameraSource

__all__ = ["CameraSource", "VideoFrame", "read_stamp", "stamp"]
