"""Singularities of the stereographic task Jacobian (paper, Sections IV and VI, Proposition 1).

Conventions: world = the robot's base frame as loaded; J = [Jv; Jw] is the camera Jacobian in
world coordinates (:mod:`stereotrack.robot`); y is the unit line of sight in camera
coordinates, c = 1 + y3, d = |p - x| and k = 1/d.

The matrix E (eq 20, 21), with Jt = E N J and N = blockdiag(R^T, R^T):

    E = dPsi/dy [ (1/d) S(y)^2,  S(y) ] = (2/c) [[k v1^T,  v2^T],
                                                 [k v2^T, -v1^T]]

    v1 = [y1^2/c - 1, y1 y2/c, y1],   v2 = [y1 y2/c, y2^2/c - 1, y2]                 (eq 41)

{v1, v2, y} is a right-handed orthonormal basis (v1 x v2 = y) wherever c > 0, so the two
rows of E are orthogonal with the same norm: E E^T = (4/c^2)(1 + k^2) I, i.e. E has rank 2
and condition number 1 everywhere except at the projection point c = 0, where it is
undefined (:func:`view_matrix` raises there; :func:`factored_view_matrix` is c E, bounded).

Proposition 1 (eq 26), checked numerically rather than taken from the paper: if rank J = 5
with left null vector nu = [nu1; nu2] (nu^T J = 0), then Jt(q, p) has rank 1 for some p only
if nu1 is orthogonal to nu2, nu1 != 0 and nu2 != 0, and then only at

    p_s = x + (nu1 x nu2) / |nu1|^2,          |p_s - x| = |nu2| / |nu1|.              (eq 26)

The scale and sign of nu cancel. Geometrically, nu is the wrench reciprocal to every joint
screw (force nu1, moment nu2 about the camera centre); nu1 . nu2 = 0 says it is a pure force
along a line, and p_s is the foot of the perpendicular from the camera centre to that line.

Typos found in the paper (each checked by the tests): eq 20 and 21 put 1/|p - x| on the S(y)
block, it belongs on the S(y)^2 block (eq 17, 39); eq 44 reads "a Ek2 + b Ek2", it is
a Ek1 + b Ek2; eq 46 reads (a v2 - b v2), it is (a v2 - b v1); eq 53 has k where 1/k belongs
(eq 54 is right). The paper says the implication does not go both ways; we find that it does,
except when the line of sight to p_s is the projection point (y3 = -1, Jt undefined): with
eta_i = R^T nu_i, eq 45 is solved by a = v2 . eta2, b = -v1 . eta2, because p_s makes
eta1, eta2 orthogonal to y and right-handed with k = |eta1|/|eta2|. Every configuration the
search found (:mod:`stereotrack.analysis.singularity_search`) confirms it: sigma_min(Jt) is
at rounding level at p_s.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from stereotrack.errors import InvalidInputError, StereotrackError, TaskUndefinedError
from stereotrack.line_of_sight import line_of_sight
from stereotrack.robot import Robot
from stereotrack.tasks.stereographic import StereographicTask

__all__ = [
    "DEFAULT_ORTHOGONALITY_TOL",
    "DEFAULT_RANK_TOL",
    "SingularViewPoint",
    "ViewPointCheck",
    "factored_view_matrix",
    "numerical_rank",
    "singular_view_point",
    "tangent_basis",
    "task_jacobian_singular_values",
    "verify_singular_view_point",
    "view_matrix",
]

DEFAULT_RANK_TOL = 1e-8
"""A singular value of J below this times the largest one counts as zero (J in m and rad)."""

DEFAULT_ORTHOGONALITY_TOL = 1e-6
"""|cos angle(nu1, nu2)| below this counts as orthogonal."""

_UNDEFINED_BELOW = 1e-8  # same threshold as StereographicTask


def tangent_basis(y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """v1, v2 of eq 41; with y they form a right-handed orthonormal basis (v1 x v2 = y).

    Computed without the cancellation in 1 + y3 (as in the factored task); at the projection
    point itself (y1 = y2 = 0, y3 = -1) the limit depends on the approach angle and the theta = 0
    one is returned (v1 = e1, v2 = -e2).
    """
    y1, y2, y3 = float(y[0]), float(y[1]), float(y[2])
    s = y1 * y1 + y2 * y2
    if y3 >= 0.0:
        inv_c = 1.0 / (1.0 + y3)
    elif s > 0.0:
        inv_c = (1.0 - y3) / s
    else:
        return np.array([1.0, 0.0, 0.0]), np.array([0.0, -1.0, 0.0])
    v1 = np.array([y1 * y1 * inv_c - 1.0, y1 * y2 * inv_c, y1])
    v2 = np.array([y1 * y2 * inv_c, y2 * y2 * inv_c - 1.0, y2])
    return v1, v2


def factored_view_matrix(y: np.ndarray, distance_m: float) -> np.ndarray:
    """E~ = (1 + y3) E (eq 28, 31): 2 [[k v1^T, v2^T], [k v2^T, -v1^T]], shape (2, 6), bounded."""
    v1, v2 = tangent_basis(y)
    k = 1.0 / distance_m
    return 2.0 * np.array([np.concatenate((k * v1, v2)), np.concatenate((k * v2, -v1))])


def view_matrix(y: np.ndarray, distance_m: float) -> np.ndarray:
    """E of eq 20 (corrected, see the module docstring), shape (2, 6): Jt = E N J.

    Raises TaskUndefinedError where 1 + y3 < 1e-8 (the projection point), like the plain task.
    """
    c = 1.0 + float(y[2])
    if not c >= _UNDEFINED_BELOW:
        raise TaskUndefinedError("stereographic", f"E at the projection point (1 + y3 = {c:.3g})")
    return factored_view_matrix(y, distance_m) / c


def numerical_rank(J: np.ndarray, rank_tol: float = DEFAULT_RANK_TOL) -> tuple[int, np.ndarray]:
    """Numerical rank of J (singular values above rank_tol * sigma_max) and its singular values."""
    s = np.linalg.svd(J, compute_uv=False)
    if s.size == 0 or s[0] == 0.0:
        return 0, s
    return int(np.count_nonzero(s > rank_tol * s[0])), s


class SingularViewPoint(NamedTuple):
    """Proposition 1 at one configuration."""

    jacobian_rank: int
    jacobian_singular_values: np.ndarray
    """Of J (6 x n), descending."""
    x_world_m: np.ndarray
    """Camera centre."""
    nu: np.ndarray | None
    """Unit left null vector [nu1; nu2] of J when rank J = 5 (sign arbitrary), else None."""
    cos_nu1_nu2: float
    """nu1 . nu2 / (|nu1| |nu2|); nan when rank J != 5 or nu1 or nu2 vanishes."""
    view_point_m: np.ndarray | None
    """p_s of eq 26, or None."""
    distance_m: float
    """|p_s - x| = |nu2|/|nu1| (nan without p_s)."""
    reason: str
    """Why there is no p_s ("" when there is one)."""


def _camera_jacobian(robot: Robot, q_rad: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    state = robot.camera_state(q_rad)
    return state.x_world_m, state.J_world


def singular_view_point(
    robot: Robot,
    q_rad: np.ndarray,
    *,
    rank_tol: float = DEFAULT_RANK_TOL,
    orthogonality_tol: float = DEFAULT_ORTHOGONALITY_TOL,
) -> SingularViewPoint:
    """The unique view point p_s of eq 26 at q, when Proposition 1 gives one.

    None (with the reason) unless rank J = 5, nu1 != 0, nu2 != 0 and
    |cos angle(nu1, nu2)| < orthogonality_tol. Needs a 6-row J with n >= 5 joints.
    """
    q = np.asarray(q_rad, dtype=float)
    if q.shape != (robot.n_joints,) or not np.all(np.isfinite(q)):
        raise InvalidInputError("q_rad", f"{robot.n_joints} finite joint values", f"{q.tolist()}")
    x, J = _camera_jacobian(robot, q)
    rank, s = numerical_rank(J, rank_tol)
    nan = float("nan")
    if rank != 5:
        why = "rank J = 6: Jt has rank 2 for every p" if rank == 6 else \
            f"rank J = {rank}: Proposition 1 needs rank 5"
        return SingularViewPoint(rank, s, x, None, nan, None, nan, why)
    U = np.linalg.svd(J, full_matrices=True)[0]
    nu = U[:, 5].copy()
    nu1, nu2 = nu[:3], nu[3:]
    n1, n2 = float(np.linalg.norm(nu1)), float(np.linalg.norm(nu2))
    tiny = 1e-12
    if n1 < tiny or n2 < tiny:
        which = "nu1" if n1 < tiny else "nu2"
        return SingularViewPoint(rank, s, x, nu, nan, None, nan,
                                 f"{which} = 0: Jt has rank 2 for every p")
    cos12 = float(nu1 @ nu2) / (n1 * n2)
    if abs(cos12) >= orthogonality_tol:
        return SingularViewPoint(rank, s, x, nu, cos12, None, nan,
                                 f"nu1 not orthogonal to nu2 (cos = {cos12:.3g})")
    p_s = x + np.cross(nu1, nu2) / (n1 * n1)
    return SingularViewPoint(rank, s, x, nu, cos12, p_s, n2 / n1, "")


def task_jacobian_singular_values(
    robot: Robot, q_rad: np.ndarray, p_world_m: np.ndarray
) -> np.ndarray | None:
    """Singular values (2,) of the stereographic Jt(q, p) (StereographicTask), None if undefined."""
    try:
        los = line_of_sight(robot.camera_state(q_rad), np.asarray(p_world_m, dtype=float))
        Jt = StereographicTask().evaluate(los).jacobian
    except StereotrackError:
        return None
    return np.linalg.svd(Jt, compute_uv=False)


class ViewPointCheck(NamedTuple):
    """sigma_min(Jt) at p_s and around it (the singularity is isolated in p)."""

    sigma_min_at_view_point: float
    """nan when Jt is undefined at p_s (p_s at the projection point)."""
    sigma_max_at_view_point: float
    y3_at_view_point: float
    """1: p_s straight ahead of the camera; -1: straight behind (the projection point)."""
    perturbation_m: float
    sigma_min_perturbed_p_min: float
    """Smallest sigma_min(Jt(q_s, p_s + perturbation_m u)) over the random unit u."""
    perturbation_rad: float
    sigma_min_perturbed_q_min: float
    """Smallest sigma_min(Jt(q_s + perturbation_rad w, p_s)) over the random unit w."""
    n_directions: int


def _sigma_min(robot: Robot, q: np.ndarray, p: np.ndarray) -> float:
    s = task_jacobian_singular_values(robot, q, p)
    return float("nan") if s is None else float(s[-1])


def verify_singular_view_point(
    robot: Robot,
    q_rad: np.ndarray,
    view_point_m: np.ndarray,
    *,
    perturbation_m: float = 0.01,
    perturbation_rad: float = 0.01,
    n_directions: int = 16,
    seed: int = 0,
) -> ViewPointCheck:
    """sigma_min of Jt at (q_s, p_s), and its smallest value over random perturbations of p_s
    (by perturbation_m) and of q_s (by perturbation_rad): zero at p_s, clearly not around it."""
    q = np.asarray(q_rad, dtype=float)
    p = np.asarray(view_point_m, dtype=float)
    s = task_jacobian_singular_values(robot, q, p)
    x, R = robot.camera_pose(q)
    u = p - x
    y3 = float((R.T @ u)[2] / np.linalg.norm(u))
    rng = np.random.default_rng(seed)
    dirs_p = rng.normal(size=(n_directions, 3))
    dirs_p /= np.linalg.norm(dirs_p, axis=1, keepdims=True)
    dirs_q = rng.normal(size=(n_directions, q.size))
    dirs_q /= np.linalg.norm(dirs_q, axis=1, keepdims=True)
    sp = [_sigma_min(robot, q, p + perturbation_m * d) for d in dirs_p]
    sq = [_sigma_min(robot, q + perturbation_rad * d, p) for d in dirs_q]
    nan = float("nan")
    return ViewPointCheck(
        nan if s is None else float(s[-1]), nan if s is None else float(s[0]), y3,
        perturbation_m, float(np.nanmin(sp)) if np.any(np.isfinite(sp)) else nan,
        perturbation_rad, float(np.nanmin(sq)) if np.any(np.isfinite(sq)) else nan,
        n_directions,
    )
