"""One eye's projection of points of the rig frame, with its Jacobian, and the inverse map of
pixels to undistorted normalized coordinates (the eye model of :mod:`stereotrack.video.rig`).

A point p in the rig (camera) frame, the eye's pose T_camera_eye = (R_e, t_e):

    [X, Y, Z] = R_e^T (p - t_e),   x = X / Z,  y = Y / Z,  r^2 = x^2 + y^2,
    a = 1 + k1 r^2 + k2 r^4 + k3 r^6,   a' = da / d(r^2) = k1 + 2 k2 r^2 + 3 k3 r^4,
    x' = x a + 2 p1 x y + p2 (r^2 + 2 x^2),   y' = y a + p1 (r^2 + 2 y^2) + 2 p2 x y,
    u = fx x' + cx,   v = fy y' + cy.

Its Jacobian d(u, v) / dp = diag(fx, fy) D N R_e^T with

    N = [[1/Z, 0, -X/Z^2], [0, 1/Z, -Y/Z^2]],
    D = [[a + 2 x^2 a' + 2 p1 y + 6 p2 x,   2 x y a' + 2 p1 x + 2 p2 y],
         [2 x y a' + 2 p1 x + 2 p2 y,       a + 2 y^2 a' + 6 p1 y + 2 p2 x]].

Z <= 0 (at or behind the eye's centre): no projection; those rows are NaN and the caller
checks ``Z`` (returned beside the pixels).
"""

from __future__ import annotations

import numpy as np

from stereotrack.calibration.render import import_cv2
from stereotrack.video.rig import EyeModel

__all__ = ["EyeStack", "K_matrix", "normalized_points", "project_with_jacobian"]


def K_matrix(eye: EyeModel) -> np.ndarray:
    """The eye's 3 x 3 camera matrix (OpenCV's K)."""
    return np.array([[eye.fx_px, 0.0, eye.cx_px], [0.0, eye.fy_px, eye.cy_px], [0.0, 0.0, 1.0]])


class EyeStack:
    """Several eyes' projection at once (the same points into every eye): their parameters
    stacked, one pass of array operations for all."""

    def __init__(self, eyes: tuple[EyeModel, ...]) -> None:
        self.eyes = eyes
        self._R = np.stack([e.T_camera_eye[:3, :3] for e in eyes])
        self._RT = np.ascontiguousarray(np.transpose(self._R, (0, 2, 1)))
        self._t = np.stack([e.T_camera_eye[:3, 3] for e in eyes])[:, None, :]
        self._f = np.array([[e.fx_px, e.fy_px] for e in eyes])[:, None, :]
        self._c = np.array([[e.cx_px, e.cy_px] for e in eyes])[:, None, :]
        self._k = np.array([e.distortion for e in eyes]).T[:, :, None]
        self._distorted = any(any(e.distortion) for e in eyes)

    def project(self, p_camera_m: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Pixels (E, N, 2), their Jacobian d(u, v)/dp (E, N, 2, 3) and the depths Z (E, N)
        in each of the E eyes of points (N, 3) of the rig frame (NaN rows where Z <= 0)."""
        P = (np.asarray(p_camera_m, dtype=float)[None] - self._t) @ self._R
        Z = P[..., 2]
        with np.errstate(divide="ignore", invalid="ignore"):
            iz = np.where(Z > 0.0, 1.0 / Z, np.nan)
        xy = P[..., :2] * iz[..., None]
        N = np.zeros(P.shape[:2] + (2, 3))
        N[..., 0, 0] = N[..., 1, 1] = iz
        N[..., :, 2] = -xy * iz[..., None]
        if not self._distorted:
            uv = self._f * xy + self._c
            return uv, (self._f[..., None] * N) @ self._RT[:, None], Z
        x, y = xy[..., 0], xy[..., 1]
        k1, k2, p1, p2, k3 = self._k
        r2 = x * x + y * y
        a = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3))
        da = k1 + r2 * (2.0 * k2 + 3.0 * k3 * r2)
        xd = x * a + 2.0 * p1 * x * y + p2 * (r2 + 2.0 * x * x)
        yd = y * a + p1 * (r2 + 2.0 * y * y) + 2.0 * p2 * x * y
        uv = self._f * np.stack([xd, yd], axis=-1) + self._c
        D = np.empty(P.shape[:2] + (2, 2))
        D[..., 0, 0] = a + 2.0 * x * x * da + 2.0 * p1 * y + 6.0 * p2 * x
        D[..., 0, 1] = D[..., 1, 0] = 2.0 * x * y * da + 2.0 * p1 * x + 2.0 * p2 * y
        D[..., 1, 1] = a + 2.0 * y * y * da + 6.0 * p1 * y + 2.0 * p2 * x
        D *= self._f[..., None]
        return uv, D @ N @ self._RT[:, None], Z


def project_with_jacobian(eye: EyeModel, p_camera_m: np.ndarray
                          ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Pixels (N, 2), their Jacobian d(u, v)/dp (N, 2, 3) and the depths Z (N,) in the eye
    of points (N, 3) of the rig frame (module docstring; NaN rows where Z <= 0)."""
    uv, J, Z = EyeStack((eye,)).project(p_camera_m)
    return uv[0], J[0], Z[0]


def normalized_points(eye: EyeModel, uv_px: np.ndarray) -> np.ndarray:
    """(N, 2) undistorted normalized coordinates (x, y) = (X / Z, Y / Z) in the eye's optical
    frame of pixels (N, 2) (OpenCV's iterative undistortion, 30 steps at most)."""
    cv2 = import_cv2()
    pts = np.asarray(uv_px, dtype=np.float64).reshape(-1, 1, 2)
    if not any(eye.distortion):
        out = (pts.reshape(-1, 2) - (eye.cx_px, eye.cy_px)) / (eye.fx_px, eye.fy_px)
        return out
    crit = (cv2.TERM_CRITERIA_COUNT | cv2.TERM_CRITERIA_EPS, 30, 1e-12)
    K, dist = K_matrix(eye), np.asarray(eye.distortion)
    if hasattr(cv2, "undistortPointsIter"):  # OpenCV 4
        return cv2.undistortPointsIter(pts, K, dist, None, None, crit).reshape(-1, 2)
    return cv2.undistortPoints(pts, K, dist, None, None, None, crit).reshape(-1, 2)  # 5
