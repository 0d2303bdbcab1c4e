"""Dynamics near the projection point y3 = -1 (paper, Section VII, eq 27-32), checked numerically.

Targets are placed at p = x + d R y with y = (sin phi cos theta, sin phi sin theta, cos phi) in
camera coordinates, 1 + y3 = 1 + cos phi = c -> 0: the target moves to straight behind the
camera along the approach angle theta. At each one:

* joint speeds of eq 30, q_dot = Jt~^T (Jt~ Jt~^T)^-1 (-Kp Psi~), from the factored task
  (:class:`~stereotrack.tasks.StereographicFactoredTask`); |Psi~| = 2 sin phi ~ 2 sqrt(2c),
  so |q_dot| -> 0 like sqrt(c) while Jt~ keeps rank 2;
* the factored E~ = c E (eq 28, 31; :func:`~stereotrack.analysis.singularity.factored_view_matrix`)
  against its theta-dependent limit (eq 32). In our units (Psi carries the factor 2 of eq 14, and
  E's first block the factor k = 1/d, which eq 32 leaves out):

      E~lim = 2 [[k cos 2t,  k sin 2t, 0,  sin 2t, -cos 2t, 0],
                 [k sin 2t, -k cos 2t, 0, -cos 2t, -sin 2t, 0]]

  The difference is O(sqrt(c)) (the third column holds y1, y2);
* the plain task (:class:`~stereotrack.tasks.StereographicTask`) where it is defined.

:func:`finiteness_near_projection_point` evaluates both forms at 1 + y3 = 1e-12: the factored
one is finite and its joint speeds tiny; the plain task refuses (TaskUndefinedError, below
1 + y3 = 1e-8); its raw formulas (eq 14, 16) carry entries of order 1/c and c^-3/2 (about 3e6
and 3e18 at c = 1e-12, Jt Jt^T about 6e24). In float64 they overflow only at c = 0 exactly
(inf/nan); for c > 0 they lose accuracy instead (relative error about 1e-16/c in c itself).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from stereotrack.analysis.singularity import factored_view_matrix
from stereotrack.errors import InvalidInputError, StereotrackError
from stereotrack.line_of_sight import LineOfSight, line_of_sight
from stereotrack.robot import Robot
from stereotrack.tasks.base import Task, TaskTerms
from stereotrack.tasks.stereographic import StereographicTask
from stereotrack.tasks.stereographic_factored import StereographicFactoredTask

__all__ = [
    "ApproachResult",
    "FinitenessCheck",
    "approach_projection_point",
    "eq32_limit",
    "finiteness_near_projection_point",
    "pseudoinverse_joint_speed",
    "target_behind_camera",
]


def target_behind_camera(
    robot: Robot, q_rad: np.ndarray, theta_rad: float, one_plus_y3: float, distance_m: float
) -> np.ndarray:
    """The target p = x + d R y with 1 + y3 = c and approach angle theta (azimuth of y)."""
    if not (0.0 <= one_plus_y3 <= 2.0 and distance_m > 0.0):
        raise InvalidInputError("one_plus_y3, distance_m", "0 <= c <= 2 and d > 0",
                                f"{one_plus_y3}, {distance_m}")
    x, R = robot.camera_pose(np.asarray(q_rad, dtype=float))
    s = np.sqrt(one_plus_y3 * (2.0 - one_plus_y3))  # sin phi
    y = np.array([s * np.cos(theta_rad), s * np.sin(theta_rad), one_plus_y3 - 1.0])
    return x + distance_m * (R @ y)


def eq32_limit(theta_rad: float, distance_m: float) -> np.ndarray:
    """E~lim of eq 32 in our units: times 2 (eq 14) and k = 1/d on the first block, (2, 6)."""
    c2, s2, k = np.cos(2 * theta_rad), np.sin(2 * theta_rad), 1.0 / distance_m
    return 2.0 * np.array([[k * c2, k * s2, 0.0, s2, -c2, 0.0],
                           [k * s2, -k * c2, 0.0, -c2, -s2, 0.0]])


def pseudoinverse_joint_speed(error: np.ndarray, jacobian: np.ndarray,
                              gain_per_s: float) -> np.ndarray:
    """q_dot = Jt^T (Jt Jt^T)^-1 (-Kp Psi) (eq 27 / 30; no damping, no null space)."""
    return jacobian.T @ np.linalg.solve(jacobian @ jacobian.T, -gain_per_s * error)


class ApproachResult(NamedTuple):
    """Arrays indexed [theta, c] (c = 1 + y3 as requested; the achieved one is close)."""

    q_rad: np.ndarray
    distance_m: float
    gain_per_s: float
    theta_rad: np.ndarray
    """(m,) approach angles."""
    one_plus_y3: np.ndarray
    """(k,) requested, decreasing toward 0."""
    one_plus_y3_achieved: np.ndarray
    """(m, k) from the line of sight actually computed."""
    joint_speed_norm_rad_s: np.ndarray
    """(m, k) |q_dot| of eq 30 (factored task)."""
    plain_joint_speed_norm_rad_s: np.ndarray
    """(m, k) |q_dot| from the plain task, nan where it is undefined."""
    plain_factored_speed_difference_rad_s: np.ndarray
    """(m, k) |q_dot_plain - q_dot_factored|, nan where the plain task is undefined."""
    factored_limit_error: np.ndarray
    """(m, k) max |E~(y) - E~lim(theta)| (eq 32)."""
    sigma_min_factored_jacobian: np.ndarray
    """(m, k) smallest singular value of Jt~ (stays away from 0: rank 2)."""
    limit_spread: float
    """max over theta pairs of max |E~lim(theta_i) - E~lim(theta_j)|: no single limit."""


def _terms(task: Task, los: LineOfSight, gain: float) -> tuple[TaskTerms, np.ndarray]:
    terms = task.evaluate(los)
    return terms, pseudoinverse_joint_speed(terms.error, terms.jacobian, gain)


def approach_projection_point(
    robot: Robot,
    q_rad: np.ndarray,
    *,
    theta_rad: np.ndarray | None = None,
    one_plus_y3: np.ndarray | None = None,
    distance_m: float = 1.5,
    gain_per_s: float = 2.0,
) -> ApproachResult:
    """Approach the antipode from each theta (default 8 angles) through c = 1 + y3 (default
    1e-1 ... 1e-14) with the configuration fixed; see the module docstring."""
    q = robot.check_joints(np.asarray(q_rad, dtype=float))
    thetas = np.linspace(0.0, 2 * np.pi, 8, endpoint=False) if theta_rad is None \
        else np.asarray(theta_rad, dtype=float)
    cs = 10.0 ** -np.arange(1, 15) if one_plus_y3 is None else np.asarray(one_plus_y3, float)
    shape = (thetas.size, cs.size)
    nan = np.full(shape, np.nan)
    achieved, speed, plain, diff, lim_err, smin = (nan.copy() for _ in range(6))
    factored, plain_task = StereographicFactoredTask(), StereographicTask()
    camera = robot.camera_state(q)
    for i, th in enumerate(thetas):
        limit = eq32_limit(th, distance_m)
        for j, c in enumerate(cs):
            p = target_behind_camera(robot, q, th, c, distance_m)
            los = line_of_sight(camera, p)
            achieved[i, j] = 1.0 + los.y[2]
            terms, qd = _terms(factored, los, gain_per_s)
            speed[i, j] = np.linalg.norm(qd)
            smin[i, j] = np.linalg.svd(terms.jacobian, compute_uv=False)[-1]
            E_t = factored_view_matrix(los.y, los.distance_m)
            lim_err[i, j] = np.max(np.abs(E_t - limit))
            try:
                _, qd_plain = _terms(plain_task, los, gain_per_s)
            except StereotrackError:
                continue
            plain[i, j] = np.linalg.norm(qd_plain)
            diff[i, j] = np.linalg.norm(qd_plain - qd)
    limits = [eq32_limit(th, distance_m) for th in thetas]
    spread = max((float(np.max(np.abs(a - b))) for a in limits for b in limits), default=0.0)
    return ApproachResult(q, float(distance_m), float(gain_per_s), thetas, cs, achieved, speed,
                          plain, diff, lim_err, smin, spread)


class FinitenessCheck(NamedTuple):
    """Both forms at one target near (or at) the projection point."""

    one_plus_y3: float
    """Achieved, from the line of sight."""
    factored_finite: bool
    """Psi~, Jt~ and q_dot all finite."""
    factored_joint_speed_norm_rad_s: float
    factored_jacobian_max_abs: float
    plain_task_error: str
    """The plain task's TaskUndefinedError message ("" if it evaluated)."""
    plain_raw_psi_max_abs: float
    """max |Psi| from eq 14 evaluated directly (inf at c = 0)."""
    plain_raw_dpsi_dy_max_abs: float
    """max |dPsi/dy| from eq 16 directly."""
    plain_raw_gram_max_abs: float
    """max |Jt Jt^T| of the raw plain Jt."""
    plain_raw_finite: bool
    """All raw plain quantities and the raw q_dot finite."""
    plain_raw_joint_speed_relative_difference: float
    """|q_dot_raw_plain - q_dot_factored| / |q_dot_factored| (nan if not finite)."""


