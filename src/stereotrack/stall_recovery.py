"""Stall recovery: a supervisor that takes the pointing controller out of joint-range traps.

Eq 8 with the joint-range limit is a local method. From about 0.3 % of random starts
(report section 3) it stops a few degrees short of the target with several joints held at
their range boundary (typically A2 = -155, A3 = -130, A5 = +-130 deg on the KR 16-2): a local
minimum of the pointing error over the joint box. :class:`StallRecovery` wraps a
:class:`~stereotrack.controller.PointingController` (same interface: ``step``,
``step_unchecked``, ``robot``, ``task``, ``period_s``; :func:`~stereotrack.sim.run_follower`
accepts it) and, while it watches, returns the wrapped controller's command unchanged, bit for
bit.

Detection (evaluated every cycle on the wrapped controller's :class:`ControlStep`). A stall is
declared at cycle k when, over the last W = ``window_s`` / T cycles,

* the angle error is above ``stall_error_deg`` now: theta_k > theta_stall,
* it has not decreased by more than ``progress_fraction`` of itself:
  theta_(k-W) - theta_k < f theta_(k-W),
* at least one joint was held at its range boundary in every one of those cycles
  (``joints_at_limit > 0``),

and at least W + 1 cycles have passed since the start (or the end of the last recovery).
A converging trial fails the second condition (with Kp = 4 1/s the error shrinks by e^-4 per
second); a trial that has converged fails the first.

Recovery ("go to the middle of the range", pointing suspended). Every joint is driven toward
the middle m of its range with the pointing task off,

    q_dot = clip(k_e (m - q), -v_max, v_max),

then through the wrapped controller's own limits: the per-cycle range clamp
(lo = (q_min - q) / T, hi = (q_max - q) / T, with the controller's joint margin) and the
direction-keeping speed scaling with its speed limits. The recovery ends when every joint is
within ``escape_tolerance_deg`` of the middle, or after ``max_escape_s``; then the wrapped
controller takes over again from that well-conditioned configuration, and detection re-arms
after a fresh window. At most ``max_recoveries`` recoveries per run (for a static target, a
second one from the same middle configuration would end the same way).
If the line of sight or the task is undefined during a recovery cycle, that cycle is the
wrapped controller's (which holds still and says why in ``status``).

Cost (measured on the 31 trapped trials of ``random_trials(kr16_2, 10000, seed=2026)``,
Kp = 4 1/s, T = 12 ms, default parameters): every one converges, with one recovery each; the
stall is detected 2.2 s (median) after the start, and the trial converges 3.0 s (median;
at most 3.7 s) after the detection, 5.3 s (at most 7.2 s) after the start. The transient
is large: with the pointing suspended the camera swings away while the arm moves, the angle
error peaks at 151 deg (median; up to 178 deg) before the controller brings it back. Meant
for the start of a task (acquisition), not for an operator's camera mid-inspection.

Variants measured and rejected (same trials, 3000 cycles): the trapped joints only driven
halfway (or all the way) to the middle, the pointing task solved with the other joints: 16
of 31 converge (the free joints drag the arm back into the same trap after the hand-back);
the trapped joints driven to the middle, the other joints keeping the error constant: 26 of
31; every joint driven halfway to the middle: 28 of 31. Every joint driven to the middle at
k_e = 2 1/s and half the speed limits: 31 of 31 too, but 1.6 s slower (median).

The supervisor is stateful (the error window): :meth:`StallRecovery.reset` at the start of
a run. Deterministic. On 500 trials that converge without it (the 300 with the largest
initial errors and the first 200), it never triggered and the joint trajectories were
bit-identical to the bare controller's.
"""

from __future__ import annotations

from enum import StrEnum
from typing import NamedTuple

import numpy as np

from stereotrack.controller import (
    ControlStatus,
    ControlStep,
    PointingController,
)
from stereotrack.controller_wrapper import ControllerWrapper
from stereotrack.errors import InvalidInputError, StereotrackError
from stereotrack.line_of_sight import line_of_sight
from stereotrack.tasks.base import pointing_angle_rad

__all__ = ["RecoveryMode", "RecoveryState", "StallRecovery"]


class RecoveryMode(StrEnum):
    WATCHING = "watching"
    """The wrapped controller's command, unchanged."""
    ESCAPING = "escaping"
    """The recovery command: joints to the middle of their range, pointing suspended."""


class RecoveryState(NamedTuple):
    mode: RecoveryMode
    recoveries: int
    """Recoveries started since the last :meth:`StallRecovery.reset`."""
    stall_cycles: tuple[int, ...]
    """Cycle (counted from the reset) at which each recovery started."""


