"""The live viewer: the cell in 3D in the browser, the follower camera's image, live figures.

Needs the ``view`` extra (viser, rtb-data) to serve the page; the camera image, the live runner
and the recorder need only the core.
"""

from stereotrack.view.camera_image import CameraImageRenderer
from stereotrack.view.errors import MeshFileError, MissingExtraError
from stereotrack.view.frame import FrameBuilder, ViewFrame
from stereotrack.view.live_run import LiveRun
from stereotrack.view.pinhole import PinholeCamera
from stereotrack.view.recording import CameraRecorder, save_png
from stereotrack.view.replay import ReplayRun
from stereotrack.view.robot_meshes import robot_meshes
from stereotrack.view.serve import open_viewer, serve_live, serve_run
from stereotrack.view.session import ViewerSession
from stereotrack.view.viewer import CellViewer

__all__ = [
    "CameraImageRenderer",
    "CameraRecorder",
    "CellViewer",
    "FrameBuilder",
    "LiveRun",
    "MeshFileError",
    "MissingExtraError",
    "PinholeCamera",
    "ReplayRun",
    "ViewFrame",
    "ViewerSession",
    "open_viewer",
    "robot_meshes",
    "save_png",
    "serve_live",
    "serve_run",
]
