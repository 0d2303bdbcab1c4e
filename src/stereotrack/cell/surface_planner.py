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

A failing step (the task undefined) holds for that cycle (logged, counted). Each call's wall
time (controller and mesh query) goes into ``cycle_s``, the mesh query's part (the surface's
``normal``, the first call of a cycle; the task's others reuse it) into ``query_s``.
"""

from __future__ import annotations

import logging
import math
import time

import numpy as np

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
    path, settings (its ``period_s`` the robot's RSI cycle), approach_limit_s."""

    def __init__(self, robot: Robot, surface: Surface, path: ToolPath,
                 settings: SurfacePathSettings, approach_limit_s: float = 30.0) -> None:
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
        self._t_near: float | None = None
        self.failure: str | None = None
        self.held_cycles = 0
        self.cycle_s: list[float] = []
        self.query_s: list[float] = []
        self.cycle_t_s: list[float] = []
        """Server time of each call (with ``cycle_s``, ``query_s``)."""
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
        step = self._plan(q_rad, t_s)
        self.cycle_s.append(time.perf_counter() - started)
        self.query_s.append(self._timed.spent_s)
        self.cycle_t_s.append(t_s)
        return step

    def _plan(self, q: np.ndarray, t_s: float) -> list[float] | None:
        if self.phase == "done":
            return None
        t_first = t_s if self.t_first_s is None else self.t_first_s
        p_start = self.path.points_world_m[0]
        if self.phase == "approach":
            if self._near_start(q, p_start):
                self._t_near = t_s if self._t_near is None else self._t_near
                if t_s - self._t_near >= APPROACH_HOLD_S:
                    self.phase, self.t_release_s = "path", t_s
                    log.info("surface path: at the path's start after %.2f s: following it",
                             t_s - t_first)
            else:
                self._t_near = None
            if self.phase == "approach":
                if t_s - t_first > self.approach_limit_s:
                    self.failure = (f"the tool did not reach the path's start within "
                                    f"{self.approach_limit_s:g} s of approach")
                    log.error("surface path: %s: holding", self.failure)
                    self.phase = "done"
                    return None
                return self._step(self._approach, q, p_start)
        t = t_s - (t_s if self.t_release_s is None else self.t_release_s)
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
