"""stereotrack: keep a robot-held camera pointed at a moving point.

The stereographic view-direction task (paper, eq 14) with pseudoinverse redundancy resolution
(eq 8), its alternatives, a leader-follower simulator and a KUKA RSI interface.

The names below are re-exported lazily (PEP 562), so that ``import stereotrack.cli`` (and
``stereotrack --help``) does not pay for numpy and Pinocchio. (The function
``line_of_sight`` is not among them: ``stereotrack.line_of_sight`` is its module.)
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

_EXPORTS: dict[str, str] = {
    "ControlStatus": "stereotrack.controller",
    "ControlStep": "stereotrack.controller",
    "PointingController": "stereotrack.controller",
    "InvalidInputError": "stereotrack.errors",
    "JointLimitError": "stereotrack.errors",
    "StereotrackError": "stereotrack.errors",
    "TargetAtCameraError": "stereotrack.errors",
    "TaskUndefinedError": "stereotrack.errors",
    "UnknownNameError": "stereotrack.errors",
    "LineOfSight": "stereotrack.line_of_sight",
    "KNOWN_ROBOTS": "stereotrack.robot",
    "CameraState": "stereotrack.robot",
    "Robot": "stereotrack.robot",
    "load_robot": "stereotrack.robot",
    "TASKS": "stereotrack.tasks",
    "Task": "stereotrack.tasks",
    "TaskTerms": "stereotrack.tasks",
    "make_task": "stereotrack.tasks",
}

__all__ = [
    "CameraState",
    "ControlStatus",
    "ControlStep",
    "InvalidInputError",
    "JointLimitError",
    "KNOWN_ROBOTS",
    "LineOfSight",
    "PointingController",
    "Robot",
    "StereotrackError",
    "TASKS",
    "TargetAtCameraError",
    "Task",
    "TaskTerms",
    "TaskUndefinedError",
    "UnknownNameError",
    "load_robot",
    "make_task",
]

if TYPE_CHECKING:
    from stereotrack.controller import ControlStatus, ControlStep, PointingController
    from stereotrack.errors import (
        InvalidInputError,
        JointLimitError,
        StereotrackError,
        TargetAtCameraError,
        TaskUndefinedError,
        UnknownNameError,
    )
    from stereotrack.line_of_sight import LineOfSight
    from stereotrack.robot import KNOWN_ROBOTS, CameraState, Robot, load_robot
    from stereotrack.tasks import TASKS, Task, TaskTerms, make_task


def __getattr__(name: str) -> Any:
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module 'stereotrack' has no attribute {name!r}")
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(list(globals()) + __all__)
