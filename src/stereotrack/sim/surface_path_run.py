"""A tool held normal to a mesh surface along a tool path, simulated (paper, eq 25).

The controller is eq 8 with :class:`~stereotrack.tasks.surface_normal.SurfaceNormalTask` on the
mesh (the tool's axis along the blended normal), and in its null space, strict priority, the
stand-off (:class:`~stereotrack.surface_motion.SurfaceStandOff`) and the motion along the path
(:class:`~stereotrack.surface_motion.SurfacePathTracking`); the tool's roll is left free (only
joint centring, a weak gradient, uses what remains). Every command goes through the RSI safety
layer (:class:`~stereotrack.sim.safety_limited.SafetyLimitedController`) and the loop is the
simulator's (:func:`~stereotrack.sim.follower.run_follower`, the robot following its command).

The run: first an approach in 50 ms steps from q0 to the path's start (the same controller;
InvalidInputError if it does not get there: the part out of reach, or the tool unable to face
it); then, at the control period, the reference p(t) = path(V (t - settle) + V/k_path) (clamped
to the path): at rest for ``settle_s``, then along the path at V, leading by V/k_path so that
the foot does not lag on straight passes.

Figures over the path (the reference's own arc V (t - settle) within [0, L]): the normal error
acos(e3 . d) (deg), the stand-off error s - S (mm) (both also over the patch alone), the
foot's speed against V (%, over the patch, less the passes' margins and the turnarounds; the
foot x + s d's speed from a 40 ms central difference), and the deposition on the patch's
vertices (:mod:`stereotrack.deposition`).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from stereotrack.controller import PointingController
from stereotrack.deposition import SprayCone, deposit, uniformity
from stereotrack.errors import InvalidInputError
from stereotrack.mesh_surface import MeshSurface
from stereotrack.objectives import JointCentring
from stereotrack.robot import Robot
from stereotrack.rsi.pc.safety import SafetyLimits
from stereotrack.sim.command_limits import commands_beyond_limits
from stereotrack.sim.follower import run_follower
from stereotrack.sim.safety_limited import SafetyLimitedController
from stereotrack.surface_motion import SurfacePathTracking, SurfaceStandOff
from stereotrack.surfaces import Surface
from stereotrack.tasks.surface_normal import SurfaceNormalTask
from stereotrack.tool_path import ToolPath

__all__ = ["SurfacePathRun", "SurfacePathSettings", "approach", "path_figures", "reference",
           "surface_controller",
           "run_surface_path"]

APPROACH_PERIOD_S = 0.05
APPROACH_STEPS = 400
APPROACH_CENTRING_PER_S = 1.0
"""The approach keeps the joints near mid-range (the free roll would wind the wrist)."""


@dataclass(frozen=True)
class SurfacePathSettings:
    standoff_m: float = 0.25
    speed_m_s: float = 0.2
    period_s: float = 0.004
    gain_per_s: float = 8.0
    standoff_gain_per_s: float = 6.0
    tracking_gain_per_s: float = 8.0
    settle_s: float = 0.5
    centring_gain_per_s: float = 0.05
    cone: SprayCone = field(default_factory=SprayCone)
    tool_length_m: float = 0.0
    """How far the tool reaches beyond its frame along its axis (a spray gun's nozzle, a
    polishing head): the stand-off must be longer, else the tool is driven into the part."""

    def __post_init__(self) -> None:
        for name in ("standoff_m", "speed_m_s", "period_s", "gain_per_s",
                     "standoff_gain_per_s", "tracking_gain_per_s"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                raise InvalidInputError(name, "a finite value > 0", f"{v}")
        if not (math.isfinite(self.settle_s) and self.settle_s >= 0):
            raise InvalidInputError("settle_s", "a finite time >= 0", f"{self.settle_s}")
        if not (math.isfinite(self.tool_length_m) and self.tool_length_m >= 0):
            raise InvalidInputError("tool_length_m", "a finite length >= 0",
                                    f"{self.tool_length_m}")
        if self.standoff_m <= self.tool_length_m:
            raise InvalidInputError(
                "stand-off", f"longer than the tool ({1e3 * self.tool_length_m:g} mm from its "
                "frame to its tip), or the tool is driven into the part",
                f"{1e3 * self.standoff_m:g} mm")


@dataclass(frozen=True)
class SurfacePathRun:
    t_s: np.ndarray
    q_rad: np.ndarray
    on_path: np.ndarray
    """(K+1,) bool: the reference is on the path (not settling, not past its end)."""
    spray_on: np.ndarray
    over_patch: np.ndarray
    """(K+1,) bool: the reference is over the patch (where the speed error is taken)."""
    normal_error_deg: np.ndarray
    standoff_error_m: np.ndarray
    foot_speed_m_s: np.ndarray
    thickness: np.ndarray
    """Per patch vertex (units of the cone's flow per m^2)."""
    patch_vertices: np.ndarray
    cycle_s: np.ndarray
    clamped_cycles: dict[str, int]
    """Cycles in which the safety layer clipped the command, by kind."""
    wall_s: float
    path_length_m: float
    settings: SurfacePathSettings
    commands_beyond_limits: int = 0
    """Cycles whose command went beyond a limit of the safety layer
    (:func:`~stereotrack.sim.command_limits.commands_beyond_limits`)."""

    def summary(self) -> dict[str, object]:
        """The figures ``stereotrack surface run --json`` prints."""
        on = self.on_path
        passes = on & self.over_patch
        V = self.settings.speed_m_s
        speed_pct = 100.0 * (self.foot_speed_m_s[passes] - V) / V
        try:
            cov = uniformity(self.thickness)
            coverage = {"min": cov.min, "max": cov.max, "std": cov.std}
        except InvalidInputError:  # no paint on the patch: a run that ended before it
            coverage = {"min": math.nan, "max": math.nan, "std": math.nan}
        us = 1e6 * self.cycle_s if self.cycle_s.size else np.array([math.nan])

        def max_rms(a: np.ndarray) -> dict[str, float]:
            a = np.abs(a[np.isfinite(a)])
            if a.size == 0:  # a run that ended before the path (over RSI: its failure says why)
                return {"max": math.nan, "rms": math.nan}
            return {"max": float(a.max()), "rms": float(np.sqrt(np.mean(a * a)))}

        return {
            "normal_error_deg": max_rms(self.normal_error_deg[on]),
            "standoff_error_mm": max_rms(1e3 * self.standoff_error_m[on]),
            "speed_error_pct": max_rms(speed_pct),
            "over_patch": {"normal_error_deg": max_rms(self.normal_error_deg[passes]),
                           "standoff_error_mm": max_rms(1e3 * self.standoff_error_m[passes])},
            "coverage": coverage,
            "cycle_us": {"median": float(np.median(us)), "p99": float(np.percentile(us, 99))},
            "path_length_m": self.path_length_m,
            "duration_s": float(self.t_s[-1]),
            "cycles": int(len(self.cycle_s)),
            "cycles_per_s": float(len(self.cycle_s) / self.wall_s),
            "clamped_cycles": self.clamped_cycles,
            "commands_beyond_limits": self.commands_beyond_limits,
            "patch_vertices": int(len(self.patch_vertices)),
        }


def surface_controller(robot: Robot, surface: Surface, s: SurfacePathSettings,
                       period_s: float, centring_gain_per_s: float | None = None
                       ) -> PointingController:
    """Eq 8 with the normal task, the stand-off and the path tracking in its null space (module
    docstring), at ``period_s``."""
    centring = s.centring_gain_per_s if centring_gain_per_s is None else centring_gain_per_s
    return PointingController(
        robot, SurfaceNormalTask(surface), gain_per_s=s.gain_per_s, period_s=period_s,
        secondary=[SurfaceStandOff(surface, s.standoff_m, s.standoff_gain_per_s),
                   SurfacePathTracking(surface, s.tracking_gain_per_s)],
        objectives=[JointCentring(robot.lower_rad, robot.upper_rad, centring)],
    )


def approach(robot: Robot, surface: Surface, settings: SurfacePathSettings,
             q0_rad: np.ndarray, p_start_m: np.ndarray) -> np.ndarray:
    """Joints with the tool normal to the surface over the path's start at the stand-off."""
    ctrl = surface_controller(robot, surface, settings, APPROACH_PERIOD_S,
                              APPROACH_CENTRING_PER_S)
    q = robot.check_joints(q0_rad, "q0").copy()
    for _ in range(APPROACH_STEPS):
        q = ctrl.step_unchecked(q, p_start_m, None).q_next_rad
        err = _errors(robot, surface, settings, q[None])
        foot_gap = float(np.linalg.norm(err[2][0] - p_start_m))
        if err[0][0] < 0.05 and abs(err[1][0]) < 5e-4 and foot_gap < 5e-4:
            return q
    raise InvalidInputError(
        "part pose", "a part the robot can reach with the tool normal to it at the stand-off",
        f"after {APPROACH_STEPS * APPROACH_PERIOD_S:g} s of approach: normal error "
        f"{err[0][0]:.1f} deg, stand-off error {1e3 * err[1][0]:.0f} mm, "
        f"{1e3 * foot_gap:.0f} mm from the path's start")


def _errors(robot: Robot, surface: Surface, s: SurfacePathSettings, Q: np.ndarray
            ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Per row of joints: normal error (deg), stand-off error (m), foot, tool x, tool axis."""
    K = Q.shape[0]
    ang, dist = np.empty(K), np.empty(K)
    foot, X, Z = np.empty((K, 3)), np.empty((K, 3)), np.empty((K, 3))
    for k in range(K):
        x, R = robot.camera_pose(Q[k])
        nrm = surface.normal(x)
        ang[k] = math.degrees(math.acos(float(np.clip(R[:, 2] @ nrm.d_world, -1.0, 1.0))))
        dist[k] = nrm.distance_m - s.standoff_m
        foot[k] = x + nrm.distance_m * nrm.d_world
        X[k], Z[k] = x, R[:, 2]
    return ang, dist, foot, X, Z


def run_surface_path(robot: Robot, surface: Surface, path: ToolPath,
                     patch_vertices: np.ndarray, q0_rad: np.ndarray,
                     settings: SurfacePathSettings | None = None, *,
                     truth: Surface | None = None,
                     paint: tuple[np.ndarray, np.ndarray] | None = None) -> SurfacePathRun:
    """Approach, then follow the path (module docstring). ``surface``: what the controller
    keeps the tool normal to; ``truth``: what the errors are measured against (default the
    same: another one to compare a mesh with the shape it stands for); ``paint``: the points
    and unit normals the deposition is taken on (default the mesh's ``patch_vertices``)."""
    s = settings or SurfacePathSettings()
    q_start = approach(robot, surface, s, q0_rad, path.points_world_m[0])
    T, V = s.period_s, s.speed_m_s
    K = int(math.ceil((s.settle_s + path.length_m / V + 0.5) / T))
    t = np.arange(K + 1) * T
    P = reference(path, s, t)
    ctrl = SafetyLimitedController(surface_controller(robot, surface, s, T), q_start)
    started = time.perf_counter()
    run = run_follower(ctrl, q_start, P[:K])
    wall = time.perf_counter() - started
    return path_figures(robot, truth or surface, path, patch_vertices, t, run.q_rad, s,
                        np.asarray(ctrl.cycle_s), ctrl.clamped_cycles, wall, paint=paint,
                        limits=ctrl.limits)


def reference(path: ToolPath, settings: SurfacePathSettings, t_s: np.ndarray) -> np.ndarray:
    """The path point the controller is given at t (s since the reference was released): at
    rest for ``settle_s``, then along the path at V, leading by V/k_path (module docstring)."""
    V = settings.speed_m_s
    own = V * (np.asarray(t_s, dtype=float) - settings.settle_s)
    return path.at(own + V / settings.tracking_gain_per_s)[0]


def path_figures(robot: Robot, surface: Surface, path: ToolPath, patch_vertices: np.ndarray,
                 t_s: np.ndarray, q_rad: np.ndarray, settings: SurfacePathSettings,
                 cycle_s: np.ndarray, clamped_cycles: dict[str, int], wall_s: float, *,
                 paint: tuple[np.ndarray, np.ndarray] | None = None,
                 limits: SafetyLimits | None = None,
                 t_reference_s: np.ndarray | None = None) -> SurfacePathRun:
    """The run's figures (module docstring) from the joints q (K+1, n) at times t (s since the
    reference was released, evenly spaced): simulated, or an emulated robot's own axes.
    ``limits``: the safety layer's, to count the commands beyond them (0 without);
    ``t_reference_s``: the reference's own time at each sample where it stopped while the
    robot was held (nan: held, neither on the path nor spraying; default t)."""
    s = settings
    V = s.speed_m_s
    t = np.asarray(t_s, dtype=float)
    t_ref = t if t_reference_s is None else np.asarray(t_reference_s, dtype=float)
    moving = np.isfinite(t_ref)
    own = V * (np.where(moving, t_ref, -1e9) - s.settle_s)
    on_path = moving & (own >= 0) & (own <= path.length_m)
    _, spray = path.at(own)
    spray = spray & on_path
    over = path.over_patch(own) & on_path
    ang, dist, foot, X, Z = _errors(robot, surface, s, q_rad)
    dt = float(np.median(np.diff(t))) if len(t) > 1 else s.period_s
    lag = max(int(round(0.02 / dt)), 1)
    speed = np.full(len(t), np.nan)
    if len(t) > 2 * lag:
        speed[lag:-lag] = (np.linalg.norm(foot[2 * lag:] - foot[:-2 * lag], axis=1)
                           / (t[2 * lag:] - t[:-2 * lag]))
    if paint is None:
        if not isinstance(surface, MeshSurface):
            raise InvalidInputError("paint", "the patch's points and normals (the surface is "
                                    "not a mesh)", "none")
        paint = (surface.vertices_m[patch_vertices], surface.vertex_normals[patch_vertices])
    thickness = deposit(paint[0], paint[1], X, Z, spray, dt, s.cone)
    beyond = 0 if limits is None else commands_beyond_limits(q_rad, limits, q_rad[0])
    return SurfacePathRun(t, q_rad, on_path, spray, over, ang, dist, speed, thickness,
                          np.asarray(patch_vertices), np.asarray(cycle_s), dict(clamped_cycles),
                          wall_s, path.length_m, s, beyond)