class StallRecovery(ControllerWrapper):
    """A :class:`PointingController` with a stall supervisor (see the module docstring).

    Args:
        controller: the controller to wrap (task, gains, objectives, limits).
        stall_error_deg: theta_stall, errors at or below it are never a stall.
        window_s: the observation window W T.
        progress_fraction: f, the relative decrease over the window below which it stalls.
        escape_gain_per_s: k_e of the recovery motion.
        escape_tolerance_deg: the recovery ends when every joint is this close to the middle.
        max_escape_s: ... or after this long.
        max_recoveries: recoveries allowed per run.
    """

    def __init__(
        self,
        controller: PointingController,
        *,
        stall_error_deg: float = 0.3,
        window_s: float = 1.0,
        progress_fraction: float = 0.05,
        escape_gain_per_s: float = 4.0,
        escape_tolerance_deg: float = 2.0,
        max_escape_s: float = 4.0,
        max_recoveries: int = 3,
    ) -> None:
        for name, value in (("stall_error_deg", stall_error_deg), ("window_s", window_s),
                            ("progress_fraction", progress_fraction),
                            ("escape_gain_per_s", escape_gain_per_s),
                            ("escape_tolerance_deg", escape_tolerance_deg),
                            ("max_escape_s", max_escape_s)):
            if not (np.isfinite(value) and value > 0):
                raise InvalidInputError(name, "a finite value > 0", f"{value}")
        if not (isinstance(max_recoveries, int) and max_recoveries >= 0):
            raise InvalidInputError("max_recoveries", "an integer >= 0", f"{max_recoveries!r}")
        self.controller = self.inner = controller
        T = controller.period_s
        self.stall_error_rad = float(np.radians(stall_error_deg))
        self.window = max(int(round(window_s / T)), 1)
        self.progress_fraction = float(progress_fraction)
        self.escape_gain_per_s = float(escape_gain_per_s)
        self.escape_tolerance_rad = float(np.radians(escape_tolerance_deg))
        self.max_escape_cycles = max(int(round(max_escape_s / T)), 1)
        self.max_recoveries = max_recoveries
        robot = controller.robot
        self._lower = robot.lower_rad + controller.joint_margin_rad
        self._upper = robot.upper_rad - controller.joint_margin_rad
        self._mid = 0.5 * (robot.lower_rad + robot.upper_rad)
        self.reset()

    # -- state --------------------------------------------------------------------------------
    def reset(self) -> None:
        """Forget the error window and the recoveries (start of a run)."""
        self._angle = np.full(self.window + 1, np.nan)
        self._held = np.zeros(self.window + 1, dtype=bool)
        self._k = 0
        self._since = 0
        self._escape_cycles = 0
        self.state = RecoveryState(RecoveryMode.WATCHING, 0, ())

    # -- hot path -----------------------------------------------------------------------------
    def step_unchecked(self, q: np.ndarray, p: np.ndarray, p_dot: np.ndarray | None
                       ) -> ControlStep:
        """:meth:`step` without input validation."""
        self._k += 1
        if self.state.mode is RecoveryMode.ESCAPING:
            arrived = bool(np.all(np.abs(q - self._mid) <= self.escape_tolerance_rad))
            if not arrived and self._escape_cycles < self.max_escape_cycles:
                self._escape_cycles += 1
                return self._escape(q, p, p_dot)
            self.state = self.state._replace(mode=RecoveryMode.WATCHING)
            self._since = 0
        step = self.controller.step_unchecked(q, p, p_dot)
        i = self._k % (self.window + 1)
        self._angle[i] = step.angle_error_rad
        self._held[i] = step.joints_at_limit > 0
        self._since += 1
        if self.state.recoveries < self.max_recoveries and self._stalled(step, i):
            self._escape_cycles = 0
            self.state = RecoveryState(RecoveryMode.ESCAPING, self.state.recoveries + 1,
                                       (*self.state.stall_cycles, self._k - 1))
        return step

    def _stalled(self, step: ControlStep, i: int) -> bool:
        theta = step.angle_error_rad
        if self._since <= self.window or not theta > self.stall_error_rad:
            return False
        if not bool(np.all(self._held)):
            return False
        old = self._angle[(i + 1) % (self.window + 1)]
        return bool(old - theta < self.progress_fraction * old)

    def _escape(self, q: np.ndarray, p: np.ndarray, p_dot: np.ndarray | None) -> ControlStep:
        c = self.controller
        try:
            los = line_of_sight(c.robot.camera_state(q), p)
            error = c.task.evaluate(los).error
        except StereotrackError:  # no line of sight or task undefined: the controller's hold
            return c.step_unchecked(q, p, p_dot)
        T = c.period_s
        v_max = c.speed_limit_rad_s
        q_dot = np.clip(self.escape_gain_per_s * (self._mid - q), -v_max, v_max)
        q_dot = np.clip(q_dot, np.minimum((self._lower - q) / T, 0.0),
                        np.maximum((self._upper - q) / T, 0.0))
        ratio = float(np.max(np.abs(q_dot) / v_max))
        scale = 1.0 / ratio if ratio > 1.0 else 1.0
        if scale < 1.0:
            q_dot = q_dot * scale
        return ControlStep(q_dot, q + q_dot * T, error, pointing_angle_rad(los),
                           los.distance_m, ControlStatus.OK, scale, 0)
