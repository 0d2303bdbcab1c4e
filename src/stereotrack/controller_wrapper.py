"""The base of controllers that wrap a :class:`~stereotrack.controller.PointingController`.

A wrapper (collision avoidance, stall recovery) keeps the wrapped controller's interface, so
that code written for a PointingController (``run_follower``, the RSI session) takes it as it is:
the settings are the wrapped controller's, ``step`` validates with the same boundary check, and
each wrapper implements ``step_unchecked``.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Sequence

import numpy as np

from stereotrack.controller import ControlStep, PointingController, validated_step_inputs
from stereotrack.robot import Robot
from stereotrack.tasks.base import Task

__all__ = ["ControllerWrapper"]


class ControllerWrapper(ABC):
    """A controller around ``self.inner`` (set by the subclass), with the same interface."""

    inner: PointingController

    @property
    def robot(self) -> Robot:
        return self.inner.robot

    @property
    def task(self) -> Task:
        return self.inner.task

    @property
    def period_s(self) -> float:
        return self.inner.period_s

    @property
    def gain_per_s(self) -> float:
        return self.inner.gain_per_s

    @property
    def objectives(self) -> tuple:
        return self.inner.objectives

    @property
    def joint_weights(self) -> np.ndarray:
        return self.inner.joint_weights

    @property
    def speed_limit_rad_s(self) -> np.ndarray:
        return self.inner.speed_limit_rad_s

    def step(
        self,
        q_rad: np.ndarray | Sequence[float],
        p_world_m: np.ndarray | Sequence[float],
        p_dot_world_m_s: np.ndarray | Sequence[float] | None = None,
    ) -> ControlStep:
        """One control cycle from the measured q and the target (validated as the controller)."""
        return self.step_unchecked(*validated_step_inputs(self.robot, q_rad, p_world_m,
                                                          p_dot_world_m_s))

    @abstractmethod
    def step_unchecked(self, q: np.ndarray, p: np.ndarray, p_dot: np.ndarray | None
                       ) -> ControlStep:
        """:meth:`step` without input validation."""
