"""The safety layer every joint command passes through before it goes on the wire.

Per cycle of period T, with the last command q_k and the last step s_k = q_k - q_(k-1), the next
step s = q_(k+1) - q_k is clipped, joint by joint, to the intersection of

    |s| <= v_max T - max(eps, eps_a)          (speed: robot limit, or a tighter application one)
    |s - s_k| <= a_max T^2 - 2 eps            (acceleration)
    s <= b(d_up),  -s <= b(d_down),   b(d) = sqrt(delta^2 + 2 delta d) - delta,  delta = a_max T^2

where d_up, d_down are the distances from q_k to the nearer of the joint range (less a margin)
and the robot's correction window (AXISCORR, relative to the start position, less a margin), and
eps is the wire resolution (the rounding of the sent value must not push a step past a limit),
eps_a the unit of the robot's own rounding of what it applies (0.01 deg: the step it takes from
two rounded totals is up to eps_a off the command's; :func:`wire_quantum_rad`). eps_a is kept
off the speed bound only, the robot's: a step change may differ by up to 2 eps_a from the
command's, which a_max (the application's, a fraction of the robot's: 5 v_max per second against
the controller's higher limit) absorbs; at a 4 ms cycle a_max T^2 is itself about one 0.01 deg
unit.
b(d) is the largest step from which the joint can still stop within d decelerating at a_max:
s + s^2 / (2 delta) <= d. It is <= d, and if s_k <= b(d_k) then s_k - delta <= b(d_k - s_k), so
the intersection is never empty: a joint brakes smoothly to a stop at the boundary instead of
hitting it. A desired command that is not finite is replaced by "hold" (s = 0, braking as
needed). The layer reports what it clipped (:class:`Clamp`) and never returns a command outside
these bounds, whatever it is given.

T is the robot's cycle: a robot measured to cycle faster than the configured period gets the
bounds for its own cycle (:meth:`SafetyLayer.set_period`, :mod:`stereotrack.rsi.pc.robot_period`),
so that v_max and a_max hold in its time; a step larger than the new bound is cut to it at once
(speed first, the one cycle's deceleration unbounded).

Units: radians, the robot's joint order.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass, replace
from enum import IntFlag
from typing import NamedTuple

import numpy as np

from stereotrack.errors import InvalidInputError
from stereotrack.robot import Robot

__all__ = ["Clamp", "Proposal", "SafetyLayer", "SafetyLimits", "SafetyResult", "wire_quantum_rad"]

DEFAULT_ACCEL_PER_S = 5.0
"""Default acceleration bound as a multiple of the speed limit (full speed in 0.2 s): the
KR 16-2's acceleration limits are not published."""


class Clamp(IntFlag):
    """What the safety layer changed in one command."""

    NONE = 0
    NON_FINITE = 1
    """The desired command was not finite: held."""
    STEP = 2
    """Per-cycle step (speed) limit."""
    ACCEL = 4
    """Change of step (acceleration) limit."""
    RANGE = 8
    """Braking before the joint range (with margin)."""
    WINDOW = 16
    """Braking before the correction window (AXISCORR, with margin)."""
    JUMP = 32
    """The robot's measured axes were farther from the command than it could have lagged (its
    RSI began anew, or it did not follow): the command was re-seeded at the measured position
    (:mod:`stereotrack.rsi.pc.restart`)."""


class Proposal(NamedTuple):
    """A clamped command not yet taken (plain floats; :meth:`SafetyLayer.accept`)."""

    q_command_rad: list[float]
    step_rad: list[float]
    clamped: Clamp
    clamped_joints: int


class SafetyResult(NamedTuple):
    q_command_rad: np.ndarray
    """The command to send."""
    step_rad: np.ndarray
    """q_command - previous command."""
    clamped: Clamp
    clamped_joints: int
    """Bit i set: joint i was clipped."""


def _positive(name: str, a: np.ndarray, n: int) -> np.ndarray:
    a = np.broadcast_to(np.asarray(a, dtype=float), (n,)).copy()
    if not np.all(np.isfinite(a) & (a > 0)):
        raise InvalidInputError(name, "finite values > 0", f"{a.tolist()}")
    return a


