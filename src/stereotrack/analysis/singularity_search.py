"""A numerical search for configurations with a singular view point (Proposition 1, eq 26).

For a 6-joint arm the singular configurations are the zeros of det J (J square; det J does not
depend on where J is referred to or in which axes). The search works in two stages:

1. Seeded random configurations within the joint range; along each joint coordinate, the sign
   changes of det J on a grid are refined to a root (rank J = 5 there, generically).
2. At each singular q_s: if nu1 is orthogonal to nu2 it is kept. Otherwise the search moves
   along the singular set: one other joint k is scanned while the root in the first joint is
   re-solved, and the sign changes of cos angle(nu1, nu2) are refined to a root.

Every result carries p_s and the check of :func:`verify_singular_view_point`. The kind of
singularity is named for arms with a spherical wrist (axes 4, 5, 6 through one point W):
``wrist`` (axes 4, 5, 6 angular velocities dependent), ``elbow`` (W in the plane of the
parallel axes 2 and 3), ``shoulder`` (W on axis 1), joined with "+" when several hold.

What the search finds on the KR 16-2 (tests/test_singularity.py checks each description; that
there are no others follows from asking which lines meet all five independent joint axes, the
pure forces reciprocal to them): the left null vector is a pure force (nu1 . nu2 = 0), so a
p_s exists, in these families only:

* elbow (A3 = -2.99 deg: W on the line L23 through the origins of axes 2 and 3), always: the
  force acts along L23 and p_s is the foot of the perpendicular from the camera to L23;
* shoulder (W on axis 1), always: the force acts through W parallel to axis 2;
* wrist (A5 = 0) only (a) at A4 = +-90 deg (mod 180): the force acts along L23 again;
  (b) at A4 = 0 or 180 deg: the force is parallel to axis 2 through the point where the
  forearm axis crosses axis 1, and p_s is that point, on the view axis (y3 = +1, the camera
  looks at it, or y3 = -1, the projection point, where Jt itself is undefined); (c) when the
  forearm axis passes through the point where L23 crosses axis 1 (any A4).

Elsewhere on A5 = 0 nu1 . nu2 != 0 and Jt keeps rank 2 for every target. In every case found
except (b) p_s lies in the camera's rear half-space (y3 < 0), out of the way of a camera that
is tracking its target (y3 near 1); family (b) puts it straight ahead on the view axis.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import NamedTuple

import numpy as np
import pinocchio as pin

from stereotrack.analysis.singularity import (
    DEFAULT_ORTHOGONALITY_TOL,
    singular_view_point,
    verify_singular_view_point,
)
from stereotrack.errors import InvalidInputError
from stereotrack.robot import Robot

__all__ = ["SingularConfiguration", "classify_singularity", "find_singular_configurations"]

_ROOT_TOL_RAD = 1e-15


class SingularConfiguration(NamedTuple):
    """A configuration with rank J = 5 and its singular view point p_s (eq 26)."""

    q_rad: np.ndarray
    kind: str
    """"wrist", "elbow", "shoulder" or combinations, "other" (see the module docstring)."""
    jacobian_rank: int
    cos_nu1_nu2: float
    x_world_m: np.ndarray
    view_point_m: np.ndarray
    distance_m: float
    """|p_s - x|."""
    y3_at_view_point: float
    """-1: p_s straight behind the camera (the projection point; Jt undefined there)."""
    sigma_min_at_view_point: float
    """Of the stereographic Jt at (q_s, p_s); nan where Jt is undefined."""
    sigma_max_at_view_point: float
    sigma_min_perturbed_p_min: float
    """Smallest sigma_min(Jt) with p_s moved by 1 cm in random directions."""
    sigma_min_perturbed_q_min: float
    """Smallest sigma_min(Jt) with q_s moved by 0.01 rad in random directions."""


def _find_root(f: Callable[[float], float], a: float, b: float, fa: float, fb: float) -> float:
    """A root of f in [a, b] with f(a) f(b) < 0 (Illinois regula falsi; bisection if it stalls)."""
    side = 0
    for i in range(200):
        if abs(b - a) <= _ROOT_TOL_RAD * max(1.0, abs(a), abs(b)):
            break
        c = (fa * b - fb * a) / (fa - fb) if i % 8 != 7 else 0.5 * (a + b)
        if not (min(a, b) < c < max(a, b)):
            c = 0.5 * (a + b)
        fc = f(c)
        if fc == 0.0 or not np.isfinite(fc):
            return c
        if fc * fb > 0:
            b, fb = c, fc
            if side == -1:
                fa *= 0.5
            side = -1
        else:
            a, fa = c, fc
            if side == 1:
                fb *= 0.5
            side = 1
    return a if abs(fa) < abs(fb) else b


def _det(robot: Robot, q: np.ndarray) -> float:
    return float(np.linalg.det(robot.camera_state(q).J_world))


def _with(q: np.ndarray, j: int, value: float) -> np.ndarray:
    out = q.copy()
    out[j] = value
    return out


def _roots_along(robot: Robot, f: Callable[[np.ndarray], float], q: np.ndarray, j: int,
                 grid: int) -> list[np.ndarray]:
    """Configurations q with q_j at the sign changes of f along joint j's range."""
    ts = np.linspace(robot.lower_rad[j], robot.upper_rad[j], grid)
    vals = np.array([f(_with(q, j, t)) for t in ts])
    out = []
    for i in np.flatnonzero(np.sign(vals[:-1]) * np.sign(vals[1:]) < 0):
        t = _find_root(lambda s: f(_with(q, j, s)), ts[i], ts[i + 1], vals[i], vals[i + 1])
        out.append(_with(q, j, t))
    return out


