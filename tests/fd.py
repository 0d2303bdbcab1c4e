"""The shared finite-difference Jacobian checker of the test suite.

Every analytic Jacobian in the package is checked against central differences, by default the
fourth-order stencil

    df/dx_i ~ (-f(x + 2h e_i) + 8 f(x + h e_i) - 8 f(x - h e_i) + f(x - 2h e_i)) / (12 h)

(truncation O(h^4), round-off O(eps |f| / h)); ``order=2`` gives (f(x + h) - f(x - h)) / (2h).
The step is the caller's: the default 1e-3 suits joint angles (rad) and target positions (m) of
order one; near a degenerate point at distance s (a target 1e-3 m from the camera, a line of
sight 1e-4 rad from a projection point) it must be well below s, see :func:`step_for`. Near the
stereographic projection point the round-off of 1 + y3 (absolute 1e-16, relative 1e-16 / c)
dominates, which is why a larger step with the high-order stencil is used.

* :func:`fd_jacobian_q`: columns are joint perturbations q + h e_i.
* :func:`fd_jacobian_p`: columns are target perturbations p + h e_i (world, metres).
* :func:`fd_angular_jacobian_q`: the angular velocity Jacobian (world) of a rotation-valued
  R(q) from log(R(q + h e_i) R(q - h e_i)^T) / (2 h), via :func:`rotation_log`.
* :func:`assert_jacobian_close`: compares with a tolerance relative to the largest entry.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

__all__ = [
    "assert_jacobian_close",
    "fd_angular_jacobian_q",
    "fd_jacobian",
    "fd_jacobian_p",
    "fd_jacobian_q",
    "rotation_log",
    "step_for",
]

DEFAULT_STEP = 1e-3
DEFAULT_ORDER = 4


def step_for(scale: float, order: int = DEFAULT_ORDER) -> float:
    """A difference step well below ``scale``, the distance to the nearest degenerate point."""
    if order == 4:
        return min(DEFAULT_STEP, 1e-2 * scale)
    return min(1e-6, 1e-3 * scale)


def _central(g: Callable[[float], np.ndarray], h: float, order: int) -> np.ndarray:
    """d/dt g(t) at t = 0 from g(+-h) (and g(+-2h))."""
    if order == 2:
        return (g(h) - g(-h)) / (2.0 * h)
    if order == 4:
        return (8.0 * (g(h) - g(-h)) - (g(2.0 * h) - g(-2.0 * h))) / (12.0 * h)
    raise ValueError(f"order must be 2 or 4, got {order}")


def fd_jacobian(
    f: Callable[[np.ndarray], np.ndarray],
    x0: np.ndarray,
    h: float = DEFAULT_STEP,
    order: int = DEFAULT_ORDER,
) -> np.ndarray:
    """Central-difference Jacobian of a vector function f at x0: shape (len(f(x0)), len(x0))."""
    x0 = np.asarray(x0, dtype=float)
    cols = []
    for i in range(x0.size):
        e = np.zeros_like(x0)
        e[i] = 1.0
        cols.append(_central(lambda t, e=e: np.asarray(f(x0 + t * e), float), h, order))
    return np.stack(cols, axis=-1)


def fd_jacobian_q(
    f: Callable[[np.ndarray], np.ndarray],
    q_rad: np.ndarray,
    h: float = DEFAULT_STEP,
    order: int = DEFAULT_ORDER,
) -> np.ndarray:
    """d f / d q by central differences on the joints."""
    return fd_jacobian(f, q_rad, h, order)


def fd_jacobian_p(
    f: Callable[[np.ndarray], np.ndarray],
    p_world_m: np.ndarray,
    h: float = DEFAULT_STEP,
    order: int = DEFAULT_ORDER,
) -> np.ndarray:
    """d f / d p by central differences on the target position (world, metres)."""
    return fd_jacobian(f, p_world_m, h, order)


def rotation_log(R: np.ndarray) -> np.ndarray:
    """The rotation vector w (axis times angle, angle < pi) with exp(S(w)) = R.

    The angle is atan2(|vee(R - R^T)| / 2, (tr R - 1) / 2), accurate for small angles (where
    acos((tr R - 1) / 2) loses half the digits).
    """
    v = 0.5 * np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])
    s = float(np.linalg.norm(v))
    c = 0.5 * (float(np.trace(R)) - 1.0)
    angle = float(np.arctan2(s, c))
    if s < 1e-300:
        return np.zeros(3)
    return v * (angle / s)


def fd_angular_jacobian_q(
    rotation: Callable[[np.ndarray], np.ndarray],
    q_rad: np.ndarray,
    h: float = DEFAULT_STEP,
    order: int = DEFAULT_ORDER,
) -> np.ndarray:
    """World angular-velocity Jacobian of R(q): R_dot R^T = S(w), w = J_w q_dot.

    g(t) = log(R(q + t e_i) R(q - t e_i)^T) is odd in t, g(t) = 2 t w + O(t^3), so
    g(h) / (2h) is second order and (8 g(h) - g(2h)) / (12 h) fourth order.
    """
    q_rad = np.asarray(q_rad, dtype=float)
    cols = []
    for i in range(q_rad.size):
        e = np.zeros_like(q_rad)
        e[i] = 1.0

        def g(t, e=e):
            return rotation_log(rotation(q_rad + t * e) @ rotation(q_rad - t * e).T)

        if order == 2:
            cols.append(g(h) / (2.0 * h))
        elif order == 4:
            cols.append((8.0 * g(h) - g(2.0 * h)) / (12.0 * h))
        else:
            raise ValueError(f"order must be 2 or 4, got {order}")
    return np.stack(cols, axis=-1)


def assert_jacobian_close(
    J: np.ndarray,
    J_fd: np.ndarray,
    *,
    rtol: float = 1e-5,
    atol: float = 1e-8,
    label: str = "",
) -> None:
    """|J - J_fd| <= atol + rtol * max|J_fd| entrywise, with a readable failure message."""
    J = np.asarray(J, dtype=float)
    J_fd = np.asarray(J_fd, dtype=float)
    assert J.shape == J_fd.shape, f"{label}: shape {J.shape} vs finite differences {J_fd.shape}"
    assert np.all(np.isfinite(J)), f"{label}: non-finite analytic Jacobian\n{J}"
    scale = float(np.max(np.abs(J_fd))) if J_fd.size else 0.0
    tol = atol + rtol * scale
    err = float(np.max(np.abs(J - J_fd))) if J.size else 0.0
    assert err <= tol, (
        f"{label}: max |J - J_fd| = {err:.3e} > {tol:.3e} (max |J_fd| = {scale:.3e})\n"
        f"analytic:\n{J}\nfinite differences:\n{J_fd}"
    )
