"""The pointing controller's compiled twin: same arguments, same results, a fraction of the cost.

:class:`FastPointingController` wraps a :class:`~stereotrack.controller.PointingController`
(the readable numpy-on-Pinocchio reference, kept as the specification) and runs its cycle in
one compiled kernel (:mod:`stereotrack.fast.cycle`) with its own forward kinematics:

* :meth:`~FastPointingController.step` validates like the reference and returns a ControlStep;
* :meth:`~FastPointingController.step_unchecked` skips the validation;
* :meth:`~FastPointingController.step_into` writes the joint speeds into a caller's array and
  returns the status code, allocating nothing: the real-time path.

Settings are read once, at construction; build a new controller to change them. Objectives
other than JointCentring, StandOffBand and RollLock (a UserGradient: Python code every cycle),
or a robot the compiled kinematics cannot represent, make every call use the reference (then
``compiled`` is False). One controller is not for concurrent use from several threads: it owns
one scratch array.
"""

from __future__ import annotations

import logging
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from stereotrack.controller import (
    ControlStatus,
    ControlStep,
    PointingController,
    validated_step_inputs,
)
from stereotrack.errors import InvalidInputError
from stereotrack.fast.compile_cache import warm
from stereotrack.fast.cycle import control_cycle
from stereotrack.fast.layout import pack_params, supports_fast
from stereotrack.fast.workspace import (
    OUT_ANGLE,
    OUT_AT_LIMIT,
    OUT_DISTANCE,
    OUT_ERROR,
    OUT_M,
    OUT_SCALE,
    OUT_STATUS,
    work_shape,
)
from stereotrack.robot import Robot
from stereotrack.tasks.base import Task

__all__ = ["STATUSES", "FastPointingController"]

logger = logging.getLogger(__name__)

STATUSES: tuple[ControlStatus, ...] = tuple(ControlStatus)
"""ControlStatus by code: STATUSES[step_into(...)]."""


def _bound_step_into(
    params: np.ndarray, work: np.ndarray, zero3: np.ndarray
) -> Callable[[np.ndarray, np.ndarray, np.ndarray | None, np.ndarray], int]:
    def step_into(
        q: np.ndarray, p: np.ndarray, p_dot: np.ndarray | None, out_q_dot: np.ndarray
    ) -> int:
        return control_cycle(params, work, q, p, zero3 if p_dot is None else p_dot, out_q_dot)

    return step_into


