"""A controller whose every command passes through the RSI safety layer, timed cycle by cycle.

:class:`SafetyLimitedController` wraps a :class:`~stereotrack.controller.PointingController`
(or a wrapper of one) for :func:`~stereotrack.sim.follower.run_follower`: each cycle the wrapped
controller's next position goes through :class:`~stereotrack.rsi.pc.safety.SafetyLayer` (speed,
acceleration, joint range, correction window), as it would on the way to the robot, and the
step returned is the clamped one, q_dot = (q_cmd - q)/T. The cycle's wall time (controller and
safety layer, the surface query included) is kept in ``cycle_s``; ``clamped_cycles``
counts, by kind
(speed, accel, range, window), the cycles in which the layer changed the command.
"""

from __future__ import annotations

import time

import numpy as np

from stereotrack.controller import ControlStep, PointingController
from stereotrack.controller_wrapper import ControllerWrapper
from stereotrack.rsi.pc.safety import Clamp, SafetyLayer, SafetyLimits

__all__ = ["SafetyLimitedController"]


class SafetyLimitedController(ControllerWrapper):
    def __init__(self, inner: PointingController, q_start_rad: np.ndarray,
                 limits: SafetyLimits | None = None) -> None:
        self.inner = inner
        self.limits = limits or SafetyLimits.for_robot(inner.robot, inner.period_s)
        self.safety = SafetyLayer(self.limits, q_start_rad)
        self.cycle_s: list[float] = []
        self.clamped_cycles: dict[str, int] = {}

    def step_unchecked(self, q: np.ndarray, p: np.ndarray, p_dot: np.ndarray | None
                       ) -> ControlStep:
        started = time.perf_counter()
        step = self.inner.step_unchecked(q, p, p_dot)
        result = self.safety.apply(step.q_next_rad)
        self.cycle_s.append(time.perf_counter() - started)
        if result.clamped:
            for flag in Clamp:
                if flag & result.clamped:
                    name = (flag.name or str(int(flag))).lower()
                    self.clamped_cycles[name] = self.clamped_cycles.get(name, 0) + 1
        q_cmd = result.q_command_rad
        return step._replace(q_dot_rad_s=(q_cmd - q) / self.inner.period_s, q_next_rad=q_cmd)
