"""stereotrack: keep a robot-held camera pointed at a moving point.

The stereographic view-direction task (paper, eq 14) with pseudoinverse redundancy resolution
(eq 8), its alternatives, a leader-follower simulator and a KUKA RSI interface.
"""

from stereotrack.controller import ControlStatus, ControlStep, PointingController
from stereotrack.errors import (
    InvalidInputError,
    JointLimitError,
    StereotrackError,
    TargetAtCameraError,
    TaskUndefinedError,
    UnknownNameError,
)
from stereotrack.line_of_sight import LineOfSight, line_of_sight
from stereotrack.robot import KNOWN_ROBOTS, CameraState, Robot, load_robot
from stereotrack.tasks import TASKS, Task, TaskTerms, make_task

__all__ = [
    "KNOWN_ROBOTS",
    "TASKS",
    "CameraState",
    "ControlStatus",
    "ControlStep",
    "InvalidInputError",
    "JointLimitError",
    "LineOfSight",
    "PointingController",
    "Robot",
    "StereotrackError",
    "TargetAtCameraError",
    "Task",
    "TaskTerms",
    "TaskUndefinedError",
    "UnknownNameError",
    "line_of_sight",
    "load_robot",
    "make_task",
]
