"""A tool path over RSI: the planner of the follower's session in ``stereotrack surface run CELL``.

The session (:class:`~stereotrack.rsi.pc.session.FollowerSession` with this planner) asks, once
per RSI cycle of period T, for the joint step at its joint estimate q and server time t; the
step passes through its safety layer into the answer. The controller is the simulated run's
(:func:`~stereotrack.sim.surface_path_run.surface_controller`: the normal task, the stand-off
and the path tracking in its null space), and the step is q_dot T. In phases:

* ``approach``: the reference at the path's start (joint centring strong, as the simulated
  approach), until the tool is within ``APPROACH_DONE`` of it (normal error, stand-off error,
  the foot's distance from the start) for ``APPROACH_HOLD_S``; at t_r the reference is released;
* ``path``: p(t) = :func:`~stereotrack.sim.surface_path_run.reference` at t - t_r (at rest for
  ``settle_s``, then along the path at V, leading by V/k_path);
* ``done``: from ``TAIL_S`` after the path's end (or an approach not done within
  ``approach_limit_s``: ``failure`` says so): hold, and the session brakes to rest.

With an ``operator`` (:class:`~stereotrack.cell.operator_input.OperatorInput`: a person's
gamepad or keyboard) the robot moves only while the enabling input is held and its newest
sample is at most ``dead_man_s`` old: otherwise the planner holds (the session's safety layer
brakes the robot to rest within its acceleration bound, the spray is off) and its clock stops,
so that the approach's limit and the path's reference resume where they were when the input
comes back. Each stop is kept in ``stops`` (when, why: "no input", "released", "stale",
"input lost"); an input device that fails ends the run (``failure``).

A failing step (the task undefined) holds for that cycle (logged, counted). Each call's wall
time (controller and mesh query) goes into ``cycle_s``, the mesh query's part (the surface's
``normal``, the first call of a cycle; the task's others reuse it) into ``query_s``.
"""

from __future__ import annotations

import logging
import math
import time

import numpy as np

from stereotrack.cell.dead_man import StopEvent
from stereotrack.cell.operator_input import InputLostError, OperatorInput, OperatorSample
from stereotrack.errors import StereotrackError
from stereotrack.robot import Robot
from stereotrack.sim.surface_path_run import (
    APPROACH_CENTRING_PER_S,
    SurfacePathSettings,
    reference,
    surface_controller,
)
from stereotrack.surfaces import Surface, SurfaceNormal
from stereotrack.tool_path import ToolPath

__all__ = ["APPROACH_DONE", "APPROACH_HOLD_S", "TAIL_S", "SurfacePathPlanner"]

log = logging.getLogger(__name__)

APPROACH_DONE = (0.05, 5e-4, 5e-4)
"""The approach is done within (deg, m, m): normal error, stand-off error, foot to start."""
APPROACH_HOLD_S = 0.2
TAIL_S = 0.5


class _TimedSurface:
    """The surface, its queries' wall time summed into ``spent_s``."""

    def __init__(self, inner: Surface) -> None:
        self.inner = inner
        self.spent_s = 0.0

    def normal(self, x_world_m: np.ndarray) -> SurfaceNormal:
        started = time.perf_counter()
        out = self.inner.normal(x_world_m)
        self.spent_s += time.perf_counter() - started
        return out

    def __repr__(self) -> str:
        return repr(self.inner)