@dataclass(frozen=True)
class SafetyLimits:
    """Per-cycle bounds (radians); build with :meth:`for_robot`."""

    period_s: float
    step_max_rad: np.ndarray
    step_change_max_rad: np.ndarray
    lower_rad: np.ndarray
    """Joint range less the margin."""
    upper_rad: np.ndarray
    window_lower_rad: np.ndarray
    """Correction window relative to the start position, less the margin (<= 0)."""
    window_upper_rad: np.ndarray
    speed_rad_s: np.ndarray
    """v_max (the application's, the tighter)."""
    accel_rad_s2: np.ndarray
    quantum_rad: float
    """The wire resolution eps."""
    applied_quantum_rad: float = 0.0
    """eps_a: the unit of the robot's rounding of what it applies (0: none)."""

    def for_period(self, period_s: float) -> SafetyLimits:
        """The same speed and acceleration bounds for another cycle T' (steps v_max T' - eps,
        step changes a_max T'^2 - 2 eps).

        Raises:
            InvalidInputError: T' not finite and > 0, or so short that a step is below the
                wire resolution.
        """
        return _scaled(self, period_s)

    @classmethod
    def for_robot(
        cls,
        robot: Robot,
        period_s: float,
        *,
        speed_fraction: float = 1.0,
        application_speed_rad_s: np.ndarray | None = None,
        accel_rad_s2: np.ndarray | float | None = None,
        joint_margin_rad: float = math.radians(2.0),
        window_rad: float = math.radians(90.0),
        window_margin_rad: float = math.radians(0.5),
        quantum_rad: float = math.radians(1e-4),
        applied_quantum_rad: float = 0.0,
    ) -> SafetyLimits:
        """Limits from the robot's model and the application's choices.

        Args:
            period_s: the RSI cycle T.
            speed_fraction: application speed limit as a fraction of the robot's, in (0, 1].
            application_speed_rad_s: an optional per-joint application limit (the tighter wins).
            accel_rad_s2: acceleration bound per joint (default DEFAULT_ACCEL_PER_S * v_max).
            joint_margin_rad: stay this far inside the joint range.
            window_rad: the robot's AXISCORR half-width (ROS context: 90 deg).
            window_margin_rad: stay this far inside the window.
            quantum_rad: resolution of the sent value (10^-decimals degrees).
            applied_quantum_rad: the unit of the robot's rounding of what it applies
                (:func:`wire_quantum_rad`; 0: it applies what it receives).
        """
        n = robot.n_joints
        if not (math.isfinite(period_s) and period_s > 0):
            raise InvalidInputError("period_s", "a finite value > 0", f"{period_s}")
        if not (0.0 < speed_fraction <= 1.0):
            raise InvalidInputError("speed_fraction", "a value in (0, 1]", f"{speed_fraction}")
        v = robot.speed_limit_rad_s * speed_fraction
        if application_speed_rad_s is not None:
            v = np.minimum(v, _positive("application_speed_rad_s", application_speed_rad_s, n))
        a = (DEFAULT_ACCEL_PER_S * robot.speed_limit_rad_s if accel_rad_s2 is None
             else _positive("accel_rad_s2", accel_rad_s2, n))
        half = 0.5 * (robot.upper_rad - robot.lower_rad)
        if not (0.0 <= joint_margin_rad < float(half.min())):
            raise InvalidInputError("joint_margin_rad", "0 <= margin < half the smallest range",
                                    f"{joint_margin_rad}")
        if not (0.0 <= window_margin_rad < window_rad):
            raise InvalidInputError("window", "0 <= margin < half-width", f"{window_margin_rad}"
                                    f", {window_rad}")
        w = np.full(n, window_rad - window_margin_rad)
        if not (math.isfinite(applied_quantum_rad) and applied_quantum_rad >= 0.0):
            raise InvalidInputError("applied_quantum_rad", "a finite value >= 0",
                                    f"{applied_quantum_rad}")
        unscaled = cls(float(period_s), v, a, robot.lower_rad + joint_margin_rad,
                       robot.upper_rad - joint_margin_rad, -w, w, v, a, float(quantum_rad),
                       float(applied_quantum_rad))
        return _scaled(unscaled, period_s)