def finiteness_near_projection_point(
    robot: Robot,
    q_rad: np.ndarray,
    *,
    one_plus_y3: float = 1e-12,
    theta_rad: float = 0.3,
    distance_m: float = 1.5,
    gain_per_s: float = 2.0,
) -> FinitenessCheck:
    """Factored versus plain stereographic task at 1 + y3 = one_plus_y3 (0 allowed)."""
    q = robot.check_joints(np.asarray(q_rad, dtype=float))
    p = target_behind_camera(robot, q, theta_rad, one_plus_y3, distance_m)
    los = line_of_sight(robot.camera_state(q), p)
    c = 1.0 + float(los.y[2])
    terms, qd = _terms(StereographicFactoredTask(), los, gain_per_s)
    f_finite = bool(np.all(np.isfinite(terms.error)) and np.all(np.isfinite(terms.jacobian))
                    and np.all(np.isfinite(qd)))
    try:
        StereographicTask().evaluate(los)
        message = ""
    except StereotrackError as exc:
        message = str(exc)
    y1, y2, c64 = np.float64(los.y[0]), np.float64(los.y[1]), np.float64(c)
    with np.errstate(all="ignore"):
        psi = np.array([2.0 * y1 / c64, 2.0 * y2 / c64])
        dpsi = np.array([[2.0 / c64, 0.0, -2.0 * y1 / (c64 * c64)],
                         [0.0, 2.0 / c64, -2.0 * y2 / (c64 * c64)]])
        Jt = dpsi @ los.dy_dq
        gram = Jt @ Jt.T
        try:
            qd_raw = Jt.T @ np.linalg.solve(gram, -gain_per_s * psi)
        except np.linalg.LinAlgError:
            qd_raw = np.full(q.size, np.nan)
        raw_finite = bool(all(np.all(np.isfinite(a)) for a in (psi, dpsi, Jt, gram, qd_raw)))
        rel = float(np.linalg.norm(qd_raw - qd) / np.linalg.norm(qd)) if raw_finite \
            else float("nan")
        return FinitenessCheck(
            c, f_finite, float(np.linalg.norm(qd)), float(np.max(np.abs(terms.jacobian))),
            message, float(np.max(np.abs(psi))), float(np.max(np.abs(dpsi))),
            float(np.max(np.abs(gram))), raw_finite, rel,
        )
