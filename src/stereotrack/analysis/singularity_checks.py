"""Numerical checks of Sections IV, VI and Proposition 1, for the report's section 4.

* :func:`direct_view_matrices`: E of eq 20 (1/|p - x| on the S(y)^2 block, where eq 17 puts it)
  straight from its definition, for many lines of sight at once;
* :func:`converse_trials`: the converse of Proposition 1 on random rank-5 Jacobians;
* :func:`isolation_profile`: sigma_min(Jt) along a line through a singular view point p_s.
"""

from __future__ import annotations

import math

import numpy as np

from stereotrack.analysis.projection_point import eq32_limit
from stereotrack.analysis.singularity import factored_view_matrix, task_jacobian_singular_values
from stereotrack.line_of_sight import line_of_sight
from stereotrack.robot import CameraState, Robot
from stereotrack.tasks import StereographicFactoredTask, StereographicTask

__all__ = [
    "converse_trials",
    "direct_view_matrices",
    "factored_condition",
    "factored_rank_ratios",
    "forearm_miss_m",
    "isolation_profile",
    "jt_bound_ratio",
    "shoulder_singular_q",
    "unit_y",
]


def direct_view_matrices(y: np.ndarray, distance_m: np.ndarray) -> np.ndarray:
    """E = dPsi/dy [k S(y)^2, S(y)] (eq 16, 20 corrected) for rows y (m, 3): shape (m, 2, 6).

    Straight from the definition, without the basis v1, v2 of eq 41 (so it checks eq 21).
    """
    y1, y2, y3 = y[:, 0], y[:, 1], y[:, 2]
    c = 1.0 + y3
    m = y.shape[0]
    dpsi = np.zeros((m, 2, 3))
    dpsi[:, 0, 0] = dpsi[:, 1, 1] = 2.0 / c
    dpsi[:, 0, 2] = -2.0 * y1 / (c * c)
    dpsi[:, 1, 2] = -2.0 * y2 / (c * c)
    S = np.zeros((m, 3, 3))
    S[:, 0, 1], S[:, 0, 2], S[:, 1, 2] = -y3, y2, -y1
    S[:, 1, 0], S[:, 2, 0], S[:, 2, 1] = y3, -y2, y1
    blocks = np.concatenate([(S @ S) / distance_m[:, None, None], S], axis=2)
    return dpsi @ blocks


def unit_y(c: float, theta: float) -> np.ndarray:
    """The unit line of sight with 1 + y3 = c at azimuth theta."""
    s = math.sqrt(c * (2.0 - c))
    return np.array([s * math.cos(theta), s * math.sin(theta), c - 1.0])


def _random_rotation(rng: np.random.Generator) -> np.ndarray:
    Q, R = np.linalg.qr(rng.normal(size=(3, 3)))
    Q = Q * np.sign(np.diag(R))
    return Q if np.linalg.det(Q) > 0 else -Q


def converse_trials(n_trials: int, seed: int = 0, *, orthogonal: bool = True) -> np.ndarray:
    """sigma_min/sigma_max of the stereographic Jt at p = x + nu1 x nu2 / |nu1|^2 (eq 26) for
    random cameras (x, R) and rank-5 Jacobians J = (I - nu nu^T) A, A random 6 x n (n = 5, 6, 7).

    With ``orthogonal`` nu2 is made orthogonal to nu1 (Proposition 1's form): the converse says
    the ratio is zero. Without, eq 26 is applied anyway (the negative control). Trials whose p
    falls within 1 + y3 < 1e-6 of the projection point are left out (nan).
    """
    rng = np.random.default_rng(seed)
    task = StereographicTask()
    out = np.full(n_trials, np.nan)
    for i in range(n_trials):
        nu1, nu2 = rng.normal(size=3), rng.normal(size=3)
        if orthogonal:
            nu2 -= (nu2 @ nu1) / (nu1 @ nu1) * nu1
        nu = np.concatenate([nu1, nu2])
        nu /= np.linalg.norm(nu)
        n = 5 + i % 3
        A = rng.normal(size=(6, n))
        J = A - np.outer(nu, nu @ A)
        x, R = rng.normal(size=3), _random_rotation(rng)
        p = x + np.cross(nu[:3], nu[3:]) / (nu[:3] @ nu[:3])
        los = line_of_sight(CameraState(x, R, J), p)
        if 1.0 + los.y[2] < 1e-6:
            continue
        s = np.linalg.svd(task.evaluate(los).jacobian, compute_uv=False)
        out[i] = s[-1] / s[0]
    return out


