"""The pseudoinverse redundancy-resolution pointing controller (paper, eq 8).

    q_dot = J+ (-Kp Psi - P) + (I - J+ Jt) F,     P = (dPsi/dp) p_dot,  F = -sum grad U_i  (eq 8)

(optionally with secondary velocity tasks between the two, :mod:`stereotrack.secondary`),

followed by two limits, applied every cycle of period T:

1. Joint range. A joint whose increment would take it past its range (less ``joint_margin_rad``)
   is held at the boundary and removed from the solution; the task is solved again with the
   remaining joints (the saturation-in-the-null-space idea). The task keeps its priority as long
   as the remaining joints can achieve it. A joint already inside the margin may only move
   back toward the middle.
2. Joint speed. If any |q_dot_i| exceeds its limit (the robot's, times ``speed_limit_fraction``)
   the whole vector is scaled down (direction kept), so the task is slowed, not bent.

Safe behaviour where the task is undefined: with the target at the camera or a parametrization
evaluated at its singular point, the controller holds still (q_dot = 0) and says why in
``ControlStep.status``; a control loop never sees an exception or a NaN from these. Bad input at
the boundary (wrong shape, NaN, joints out of range) raises the package's errors.
"""

from __future__ import annotations

from collections.abc import Sequence
from enum import StrEnum
from typing import NamedTuple

import numpy as np

from stereotrack.errors import InvalidInputError, StereotrackError, TargetAtCameraError
from stereotrack.line_of_sight import LineOfSight, line_of_sight
from stereotrack.objectives.base import NullSpaceObjective
from stereotrack.pseudoinverse import weighted_pseudoinverse
from stereotrack.robot import Robot
from stereotrack.secondary import SecondaryTask, secondary_terms, solve_secondary
from stereotrack.tasks.base import Task, pointing_angle_rad
from stereotrack.validation import finite_vector

__all__ = ["HELD_STATUSES", "ControlStatus", "ControlStep", "PointingController",
           "validated_step_inputs"]


class ControlStatus(StrEnum):
    OK = "ok"
    DAMPED = "damped"
    """Jt near singular: damping engaged."""
    TARGET_AT_CAMERA = "target_at_camera"
    """No line of sight: held still."""
    TASK_UNDEFINED = "task_undefined"
    """The parametrization is undefined here: held still."""
    OBSTACLE_UNKNOWN = "obstacle_unknown"
    """A moving obstacle's position (the leader's joints) is missing or invalid: held still
    (the collision-avoiding controller only)."""


HELD_STATUSES = (ControlStatus.TARGET_AT_CAMERA, ControlStatus.TASK_UNDEFINED,
                 ControlStatus.OBSTACLE_UNKNOWN)
"""The statuses of a cycle in which the controller held the robot still."""


class ControlStep(NamedTuple):
    """One cycle's result."""

    q_dot_rad_s: np.ndarray
    """Commanded joint speeds after both limits, (n,)."""
    q_next_rad: np.ndarray
    """q + q_dot T: the next joint position command, (n,)."""
    error: np.ndarray
    """Psi at q (empty when undefined)."""
    angle_error_rad: float
    """Angle between view axis and line of sight (nan without a line of sight)."""
    distance_m: float
    """Camera-target distance."""
    status: ControlStatus
    speed_scale: float
    """Factor (<= 1) applied by the speed limit."""
    joints_at_limit: int
    """How many joints were held at their range boundary."""


