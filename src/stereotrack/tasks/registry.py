"""The task parametrizations by name."""

from __future__ import annotations

from stereotrack.errors import UnknownNameError
from stereotrack.tasks.base import Task
from stereotrack.tasks.direction import DirectionTask
from stereotrack.tasks.orthographic import OrthographicTask
from stereotrack.tasks.pan_tilt import PanTiltTask
from stereotrack.tasks.perspective import PerspectiveTask
from stereotrack.tasks.stereographic import StereographicTask
from stereotrack.tasks.stereographic_factored import StereographicFactoredTask
from stereotrack.tasks.stereographic_world import StereographicWorldTask

__all__ = ["TASKS", "make_task"]

TASKS: dict[str, type[Task]] = {
    cls.name: cls
    for cls in (
        StereographicTask,
        StereographicFactoredTask,
        StereographicWorldTask,
        PerspectiveTask,
        PanTiltTask,
        OrthographicTask,
        DirectionTask,
    )
}


def make_task(name: str) -> Task:
    """A task by its name (see TASKS); raises UnknownNameError."""
    try:
        return TASKS[name]()
    except KeyError:
        raise UnknownNameError("task", name, list(TASKS)) from None
