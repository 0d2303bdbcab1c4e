"""View-direction task parametrizations (paper, Section III)."""

from stereotrack.tasks.base import Task, TaskTerms, camera_frame_terms, pointing_angle_rad
from stereotrack.tasks.direction import DirectionTask
from stereotrack.tasks.orthographic import OrthographicTask
from stereotrack.tasks.pan_tilt import PanTiltTask
from stereotrack.tasks.perspective import PerspectiveTask
from stereotrack.tasks.registry import TASKS, make_task
from stereotrack.tasks.stereographic import StereographicTask
from stereotrack.tasks.stereographic_factored import StereographicFactoredTask
from stereotrack.tasks.stereographic_world import StereographicWorldTask
from stereotrack.tasks.surface_normal import SurfaceNormalTask

__all__ = [
    "TASKS",
    "DirectionTask",
    "OrthographicTask",
    "PanTiltTask",
    "PerspectiveTask",
    "StereographicFactoredTask",
    "StereographicTask",
    "StereographicWorldTask",
    "SurfaceNormalTask",
    "Task",
    "TaskTerms",
    "camera_frame_terms",
    "make_task",
    "pointing_angle_rad",
]