def wire_quantum_rad(decimals: int, apply_decimals: int | None) -> float:
    """eps_a of the module docstring: the coarser of the sent value's resolution (10^-decimals
    deg) and the robot's own rounding of what it applies (10^-apply_decimals deg; None: it
    applies what it receives). The step the robot takes from two rounded totals differs from
    the command's by up to this (a robot applying 0.01 deg: a step bounded to v_max T -
    0.0001 deg became up to v_max T + 0.006 deg, beyond its speed)."""
    d = decimals if apply_decimals is None else min(decimals, apply_decimals)
    return math.radians(10.0 ** -d)


def _scaled(limits: SafetyLimits, period_s: float) -> SafetyLimits:
    if not (math.isfinite(period_s) and period_s > 0):
        raise InvalidInputError("period_s", "a finite value > 0", f"{period_s}")
    q = limits.quantum_rad
    step = limits.speed_rad_s * period_s - max(q, limits.applied_quantum_rad)
    change = limits.accel_rad_s2 * period_s**2 - 2.0 * q
    if not (np.all(step > 0) and np.all(change > 0)):
        raise InvalidInputError("limits", "steps larger than the wire resolution",
                                f"period {period_s} s: step {step.tolist()}, change "
                                f"{change.tolist()}")
    return replace(limits, period_s=float(period_s), step_max_rad=step,
                   step_change_max_rad=change)


