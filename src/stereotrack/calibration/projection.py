"""The calibration's measurement model: the marker's corners in image i,

    T_optical_marker,i = Z^-1  F_i^-1  X  L_i  M,      c_i = pi(T_optical_marker,i c_marker)

with X = T_fbase_lbase (the leader's base in the follower's base frame, unknown), Z =
T_flange_optical (the camera's optical frame on the follower's tool0, unknown), F_i =
T_fbase_flange,i and L_i = T_lbase_tool0,i (each robot's forward kinematics at image i's
joints), M = T_tool0_marker (the cell file), and pi OpenCV's projection with distortion
(:mod:`stereotrack.calibration.marker`). Points with Z <= 0 (behind the camera) project to NaN.
"""

from __future__ import annotations

import numpy as np

from stereotrack.calibration.marker import CameraIntrinsics

__all__ = ["chain_optical_marker", "project_points"]


def chain_optical_marker(X: np.ndarray, Z: np.ndarray, F: np.ndarray, L: np.ndarray,
                         M: np.ndarray) -> np.ndarray:
    """(N, 4, 4) T_optical_marker of every image: Z^-1 F_i^-1 X L_i M (F, L: (N, 4, 4))."""
    from stereotrack.calibration.transforms import inverse

    R_f = F[:, :3, :3]
    F_inv = np.zeros_like(F)
    F_inv[:, :3, :3] = np.transpose(R_f, (0, 2, 1))
    F_inv[:, :3, 3] = -np.einsum("nji,nj->ni", R_f, F[:, :3, 3])
    F_inv[:, 3, 3] = 1.0
    return inverse(Z) @ F_inv @ X @ L @ M


def project_points(intrinsics: CameraIntrinsics, P_optical_m: np.ndarray) -> np.ndarray:
    """(..., 2) pixel coordinates of points (..., 3) in the optical frame (NaN behind it)."""
    X, Y, Zc = P_optical_m[..., 0], P_optical_m[..., 1], P_optical_m[..., 2]
    with np.errstate(divide="ignore", invalid="ignore"):
        Zs = np.where(Zc > 0, Zc, np.nan)
        x, y = X / Zs, Y / Zs
    k1, k2, p1, p2, k3 = intrinsics.distortion
    r2 = x * x + y * y
    radial = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3))
    xd = x * radial + 2.0 * p1 * x * y + p2 * (r2 + 2.0 * x * x)
    yd = y * radial + p1 * (r2 + 2.0 * y * y) + 2.0 * p2 * x * y
    return np.stack([intrinsics.fx_px * xd + intrinsics.cx_px,
                     intrinsics.fy_px * yd + intrinsics.cy_px], axis=-1)