def _resolve_det_root(robot: Robot, q: np.ndarray, j: int) -> np.ndarray | None:
    """Move q_j to the nearest root of det J, starting from q_j (None if none nearby)."""
    t0 = float(q[j])
    f0 = _det(robot, q)
    if f0 == 0.0:
        return q
    for k in range(14):
        delta = 1e-6 * 4.0**k
        for t in (t0 - delta, t0 + delta):
            if not (robot.lower_rad[j] <= t <= robot.upper_rad[j]):
                continue
            ft = _det(robot, _with(q, j, t))
            if ft * f0 <= 0:
                r = _find_root(lambda s: _det(robot, _with(q, j, s)), t0, t, f0, ft)
                return _with(q, j, r)
    return None


def _cos_nu(robot: Robot, q: np.ndarray) -> float:
    """cos angle(nu1, nu2) of the smallest left singular vector (rank-5 continuation)."""
    U = np.linalg.svd(robot.camera_state(q).J_world)[0]
    nu1, nu2 = U[:3, -1], U[3:, -1]
    return float(nu1 @ nu2) / max(float(np.linalg.norm(nu1) * np.linalg.norm(nu2)), 1e-300)


def _joint_axes(robot: Robot, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Points on (rows of (n, 3)) and unit directions of the joint axes, world coordinates."""
    data = robot.model.createData()
    pin.forwardKinematics(robot.model, data, q)
    R_wb, t_wb = robot.T_world_base[:3, :3], robot.T_world_base[:3, 3]
    points = np.array([R_wb @ data.oMi[i + 1].translation + t_wb for i in range(robot.n_joints)])
    axes = robot.camera_state(q).J_world[3:].T.copy()
    return points, axes


def classify_singularity(robot: Robot, q_rad: np.ndarray, tol: float = 1e-6) -> str:
    """Name a singularity of a 6R arm with a spherical wrist (see the module docstring)."""
    q = np.asarray(q_rad, dtype=float)
    points, axes = _joint_axes(robot, q)
    kinds = []
    if np.linalg.svd(axes[3:6].T, compute_uv=False)[-1] < tol:
        kinds.append("wrist")
    W = points[4]
    n23 = np.cross(axes[1], points[2] - points[1])
    if np.linalg.norm(n23) > tol and abs((W - points[1]) @ n23) / np.linalg.norm(n23) < tol:
        kinds.append("elbow")
    r = W - points[0]
    if np.linalg.norm(r - (r @ axes[0]) * axes[0]) < tol:
        kinds.append("shoulder")
    return "+".join(kinds) if kinds else "other"


def _result(robot: Robot, q: np.ndarray, orthogonality_tol: float) -> SingularConfiguration | None:
    sv = singular_view_point(robot, q, orthogonality_tol=orthogonality_tol)
    if sv.view_point_m is None:
        return None
    check = verify_singular_view_point(robot, q, sv.view_point_m)
    return SingularConfiguration(
        q, classify_singularity(robot, q), sv.jacobian_rank, sv.cos_nu1_nu2, sv.x_world_m,
        sv.view_point_m, sv.distance_m, check.y3_at_view_point, check.sigma_min_at_view_point,
        check.sigma_max_at_view_point, check.sigma_min_perturbed_p_min,
        check.sigma_min_perturbed_q_min,
    )


def _in_range(robot: Robot, q: np.ndarray) -> bool:
    return bool(np.all(q >= robot.lower_rad) and np.all(q <= robot.upper_rad))


def find_singular_configurations(
    robot: Robot,
    *,
    n_samples: int = 8,
    seed: int = 0,
    grid: int = 48,
    orthogonality_tol: float = DEFAULT_ORTHOGONALITY_TOL,
    max_results: int | None = None,
) -> list[SingularConfiguration]:
    """Singular configurations (rank J = 5) with a singular view point p_s, by the two stages
    of the module docstring, from ``n_samples`` seeded random configurations."""
    if robot.n_joints != 6:
        raise InvalidInputError("robot", "a 6-joint arm (det J is the singularity test)",
                                f"{robot.n_joints} joints")
    if n_samples < 1 or grid < 3:
        raise InvalidInputError("n_samples, grid", ">= 1 and >= 3", f"{n_samples}, {grid}")
    rng = np.random.default_rng(seed)
    found: list[SingularConfiguration] = []
    seen = np.empty((64, 6))  # found[i].q_rad in rows 0..len(found)-1: one array compare a test
    det = lambda q: _det(robot, q)  # noqa: E731
    for _ in range(n_samples):
        q0 = rng.uniform(robot.lower_rad, robot.upper_rad)
        for j in range(6):
            for q_s in _roots_along(robot, det, q0, j, grid):
                if abs(_cos_nu(robot, q_s)) < orthogonality_tol:
                    candidates = [q_s]
                else:
                    candidates = _continue_along_singular_set(robot, q_s, j, grid,
                                                              orthogonality_tol)
                for q in candidates:
                    rows = seen[:len(found)]
                    if bool(np.any(np.all(np.abs(rows - q) <= 1e-9, axis=1))):
                        continue
                    r = _result(robot, q, orthogonality_tol)
                    if r is not None:
                        if len(found) == seen.shape[0]:
                            seen = np.vstack([seen, np.empty_like(seen)])
                        seen[len(found)] = q
                        found.append(r)
                        if max_results is not None and len(found) >= max_results:
                            return found
    return found


def _continue_along_singular_set(robot: Robot, q_s: np.ndarray, j: int, grid: int,
                                 orthogonality_tol: float) -> list[np.ndarray]:
    """Roots of cos angle(nu1, nu2) along each other joint k, staying on det J = 0 via q_j."""
    out = []

    def on_set(q: np.ndarray) -> np.ndarray | None:
        return _resolve_det_root(robot, q, j)

    for k in range(6):
        if k == j:
            continue
        ts = np.linspace(robot.lower_rad[k], robot.upper_rad[k], grid)
        prev_q: np.ndarray | None = None
        prev_g = float("nan")
        for t in ts:
            q = on_set(_with(q_s if prev_q is None else prev_q, k, t))
            g = float("nan") if q is None else _cos_nu(robot, q)
            if q is not None and prev_q is not None and np.isfinite(prev_g) and g * prev_g < 0:
                a_q = prev_q

                def g_of(s: float, a_q: np.ndarray = a_q, k: int = k) -> float:
                    qq = on_set(_with(a_q, k, s))
                    return float("nan") if qq is None else _cos_nu(robot, qq)

                r = _find_root(g_of, float(prev_q[k]), float(t), prev_g, g)
                q_r = on_set(_with(a_q, k, r))
                if q_r is not None and _in_range(robot, q_r) and \
                        abs(_cos_nu(robot, q_r)) < orthogonality_tol:
                    out.append(q_r)
            prev_q, prev_g = (q, g) if q is not None else (prev_q, prev_g)
    return out