class SurfacePathPlanner:
    """Args: robot (the follower as placed in the cell, its camera frame the tool's), surface,
    path, settings (its ``period_s`` the robot's RSI cycle), approach_limit_s; operator and
    dead_man_s: the enabling input (module docstring; None: the path runs by itself, for an
    emulated robot)."""

    def __init__(self, robot: Robot, surface: Surface, path: ToolPath,
                 settings: SurfacePathSettings, approach_limit_s: float = 30.0, *,
                 operator: OperatorInput | None = None, dead_man_s: float = 0.2) -> None:
        self.robot = robot
        self.period_s = settings.period_s
        self.surface = surface
        self.path = path
        self.settings = settings
        self.approach_limit_s = float(approach_limit_s)
        self._timed = _TimedSurface(surface)
        T = settings.period_s
        self._approach = surface_controller(robot, self._timed, settings, T,  # type: ignore[arg-type]
                                            APPROACH_CENTRING_PER_S)
        self._follow = surface_controller(robot, self._timed, settings, T)  # type: ignore[arg-type]
        self.phase = "approach"
        self.t_first_s: float | None = None
        self.t_release_s: float | None = None
        """Server time the reference was released (None: still approaching)."""
        self.failure: str | None = None
        self.held_cycles = 0
        self.cycle_s: list[float] = []
        self.query_s: list[float] = []
        self.cycle_t_s: list[float] = []
        """Server time of each call (with ``cycle_s``, ``query_s``)."""
        self.q_rad: list[np.ndarray] = []
        """The joint estimate of each call."""
        self.reference_t_s: list[float] = []
        """The path reference's own time at each call (s since its release; nan before)."""
        self.operator = operator
        self.dead_man_s = float(dead_man_s)
        self.stops: list[StopEvent] = []
        self._sample: OperatorSample | None = None
        self._enabled = operator is None
        self._clock_s = 0.0
        """Time run while enabled (the approach's and the reference's clock)."""
        self._t_prev: float | None = None
        self._release_clock_s: float | None = None
        self._near_clock_s: float | None = None
        self._end_s = settings.settle_s + path.length_m / settings.speed_m_s + TAIL_S

    @property
    def done(self) -> bool:
        return self.phase == "done"

    def plan(self, q_rad: np.ndarray, t_s: float) -> list[float] | None:
        """The joint step for the next answer (module docstring), None: hold."""
        started = time.perf_counter()
        self._timed.spent_s = 0.0
        if self.t_first_s is None:
            self.t_first_s = t_s
        enabled = self._enabling(t_s - self.t_first_s)
        if enabled and self._t_prev is not None:
            self._clock_s += t_s - self._t_prev
        self._t_prev = t_s
        step = self._plan(q_rad, t_s) if enabled else None
        self.cycle_s.append(time.perf_counter() - started)
        self.query_s.append(self._timed.spent_s)
        self.cycle_t_s.append(t_s)
        self.q_rad.append(np.array(q_rad, dtype=float))
        self.reference_t_s.append(math.nan if self._release_clock_s is None or not enabled
                                  else self._clock_s - self._release_clock_s)
        return step

    def _enabling(self, t_s: float) -> bool:
        """The enabling input is held and fresh (module docstring); always without one."""
        if self.operator is None or self.phase == "done":
            return self.operator is None
        try:
            sample = self.operator.sample(t_s)
        except InputLostError as exc:
            self.failure = f"operator input lost: {exc}"
            log.error("surface path: %s: the robot stops", self.failure)
            self._stop(t_s, "input lost")
            self.phase = "done"
            return False
        if sample is not None and (self._sample is None or sample.seq > self._sample.seq):
            self._sample = sample
        last = self._sample
        reason = ("no input" if last is None else "released" if not last.enabled
                  else "stale" if t_s - last.t_s > self.dead_man_s else "")
        if reason:
            self._stop(t_s, reason)
            return False
        if not self._enabled:
            log.info("surface path: enabled at t = %.3f s: moving", t_s)
        self._enabled = True
        return True

    def _stop(self, t_s: float, reason: str) -> None:
        if self._enabled:
            self.stops.append(StopEvent(t_s, reason))
            log.warning("surface path: %s at t = %.3f s: the robot brakes to rest", reason, t_s)
        self._enabled = False

    def _plan(self, q: np.ndarray, t_s: float) -> list[float] | None:
        if self.phase == "done":
            return None
        clock = self._clock_s
        p_start = self.path.points_world_m[0]
        if self.phase == "approach":
            if self._near_start(q, p_start):
                self._near_clock_s = clock if self._near_clock_s is None else self._near_clock_s
                if clock - self._near_clock_s >= APPROACH_HOLD_S:
                    self.phase, self.t_release_s = "path", t_s
                    self._release_clock_s = clock
                    log.info("surface path: at the path's start after %.2f s: following it",
                             clock)
            else:
                self._near_clock_s = None
            if self.phase == "approach":
                if clock > self.approach_limit_s:
                    self.failure = (f"the tool did not reach the path's start within "
                                    f"{self.approach_limit_s:g} s of approach")
                    log.error("surface path: %s: holding", self.failure)
                    self.phase = "done"
                    return None
                return self._step(self._approach, q, p_start)
        t = clock - (clock if self._release_clock_s is None else self._release_clock_s)
        if t > self._end_s:
            self.phase = "done"
            log.info("surface path: at the path's end: braking to rest")
            return None
        return self._step(self._follow, q, reference(self.path, self.settings, np.array([t]))[0])

    def _step(self, ctrl: object, q: np.ndarray, p: np.ndarray) -> list[float] | None:
        try:
            step = ctrl.step_unchecked(q, p, None)  # type: ignore[attr-defined]
        except (StereotrackError, ArithmeticError, np.linalg.LinAlgError) as exc:
            self.held_cycles += 1
            if self.held_cycles <= 5:
                log.warning("surface path: %s: holding this cycle", exc)
            return None
        dq = np.asarray(step.q_dot_rad_s, dtype=float) * self.period_s
        return dq.tolist() if np.all(np.isfinite(dq)) else None

    def _near_start(self, q: np.ndarray, p_start: np.ndarray) -> bool:
        x, R = self.robot.camera_pose(q)
        nrm = self._timed.normal(x)  # the cycle's query (the controller's reuse it)
        angle = math.degrees(math.acos(float(np.clip(R[:, 2] @ nrm.d_world, -1.0, 1.0))))
        foot = x + nrm.distance_m * nrm.d_world
        a, s, f = APPROACH_DONE
        return (angle < a and abs(nrm.distance_m - self.settings.standoff_m) < s
                and float(np.linalg.norm(foot - p_start)) < f)