def validated_step_inputs(
    robot: Robot,
    q_rad: np.ndarray | Sequence[float],
    p_world_m: np.ndarray | Sequence[float],
    p_dot_world_m_s: np.ndarray | Sequence[float] | None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
    """The boundary check of every controller's ``step``: q of shape (n,), finite, in range
    (JointLimitError otherwise); p and p_dot of shape (3,), finite (InvalidInputError)."""
    q = robot.check_joints(np.asarray(q_rad, dtype=float))
    p = finite_vector("p_world_m", p_world_m, 3)
    p_dot = (None if p_dot_world_m_s is None
             else finite_vector("p_dot_world_m_s", p_dot_world_m_s, 3))
    return q, p, p_dot


class PointingController:
    """Eq 8 for one robot and one task, at a fixed control period.

    Args:
        robot: the follower.
        task: the view-direction parametrization.
        gain_per_s: Kp (1/s).
        period_s: the control period T (0.004 for KR C4 RSI, 0.012 for KR C2).
        objectives: null-space costs (gradient projection), lowest priority.
        secondary: velocity tasks solved in the task null space with strict priority (see
            :mod:`stereotrack.secondary`), above the objectives.
        joint_weights: diagonal of W (default all 1); a large weight keeps a joint still.
        damping_max, damping_threshold: variable damping near a singular Jt (see
            :mod:`stereotrack.pseudoinverse`); 0 turns it off.
        speed_limit_fraction: application limit as a fraction of the robot's speed limits.
        joint_margin_rad: keep this far inside the joint range.
    """

    def __init__(
        self,
        robot: Robot,
        task: Task,
        *,
        gain_per_s: float = 2.0,
        period_s: float = 0.012,
        objectives: Sequence[NullSpaceObjective] = (),
        secondary: Sequence[SecondaryTask] = (),
        joint_weights: np.ndarray | Sequence[float] | None = None,
        damping_max: float = 0.05,
        damping_threshold: float = 0.01,
        speed_limit_fraction: float = 1.0,
        joint_margin_rad: float = 0.0,
    ) -> None:
        n = robot.n_joints
        for name, value, lo in (("gain_per_s", gain_per_s, 0.0), ("period_s", period_s, 0.0)):
            if not (np.isfinite(value) and value > lo):
                raise InvalidInputError(name, "a finite value > 0", f"{value}")
        if not (0.0 < speed_limit_fraction <= 1.0):
            raise InvalidInputError("speed_limit_fraction", "a value in (0, 1]",
                                    f"{speed_limit_fraction}")
        half_range = 0.5 * (robot.upper_rad - robot.lower_rad)
        if not (0.0 <= joint_margin_rad < float(half_range.min())):
            raise InvalidInputError("joint_margin_rad", "0 <= margin < half the smallest range",
                                    f"{joint_margin_rad}")
        for name, value in (("damping_max", damping_max), ("damping_threshold", damping_threshold)):
            if not (np.isfinite(value) and value >= 0):
                raise InvalidInputError(name, "a finite value >= 0", f"{value}")
        w = (np.ones(n) if joint_weights is None
             else finite_vector("joint_weights", joint_weights, n))
        if not np.all(w > 0):
            raise InvalidInputError("joint_weights", "positive weights", f"{w.tolist()}")
        self.robot = robot
        self.task = task
        self.gain_per_s = float(gain_per_s)
        self.period_s = float(period_s)
        self.objectives = tuple(objectives)
        self.secondary = tuple(secondary)
        self.joint_weights = w
        self.damping_max = float(damping_max)
        self.damping_threshold = float(damping_threshold)
        self.speed_limit_rad_s = robot.speed_limit_rad_s * speed_limit_fraction
        self.joint_margin_rad = float(joint_margin_rad)
        self._sqrt_w_inv = 1.0 / np.sqrt(w)
        self._lower = robot.lower_rad + joint_margin_rad
        self._upper = robot.upper_rad - joint_margin_rad

    # -- boundary ------------------------------------------------------------------------------
    def step(
        self,
        q_rad: np.ndarray | Sequence[float],
        p_world_m: np.ndarray | Sequence[float],
        p_dot_world_m_s: np.ndarray | Sequence[float] | None = None,
    ) -> ControlStep:
        """One control cycle from the measured q and the target (validated)."""
        return self.step_unchecked(*validated_step_inputs(self.robot, q_rad, p_world_m,
                                                          p_dot_world_m_s))

    # -- hot path ------------------------------------------------------------------------------
    def step_unchecked(
        self, q: np.ndarray, p: np.ndarray, p_dot: np.ndarray | None
    ) -> ControlStep:
        """:meth:`step` without input validation (q in range, finite arrays of the right shape)."""
        n = q.shape[0]
        try:
            los = line_of_sight(self.robot.camera_state(q), p)
        except TargetAtCameraError as exc:
            return self.hold_step(q, ControlStatus.TARGET_AT_CAMERA, float(exc.distance_m))
        try:
            terms = self.task.evaluate(los)
        except StereotrackError:
            return self.hold_step(q, ControlStatus.TASK_UNDEFINED, los.distance_m, los)
        r = -self.gain_per_s * terms.error
        if p_dot is not None:
            r = r - terms.target_jacobian @ p_dot
        F = self._null_space_force(q, los)
        J2, v2 = secondary_terms(self.secondary, q, los) if self.secondary else (None, None)
        Jt = terms.jacobian
        T = self.period_s
        lo = np.minimum((self._lower - q) / T, 0.0)
        hi = np.maximum((self._upper - q) / T, 0.0)
        sqrt_w_inv = self._sqrt_w_inv.copy()
        q_dot_fixed = np.zeros(n)
        damped = False
        for _ in range(n + 1):  # each pass holds one more joint at its range boundary
            pi = weighted_pseudoinverse(Jt, sqrt_w_inv, damping_max=self.damping_max,
                                        damping_threshold=self.damping_threshold)
            damped = pi.damping > 0.0
            q_dot = q_dot_fixed + pi.J_pinv @ (r - Jt @ q_dot_fixed)
            N = pi.projector
            if J2 is not None:
                dq2, N = solve_secondary(J2, v2, N, q_dot)
                q_dot += dq2
            if F is not None:
                q_dot += N @ F
            free = sqrt_w_inv > 0.0
            over = np.where(free, np.maximum(q_dot - hi, lo - q_dot), 0.0)
            worst = int(np.argmax(over))
            if over[worst] <= 1e-12:
                break
            sqrt_w_inv[worst] = 0.0
            q_dot_fixed[worst] = hi[worst] if q_dot[worst] > hi[worst] else lo[worst]
        else:  # every joint held: stay within the range
            q_dot = np.clip(q_dot, lo, hi)
        ratio = float(np.max(np.abs(q_dot) / self.speed_limit_rad_s))
        scale = 1.0 / ratio if ratio > 1.0 else 1.0
        if scale < 1.0:
            q_dot = q_dot * scale
        status = ControlStatus.DAMPED if damped else ControlStatus.OK
        return ControlStep(q_dot, q + q_dot * T, terms.error, pointing_angle_rad(los),
                           los.distance_m, status, scale, int(n - np.count_nonzero(sqrt_w_inv)))

    def _null_space_force(self, q: np.ndarray, los: LineOfSight) -> np.ndarray | None:
        if not self.objectives:
            return None
        F = np.zeros(q.shape[0])
        for objective in self.objectives:
            F -= objective.gradient(q, los)
        return F

    def hold_step(
        self, q: np.ndarray, status: ControlStatus, distance_m: float,
        los: LineOfSight | None = None,
    ) -> ControlStep:
        """The step that holds the robot still at q, with ``status`` (one of HELD_STATUSES)."""
        angle = pointing_angle_rad(los) if los is not None else float("nan")
        return ControlStep(np.zeros(q.shape[0]), q.copy(), np.empty(0), angle, distance_m,
                           status, 1.0, 0)
