"""Rigid transforms for the calibration: 4x4 homogeneous matrices, the cell file's xyz + rpy
(R = Rz(yaw) Ry(pitch) Rx(roll), degrees) and the solver's local perturbation

    T (+) [omega, delta] = [R Exp(omega), t + delta],

omega a rotation vector in the transform's own (child) frame [rad], delta a translation in
the parent frame [m]. Exp is the SO(3) exponential (Rodrigues).
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["T_from_xyz_rpy", "inverse", "perturbed", "rotation_angle_rad", "xyz_rpy_from_T"]


def T_from_xyz_rpy(xyz_m: tuple[float, ...] | np.ndarray, rpy_deg: tuple[float, ...] | np.ndarray
                   ) -> np.ndarray:
    """4x4 transform from a translation and roll, pitch, yaw (R = Rz(y) Ry(p) Rx(r))."""
    r, p, y = (math.radians(float(v)) for v in rpy_deg)
    cr, sr, cp, sp, cy, sy = math.cos(r), math.sin(r), math.cos(p), math.sin(p), math.cos(y), \
        math.sin(y)
    T = np.eye(4)
    T[:3, :3] = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]]) @ np.array(
        [[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]]) @ np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    T[:3, 3] = np.asarray(xyz_m, dtype=float)
    return T


def xyz_rpy_from_T(T: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(xyz_m, rpy_deg) of a transform (the inverse of :func:`T_from_xyz_rpy`; at pitch +-90
    degrees the split of roll and yaw is SciPy's)."""
    from scipy.spatial.transform import Rotation

    ypr = Rotation.from_matrix(T[:3, :3]).as_euler("ZYX", degrees=True)
    return np.array(T[:3, 3], dtype=float), np.array(ypr[::-1])


def inverse(T: np.ndarray) -> np.ndarray:
    out = np.eye(4)
    R = T[:3, :3]
    out[:3, :3] = R.T
    out[:3, 3] = -R.T @ T[:3, 3]
    return out


def perturbed(T: np.ndarray, omega_rad: np.ndarray, delta_m: np.ndarray) -> np.ndarray:
    """T (+) [omega, delta] (module docstring)."""
    from scipy.spatial.transform import Rotation

    out = np.eye(4)
    out[:3, :3] = T[:3, :3] @ Rotation.from_rotvec(omega_rad).as_matrix()
    out[:3, 3] = T[:3, 3] + delta_m
    return out


def rotation_angle_rad(R_a: np.ndarray, R_b: np.ndarray) -> float:
    """The angle of the rotation R_a^T R_b."""
    c = 0.5 * (float(np.trace(R_a.T @ R_b)) - 1.0)
    return float(np.arccos(np.clip(c, -1.0, 1.0)))