class FastPointingController:
    """Eq 8 for one robot and one task, compiled. Arguments: those of PointingController."""

    def __init__(self, robot: Robot, task: Task, **settings: Any) -> None:
        self._setup(PointingController(robot, task, **settings))

    @classmethod
    def from_reference(cls, controller: PointingController) -> FastPointingController:
        """The compiled twin of an existing reference controller (its settings as they are now)."""
        self = cls.__new__(cls)
        self._setup(controller)
        return self

    def _setup(self, reference: PointingController) -> None:
        self.reference = reference
        n = reference.robot.n_joints
        self.n_joints = n
        self.params: np.ndarray | None = None
        self.fallback_reason: str | None = None
        """Why the reference runs the cycle (None: the compiled kernel does)."""
        if supports_fast(reference):
            try:
                self.params = pack_params(reference)
            except InvalidInputError as exc:
                self.fallback_reason = str(exc)
                logger.info("fast path unavailable, using the reference: %s", exc)
        else:
            self.fallback_reason = ("the task, an objective or a secondary task is not "
                                    "compiled")
        self.work = np.zeros(work_shape(n))
        self.outputs = self.work[0]
        """The last cycle's scalar outputs (stereotrack.fast.workspace.OUT_*), a view."""
        self._zero3 = np.zeros(3)
        if self.params is not None:
            q = np.ascontiguousarray(0.5 * (reference.robot.lower_rad + reference.robot.upper_rad))
            warm(control_cycle, (self.params, self.work, q, np.array([2.0, 0.5, 1.0]),
                                 self._zero3, np.zeros(n)), "fast control cycle")
            self.step_into = _bound_step_into(self.params, self.work, self._zero3)

    # -- the reference's settings ------------------------------------------------------------
    @property
    def compiled(self) -> bool:
        """True when the compiled kernel runs the cycle (else: the reference does)."""
        return self.params is not None

    @property
    def robot(self) -> Robot:
        return self.reference.robot

    @property
    def task(self) -> Task:
        return self.reference.task

    @property
    def period_s(self) -> float:
        return self.reference.period_s

    def __getattr__(self, name: str) -> Any:
        """Every other setting (gain_per_s, objectives, ...) is the reference's."""
        if name == "reference":
            raise AttributeError(name)
        return getattr(self.reference, name)

    # -- boundary ------------------------------------------------------------------------------
    def step(
        self,
        q_rad: np.ndarray | Sequence[float],
        p_world_m: np.ndarray | Sequence[float],
        p_dot_world_m_s: np.ndarray | Sequence[float] | None = None,
    ) -> ControlStep:
        """One control cycle from the measured q and the target (validated as the reference)."""
        return self.step_unchecked(*validated_step_inputs(self.reference.robot, q_rad, p_world_m,
                                                          p_dot_world_m_s))

    # -- hot path ------------------------------------------------------------------------------
    def step_unchecked(
        self, q: np.ndarray, p: np.ndarray, p_dot: np.ndarray | None
    ) -> ControlStep:
        """:meth:`step` without validation (q in range, finite arrays of the right shape)."""
        if self.params is None:
            return self.reference.step_unchecked(q, p, p_dot)
        q = np.ascontiguousarray(q, dtype=np.float64)
        q_dot = np.empty(self.n_joints)
        code = control_cycle(self.params, self.work, q, np.ascontiguousarray(p, dtype=np.float64),
                             self._zero3 if p_dot is None
                             else np.ascontiguousarray(p_dot, dtype=np.float64), q_dot)
        w = self.outputs
        m = int(w[OUT_M])
        return ControlStep(q_dot, q + q_dot * self.reference.period_s,
                           w[OUT_ERROR:OUT_ERROR + m].copy(), float(w[OUT_ANGLE]),
                           float(w[OUT_DISTANCE]), STATUSES[code], float(w[OUT_SCALE]),
                           int(w[OUT_AT_LIMIT]))

    def step_into(
        self, q: np.ndarray, p: np.ndarray, p_dot: np.ndarray | None, out_q_dot: np.ndarray
    ) -> int:
        """Write the joint speeds into ``out_q_dot`` (n,); return the status code (STATUSES).

        All arrays float64 and C-contiguous (q (n,), p (3,), p_dot (3,) or None), unvalidated.
        The other results are in :attr:`outputs`. Allocates nothing. (For a compiled controller
        the instance's ``step_into`` is a closure over the kernel and its arrays: the same call
        without the attribute look-ups.)
        """
        if self.params is None:
            return self._reference_into(q, p, p_dot, out_q_dot)
        return control_cycle(self.params, self.work, q, p,
                             self._zero3 if p_dot is None else p_dot, out_q_dot)

    def _reference_into(
        self, q: np.ndarray, p: np.ndarray, p_dot: np.ndarray | None, out_q_dot: np.ndarray
    ) -> int:
        step = self.reference.step_unchecked(q, p, p_dot)
        out_q_dot[:] = step.q_dot_rad_s
        code = STATUSES.index(step.status)
        o = self.outputs
        o[OUT_STATUS] = code
        o[OUT_ANGLE] = step.angle_error_rad
        o[OUT_DISTANCE] = step.distance_m
        o[OUT_SCALE] = step.speed_scale
        o[OUT_AT_LIMIT] = step.joints_at_limit
        o[OUT_M] = step.error.size
        o[OUT_ERROR:OUT_ERROR + step.error.size] = step.error
        return code
