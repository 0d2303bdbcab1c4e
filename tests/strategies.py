"""Hypothesis strategies shared by the tests: configurations, targets, near-degenerate cases.

All strategies use the shipped KR 16-2 (``kr16_2``, camera = tool0, base at the cell origin),
loaded once (:func:`robot`). Targets are placed relative to the camera: a target at distance d
in the camera-frame direction y is p = x + d R y, so the line of sight the task sees is y
(to rounding). A direction at angle theta from the view axis e3 and azimuth phi is

    y = (sin theta cos phi, sin theta sin phi, cos theta).

Near-degenerate families (each where some map of the package is singular or close to it):

* :func:`near_camera_cases`: the target 1e-3 m (by default) from the camera.
* :func:`near_antipode_cases`: y3 = -1 + c, c small (1e-12 .. 1e-4 by default): the
  stereographic projection point, target (nearly) straight behind.
* :func:`near_camera_plane_cases`: y3 = +-delta, small: the perspective task's singular set.
* :func:`vertical_view_configs`: the camera looking straight down or up, optionally tilted by a
  small angle: the world-frame tasks' singular set (with A4 = 0 the pitch joints A2, A3, A5
  share an axis and the view axis is vertical when A2 + A3 + A5 = +-pi/2).
* :func:`wrist_singular_configs`: A5 = 0 (A4 and A6 aligned, the camera Jacobian has rank 5).
"""

from __future__ import annotations

import functools
import math
from typing import NamedTuple

import numpy as np
from hypothesis import strategies as st

from stereotrack import CameraState, Robot, load_robot

__all__ = [
    "Case",
    "camera_at_origin",
    "cases",
    "direction_at",
    "joint_configs",
    "log_uniform",
    "near_antipode_cases",
    "near_camera_cases",
    "near_camera_plane_cases",
    "robot",
    "target_at",
    "vertical_view_configs",
    "world_target_at",
    "wrist_singular_configs",
]


@functools.cache
def robot() -> Robot:
    """The KR 16-2 with camera = tool0 (loaded once per test session)."""
    return load_robot("kr16_2")


class Case(NamedTuple):
    """A configuration and a target placed relative to its camera."""

    q_rad: np.ndarray
    p_world_m: np.ndarray
    y: np.ndarray
    """The intended line of sight in camera coordinates."""
    distance_m: float


def log_uniform(lo: float, hi: float) -> st.SearchStrategy[float]:
    """Floats spread evenly in log10 between lo and hi (0 < lo < hi)."""
    return st.floats(math.log10(lo), math.log10(hi)).map(lambda e: 10.0**e)


def direction_at(theta_rad: float, phi_rad: float) -> np.ndarray:
    """Unit vector at angle theta from e3 and azimuth phi (camera coordinates)."""
    s = math.sin(theta_rad)
    return np.array([s * math.cos(phi_rad), s * math.sin(phi_rad), math.cos(theta_rad)])


def target_at(q_rad: np.ndarray, y: np.ndarray, distance_m: float) -> np.ndarray:
    """p = x + d R y: the target seen along camera-frame direction y at distance d."""
    x, R = robot().camera_pose(q_rad)
    return x + distance_m * (R @ y)


def world_target_at(q_rad: np.ndarray, u_world: np.ndarray, distance_m: float) -> np.ndarray:
    """p = x + d u: the target along world direction u at distance d from the camera."""
    x, _ = robot().camera_pose(q_rad)
    return x + distance_m * np.asarray(u_world, dtype=float)


def camera_at_origin(q_rad: np.ndarray) -> CameraState:
    """The robot's camera Jacobian at q with the camera frame replaced by the identity at the
    origin: a target p then has y = p / |p| exactly, e.g. exactly (0, 0, -1) or y3 = 0."""
    return CameraState(np.zeros(3), np.eye(3), robot().camera_state(q_rad).J_world)


def _joint(i: int, margin_rad: float) -> st.SearchStrategy[float]:
    r = robot()
    return st.floats(float(r.lower_rad[i]) + margin_rad, float(r.upper_rad[i]) - margin_rad)


def joint_configs(
    margin_rad: float = 0.05, min_abs_a5_rad: float = 0.0
) -> st.SearchStrategy[np.ndarray]:
    """Configurations within the joint range (less ``margin_rad``), |A5| >= min_abs_a5_rad."""
    joints = st.tuples(*(_joint(i, margin_rad) for i in range(robot().n_joints)))
    if min_abs_a5_rad > 0.0:
        joints = joints.filter(lambda q: abs(q[4]) >= min_abs_a5_rad)
    return joints.map(lambda q: np.array(q, dtype=float))