def isolation_profile(robot: Robot, q_rad: np.ndarray, p_s: np.ndarray, direction: np.ndarray,
                      offsets_m: np.ndarray) -> np.ndarray:
    """sigma_min(Jt(q_s, p_s + t u)) for the offsets t (nan where Jt is undefined)."""
    u = direction / np.linalg.norm(direction)
    out = np.full(offsets_m.size, np.nan)
    for i, t in enumerate(offsets_m):
        s = task_jacobian_singular_values(robot, q_rad, p_s + t * u)
        if s is not None:
            out[i] = s[-1]
    return out


def shoulder_singular_q(robot: Robot) -> np.ndarray:
    """A2 with the wrist centre on axis 1 (A1 = 0, so its x = 0), by bisection."""

    def wx(a2_deg: float) -> float:
        return float(robot.frame_positions(np.radians([0, a2_deg, 60, 30, 45, 0]))["link_5"][0])

    lo, hi = -140.0, -125.0
    for _ in range(80):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if wx(mid) * wx(lo) > 0 else (lo, mid)
    return np.radians([0, lo, 60, 30, 45, 0])


def factored_condition(y: np.ndarray, distance_m: np.ndarray) -> float:
    """max condition number of E~ = (1 + y3) E (factored_view_matrix, eq 28, 41) over rows."""
    s = np.linalg.svd(np.array([factored_view_matrix(yi, di) for yi, di in zip(y, distance_m,
                                                                                strict=True)]),
                      compute_uv=False)
    return float((s[:, 0] / s[:, 1]).max())


def jt_bound_ratio(robot: Robot, n: int, rng: np.random.Generator) -> float:
    """min over random (q, p) of sigma_min(Jt) / (sigma_E sigma_min(J)); >= 1 by Section VI."""
    task = StereographicTask()
    worst = math.inf
    for _ in range(n):
        q = rng.uniform(robot.lower_rad, robot.upper_rad)
        cam = robot.camera_state(q)
        p = cam.x_world_m + rng.normal(size=3) * rng.uniform(0.3, 3.0)
        los = line_of_sight(cam, p)
        c = 1.0 + float(los.y[2])
        if c < 1e-3:
            continue
        sigma_e = 2.0 * math.sqrt(1.0 + 1.0 / los.distance_m**2) / c
        s_j = float(np.linalg.svd(cam.J_world, compute_uv=False)[-1])
        s_t = float(np.linalg.svd(task.evaluate(los).jacobian, compute_uv=False)[-1])
        worst = min(worst, s_t / (sigma_e * s_j))
    return worst


def factored_rank_ratios(robot: Robot, q: np.ndarray, p_s: np.ndarray
                                  ) -> tuple[float, float]:
    """sigma_min/sigma_max of the factored task's Jt~ = E~ N J at p_s, and the largest over 12
    approach angles theta of that of E~lim(theta) N J (eq 32): both rank 1 if the converse holds.
    """
    cam = robot.camera_state(q)
    RT = cam.R_world_camera.T
    NJ = np.vstack([RT @ cam.J_world[:3], RT @ cam.J_world[3:]])
    d = float(np.linalg.norm(p_s - cam.x_world_m))
    lim = [np.linalg.svd(eq32_limit(th, d) @ NJ, compute_uv=False) for th in
           np.linspace(0.0, np.pi, 12, endpoint=False)]
    task = np.linalg.svd(StereographicFactoredTask().evaluate(line_of_sight(cam, p_s)).jacobian,
                         compute_uv=False)
    return float(task[-1] / task[0]), max(float(v[-1] / v[0]) for v in lim)


def forearm_miss_m(robot: Robot, q: np.ndarray) -> float:
    """Distance from the forearm axis (axis 4) to the point where L23 crosses axis 1."""
    pos = robot.frame_positions(q)
    pts = [pos[f"link_{i}"] for i in range(1, 5)]
    axes = robot.camera_state(q).J_world[3:].T
    d23 = pts[2] - pts[1]
    # closest points of axis 1 (pts[0] + s a1) and L23 (pts[1] + t d23): they meet
    A = np.column_stack([axes[0], -d23])
    s, t = np.linalg.lstsq(A, pts[1] - pts[0], rcond=None)[0]
    cross = 0.5 * (pts[0] + s * axes[0] + pts[1] + t * d23)
    r = cross - pts[3]
    return float(np.linalg.norm(r - (r @ axes[3]) * axes[3]))