class SafetyLayer:
    """Clamps commands one cycle at a time (module docstring); keeps the last command and step.

    Args:
        limits: the bounds.
        q_start_rad: the robot's start position (the first command; the window's centre).
        history: how many past commands :meth:`rollback` can return to.
    """

    def __init__(self, limits: SafetyLimits, q_start_rad: np.ndarray, history: int = 16) -> None:
        q = np.array(q_start_rad, dtype=float)
        if q.shape != limits.step_max_rad.shape or not np.all(np.isfinite(q)):  # boundary
            raise InvalidInputError("q_start_rad", f"{limits.step_max_rad.shape[0]} finite values",
                                    f"{q.tolist()}")
        self.limits = limits
        self.q_start_rad = q
        self._q: list[float] = q.tolist()
        self._s: list[float] = [0.0] * q.shape[0]
        self._history: deque[list[float]] = deque([self._q], maxlen=history + 1)
        win_lo = q + limits.window_lower_rad
        win_hi = q + limits.window_upper_rad
        self._lo_l = np.maximum(limits.lower_rad, win_lo).tolist()
        self._hi_l = np.minimum(limits.upper_rad, win_hi).tolist()
        self._lo_is_window = (win_lo > limits.lower_rad).tolist()
        self._hi_is_window = (win_hi < limits.upper_rad).tolist()
        self._per_cycle(limits)
        self._hi_kind = [Clamp.WINDOW if w else Clamp.RANGE for w in self._hi_is_window]
        self._lo_kind = [Clamp.WINDOW if w else Clamp.RANGE for w in self._lo_is_window]

    def _per_cycle(self, limits: SafetyLimits) -> None:
        self.limits = limits
        self._vmax = limits.step_max_rad.tolist()
        self._delta = limits.step_change_max_rad.tolist()
        # beyond this distance b(d) >= v_max T: no braking bound to compute
        v, dl = limits.step_max_rad, limits.step_change_max_rad
        self._far = (v + v * v / (2.0 * dl) + dl).tolist()

    @property
    def period_s(self) -> float:
        """The cycle the per-cycle bounds are made for."""
        return self.limits.period_s

    def set_period(self, period_s: float) -> None:
        """Bounds for the robot's cycle T' from the next proposal on (module docstring); a
        proposal made before must not be taken. Raises InvalidInputError as
        :meth:`SafetyLimits.for_period`."""
        if period_s != self.limits.period_s:
            self._per_cycle(self.limits.for_period(period_s))

    def apply(self, q_desired_rad: np.ndarray) -> SafetyResult:
        """The clamped next command for a desired one (any values, NaN included)."""
        return self.accept(self._clamp(
            [float(v) for v in np.asarray(q_desired_rad, dtype=float).ravel()]))

    def apply_step(self, step_rad: list[float]) -> SafetyResult:
        """:meth:`apply` for the desired command ``q_command + step`` (plain floats)."""
        return self.accept(self.propose_step(step_rad))

    def propose_step(self, step_rad: list[float]) -> Proposal:
        """The clamped command for ``q_command + step`` without taking it (see :meth:`accept`):
        the state is unchanged until then."""
        return self._clamp([q + s for q, s in zip(self._q, step_rad, strict=False)]
                           if len(step_rad) == len(self._q) else [math.nan])

    def propose_hold(self) -> Proposal:
        """:meth:`hold` without taking it."""
        return self._clamp(self._q)

    def accept(self, proposal: Proposal) -> SafetyResult:
        """Take a proposal made on the current state (by :meth:`propose_step`,
        :meth:`propose_hold`) as the new command. A proposal made before the state changed
        (rollback, robot_held, another accept) must not be taken: it was clamped from
        another command."""
        q_new, s_new, flags, mask = proposal
        self._q = q_new
        self._s = s_new
        self._history.append(q_new)
        return SafetyResult(np.array(q_new), np.array(s_new), flags, mask)

    def _clamp(self, desired: list[float]) -> Proposal:
        # plain floats: on six joints this is several times faster than numpy
        q0 = self._q
        s0 = self._s
        flags = Clamp.NONE
        if len(desired) != len(q0) or not all(math.isfinite(v) for v in desired):
            desired = q0
            flags |= Clamp.NON_FINITE
        q_new = []
        s_new = []
        mask = 0
        sqrt = math.sqrt
        for i in range(len(q0)):
            qi = q0[i]
            si = s0[i]
            delta = self._delta[i]
            vmax = self._vmax[i]
            # upper bound: speed, acceleration, braking before the boundary
            hi = si + delta
            hi_kind = Clamp.ACCEL
            if hi >= vmax:
                hi, hi_kind = vmax, Clamp.STEP
            d = self._hi_l[i] - qi
            if d < self._far[i]:
                b = sqrt(delta * delta + 2.0 * delta * d) - delta if d > 0.0 else 0.0
                if b < hi:
                    hi, hi_kind = b, self._hi_kind[i]
            lo = si - delta
            lo_kind = Clamp.ACCEL
            if lo <= -vmax:
                lo, lo_kind = -vmax, Clamp.STEP
            d = qi - self._lo_l[i]
            if d < self._far[i]:
                b = sqrt(delta * delta + 2.0 * delta * d) - delta if d > 0.0 else 0.0
                if -b > lo:
                    lo, lo_kind = -b, self._lo_kind[i]
            if lo > hi:  # only from rounding: brake as hard as allowed
                stop = 0.0 if si - delta <= 0.0 <= si + delta else (
                    si - delta if si > 0.0 else si + delta)
                lo = hi = min(max(stop, -vmax), vmax)
            want = desired[i] - qi
            if want > hi:
                step = hi
                flags |= hi_kind
                mask |= 1 << i
            elif want < lo:
                step = lo
                flags |= lo_kind
                mask |= 1 << i
            else:
                step = want
            q_new.append(qi + step)
            s_new.append(step)
        return Proposal(q_new, s_new, flags, mask)

    @property
    def q_command_rad(self) -> np.ndarray:
        """The last command."""
        return np.array(self._q)

    @property
    def q_command_list(self) -> list[float]:
        """The last command as plain floats (do not modify)."""
        return self._q

    @property
    def step_rad(self) -> np.ndarray:
        """The last step."""
        return np.array(self._s)

    def hold(self) -> SafetyResult:
        """Come to rest where the command is (braking within the acceleration bound)."""
        return self.accept(self._clamp(self._q))

    def robot_held(self) -> None:
        """The robot kept its last command for a cycle (no answer reached it): its step was 0."""
        self._s = [0.0] * len(self._q)

    def rollback(self, cycles: int) -> int:
        """The robot did not apply the last ``cycles`` commands (its Delay rose): return to the
        command it has, at rest. Returns how many commands were taken back."""
        k = max(0, min(int(cycles), len(self._history) - 1))
        for _ in range(k):
            self._history.pop()
        self._q = self._history[-1]
        self._s = [0.0] * len(self._q)
        return k

    @property
    def at_rest(self) -> bool:
        """The last step was zero on every joint."""
        return not any(self._s)