def wrist_singular_configs(margin_rad: float = 0.05) -> st.SearchStrategy[np.ndarray]:
    """Configurations with A5 = 0: the wrist singularity (A4 and A6 on one axis)."""
    return joint_configs(margin_rad).map(lambda q: np.concatenate([q[:4], [0.0], q[5:]]))


@st.composite
def vertical_view_configs(
    draw: st.DrawFn,
    direction: str = "down",
    tilt_rad: tuple[float, float] = (0.0, 0.0),
) -> np.ndarray:
    """The camera looking straight ``direction`` ("down" or "up"), tilted by tilt in the range.

    A4 = 0, A5 = +-pi/2 - A2 - A3 + tilt (sign + for down); e3z = -+cos(tilt).
    """
    r = robot()
    sign = {"down": 1.0, "up": -1.0}[direction]
    lo, hi = tilt_rad
    tilt = draw(st.just(lo) if lo == hi else log_uniform(lo, hi) if lo > 0 else st.floats(lo, hi))
    tilt *= draw(st.sampled_from([-1.0, 1.0]))
    a1 = draw(_joint(0, 0.05))
    a2 = draw(_joint(1, 0.05))
    a5_lim = float(r.upper_rad[4]) - 0.05
    # A3 from the range that keeps A5 = sign pi/2 - A2 - A3 + tilt within its limits
    a3_lo = max(float(r.lower_rad[2]) + 0.05, sign * math.pi / 2 - a2 + tilt - a5_lim)
    a3_hi = min(float(r.upper_rad[2]) - 0.05, sign * math.pi / 2 - a2 + tilt + a5_lim)
    a3 = draw(st.floats(a3_lo, a3_hi)) if a3_lo < a3_hi else a3_lo
    a6 = draw(_joint(5, 0.05))
    a5 = sign * math.pi / 2 - a2 - a3 + tilt
    q = np.array([a1, a2, a3, 0.0, a5, a6])
    return np.clip(q, r.lower_rad, r.upper_rad)


@st.composite
def cases(
    draw: st.DrawFn,
    configs: st.SearchStrategy[np.ndarray] | None = None,
    distance_m: tuple[float, float] = (0.3, 3.0),
    angle_rad: tuple[float, float] = (0.0, math.pi),
) -> Case:
    """A configuration and a target at a distance and angle (from the view axis) in the ranges."""
    q = draw(configs if configs is not None else joint_configs())
    lo, hi = distance_m
    d = lo if lo == hi else draw(log_uniform(lo, hi))
    theta = draw(st.floats(*angle_rad)) if angle_rad[0] < angle_rad[1] else angle_rad[0]
    y = direction_at(theta, draw(st.floats(-math.pi, math.pi)))
    return Case(q, target_at(q, y, d), y, d)


def near_camera_cases(
    distance_m: float = 1e-3, configs: st.SearchStrategy[np.ndarray] | None = None
) -> st.SearchStrategy[Case]:
    """The target ``distance_m`` from the camera, in any direction."""
    return cases(configs, distance_m=(distance_m, distance_m))


@st.composite
def near_antipode_cases(
    draw: st.DrawFn,
    one_plus_y3: tuple[float, float] = (1e-12, 1e-4),
    configs: st.SearchStrategy[np.ndarray] | None = None,
    distance_m: tuple[float, float] = (0.3, 3.0),
) -> Case:
    """The target nearly straight behind the camera: y3 = -1 + c, c in the (log) range."""
    q = draw(configs if configs is not None else joint_configs())
    c = draw(log_uniform(*one_plus_y3))
    theta = math.pi - math.acos(1.0 - c)  # y3 = cos(theta) = -(1 - c)
    y = direction_at(theta, draw(st.floats(-math.pi, math.pi)))
    d = draw(log_uniform(*distance_m))
    return Case(q, target_at(q, y, d), y, d)


@st.composite
def near_camera_plane_cases(
    draw: st.DrawFn,
    abs_y3: tuple[float, float] = (1e-4, 1e-2),
    configs: st.SearchStrategy[np.ndarray] | None = None,
    distance_m: tuple[float, float] = (0.3, 3.0),
) -> Case:
    """The target nearly in the camera plane: y3 = +-delta, delta in the (log) range."""
    q = draw(configs if configs is not None else joint_configs())
    y3 = draw(log_uniform(*abs_y3)) * draw(st.sampled_from([-1.0, 1.0]))
    y = direction_at(math.acos(y3), draw(st.floats(-math.pi, math.pi)))
    d = draw(log_uniform(*distance_m))
    return Case(q, target_at(q, y, d), y, d)
