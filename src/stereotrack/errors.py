"""The package's exceptions: one base class, subclasses that carry the offending values.

Every error a user can cause (bad shapes, non-finite numbers, joints out of range, an unknown
robot or task, a target at the camera) is a :class:`StereotrackError`, so that a control loop
or the command-line tool can catch exactly the package's own errors and nothing else.
"""

from __future__ import annotations

__all__ = [
    "Interrupted",
    "InvalidInputError",
    "JointLimitError",
    "PlacementRegionError",
    "SchedulerUnreachableError",
    "StereotrackError",
    "TargetAtCameraError",
    "TaskUndefinedError",
    "UnknownNameError",
    "WorkspaceUnreachableError",
]


class StereotrackError(Exception):
    """Base class of every error raised by stereotrack."""


class Interrupted(KeyboardInterrupt):
    """A stop signal (SIGINT, SIGTERM) ended the command at once (:mod:`stereotrack.stopping`).

    A KeyboardInterrupt, not a :class:`StereotrackError`: nothing that catches the package's
    errors (or ``Exception``) swallows it on its way to the command line.

    Attributes:
        signum: the signal's number.
    """

    def __init__(self, signum: int) -> None:
        super().__init__(signum)
        self.signum = signum


class InvalidInputError(StereotrackError, ValueError):
    """An argument has the wrong shape, type or a non-finite value.

    Attributes:
        name: the argument's name.
        expected: what was expected, in words.
        got: what came, in words.
    """

    def __init__(self, name: str, expected: str, got: str) -> None:
        super().__init__(f"{name}: expected {expected}, got {got}")
        self.name = name
        self.expected = expected
        self.got = got


class UnknownNameError(StereotrackError, KeyError):
    """A robot, task, frame or scenario name that is not known.

    Attributes:
        kind: what was looked up ("task", "robot", "frame", ...).
        name: the name given.
        known: the names that exist.
    """

    def __init__(self, kind: str, name: str, known: list[str]) -> None:
        super().__init__(f"unknown {kind} {name!r}; known: {', '.join(known)}")
        self.kind = kind
        self.name = name
        self.known = list(known)

    def __str__(self) -> str:  # KeyError would quote the message
        return str(self.args[0])


class JointLimitError(StereotrackError, ValueError):
    """A joint position outside the robot's range.

    Attributes:
        index: the joint's index (0-based).
        value_rad: the position given.
        lower_rad, upper_rad: the range.
    """

    def __init__(self, index: int, value_rad: float, lower_rad: float, upper_rad: float) -> None:
        import math

        super().__init__(
            f"joint A{index + 1}: expected a position in "
            f"[{math.degrees(lower_rad):.3f}, {math.degrees(upper_rad):.3f}] deg, "
            f"got {math.degrees(value_rad):.3f} deg"
        )
        self.index = index
        self.value_rad = value_rad
        self.lower_rad = lower_rad
        self.upper_rad = upper_rad


class TargetAtCameraError(StereotrackError, ValueError):
    """The target is (numerically) at the camera centre: no line of sight exists.

    Attributes:
        distance_m: the camera-target distance found.
        min_distance_m: the smallest distance accepted.
    """

    def __init__(self, distance_m: float, min_distance_m: float) -> None:
        super().__init__(
            f"target at the camera: expected a camera-target distance of at least "
            f"{min_distance_m:g} m, got {distance_m:g} m"
        )
        self.distance_m = distance_m
        self.min_distance_m = min_distance_m


class TaskUndefinedError(StereotrackError, ValueError):
    """A task parametrization evaluated where it is not defined.

    Attributes:
        task: the task's name.
        reason: where it is undefined, in words.
    """

    def __init__(self, task: str, reason: str) -> None:
        super().__init__(f"task {task!r} is undefined here: {reason}")
        self.task = task
        self.reason = reason


class PlacementRegionError(StereotrackError, ValueError):
    """Every candidate placement of a layout study stands in a wall or a fixed object.

    Attributes:
        region: the region searched, in words.
        objects: the objects that blocked the candidates, by name (most often first).
    """

    def __init__(self, region: str, objects: list[str]) -> None:
        super().__init__(f"placement region: expected room for the follower's base, got every "
                         f"candidate in {region} inside a wall or fixed object "
                         f"({', '.join(objects)})")
        self.region = region
        self.objects = list(objects)


class WorkspaceUnreachableError(StereotrackError, ValueError):
    """The leader cannot bring its tool to points of the workspace box.

    Attributes:
        points_m: the points it could not reach (world, m).
        misses_m: how far its tool stayed from each of them (m).
    """

    def __init__(self, points_m: list[tuple[float, float, float]], misses_m: list[float]) -> None:
        worst = max(range(len(misses_m)), key=misses_m.__getitem__)
        p = ", ".join(f"{v:.3f}" for v in points_m[worst])
        super().__init__(f"leader workspace: expected the box within the leader's "
                         f"reach, got {len(points_m)} point(s) out of it (the worst "
                         f"({p}) m, missed by {misses_m[worst]:.3f} m)")
        self.points_m = list(points_m)
        self.misses_m = list(misses_m)


class SchedulerUnreachableError(StereotrackError, ConnectionError):
    """No Dask scheduler answered at the address given.

    Attributes:
        address: the address tried.
        timeout_s: how long it was tried.
    """

    def __init__(self, address: str, timeout_s: float, reason: str) -> None:
        super().__init__(f"scheduler: expected a Dask scheduler at {address}, got no answer "
                         f"within {timeout_s:g} s ({reason})")
        self.address = address
        self.timeout_s = timeout_s
