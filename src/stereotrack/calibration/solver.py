"""The calibration's solve: the leader's base X = T_fbase_lbase and the camera's optical frame
Z = T_flange_optical from the marker's corners in every picture.

1. Start. Each picture's marker pose (PnP, :func:`stereotrack.calibration.detect.marker_pose`)
   gives A_i = T_optical_lbase,i = T_optical_marker,i M^-1 L_i^-1, and with B_i =
   T_flange_fbase,i = F_i^-1 the robot-world/hand-eye equation A_i X^-1 = Z^-1 B_i (OpenCV's
   "world" is the leader's base, its "base" the follower's, its "gripper" the flange), solved by
   ``cv2.calibrateRobotWorldHandEye`` (Shah's method).
2. Refinement. Gauss-Newton / Levenberg-Marquardt (``scipy.optimize.least_squares``) over the
   reprojection error of all corners, in the local parameters theta = [omega_X, delta_X,
   omega_Z, delta_Z] (:mod:`stereotrack.calibration.transforms`), from the OpenCV start and
   from the nominal cell; the lower cost wins.
3. Outliers. A picture whose RMS corner residual exceeds ``OUTLIER_FACTOR`` times the median
   and ``OUTLIER_FLOOR_PX`` is dropped (the worst first, then solved again), while at least
   ``MIN_IMAGES`` remain.
4. Uncertainty (:mod:`stereotrack.calibration.uncertainty`) from the Jacobian at the solution.

Degenerate sets of pictures are refused before and after the solve
(:mod:`stereotrack.calibration.conditioning`).
"""

from __future__ import annotations

import logging
from dataclasses import dataclass

import numpy as np
from scipy.optimize import least_squares

from stereotrack.calibration.conditioning import check_jacobian, check_pose_set
from stereotrack.calibration.detect import marker_pose
from stereotrack.calibration.errors import CalibrationError, TooFewImagesError
from stereotrack.calibration.marker import CameraIntrinsics, MarkerSpec
from stereotrack.calibration.observations import Observation
from stereotrack.calibration.projection import chain_optical_marker, project_points
from stereotrack.calibration.render import import_cv2
from stereotrack.calibration.transforms import inverse, perturbed
from stereotrack.calibration.uncertainty import Uncertainty, covariance

log = logging.getLogger(__name__)

__all__ = ["MIN_IMAGES", "ImageResidual", "Solution", "solve"]

MIN_IMAGES = 4
OUTLIER_FACTOR = 4.0
OUTLIER_FLOOR_PX = 2.0


@dataclass(frozen=True)
class ImageResidual:
    name: str
    rms_px: float
    max_px: float
    used: bool
    reason: str = ""
    """Why a picture was not used ("" when used)."""


@dataclass(frozen=True)
class Solution:
    T_fbase_lbase: np.ndarray
    T_flange_optical: np.ndarray
    uncertainty: Uncertainty
    residuals: tuple[ImageResidual, ...]
    rms_px: float
    start: str
    """Which start the refinement came from: "opencv" or "nominal"."""
    condition: float
    T_fbase_lbase_opencv: np.ndarray | None
    T_flange_optical_opencv: np.ndarray | None

    @property
    def images_used(self) -> int:
        return sum(r.used for r in self.residuals)


def _apply(theta: np.ndarray, X0: np.ndarray, Z0: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    return perturbed(X0, theta[0:3], theta[3:6]), perturbed(Z0, theta[6:9], theta[9:12])


class _Problem:
    def __init__(self, obs: list[Observation], marker: MarkerSpec, intr: CameraIntrinsics
                 ) -> None:
        self.obs = obs
        self.F = np.array([o.T_fbase_flange for o in obs])
        self.L = np.array([o.T_lbase_tool0 for o in obs])
        self.c = np.array([o.corners_px for o in obs], dtype=float)
        self.M = marker.T_tool0_marker()
        self.corners = marker.corners_marker_m()
        self.intr = intr

    def predicted(self, X: np.ndarray, Z: np.ndarray) -> np.ndarray:
        T = chain_optical_marker(X, Z, self.F, self.L, self.M)
        P = np.einsum("nij,kj->nki", T[:, :3, :3], self.corners) + T[:, None, :3, 3]
        return project_points(self.intr, P)

    def residuals(self, X: np.ndarray, Z: np.ndarray) -> np.ndarray:
        r = (self.predicted(X, Z) - self.c).reshape(-1)
        return np.where(np.isfinite(r), r, 1e6)

    def refine(self, X0: np.ndarray, Z0: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
        res = least_squares(lambda th: self.residuals(*_apply(th, X0, Z0)), np.zeros(12),
                            method="lm", xtol=1e-15, ftol=1e-15, gtol=1e-15, max_nfev=5000)
        X, Z = _apply(res.x, X0, Z0)
        X, Z = _apply(least_squares(lambda th: self.residuals(*_apply(th, X, Z)), np.zeros(12),
                                    method="lm", xtol=1e-15, ftol=1e-15, gtol=1e-15,
                                    max_nfev=200).x, X, Z)
        return X, Z, float(np.sum(self.residuals(X, Z) ** 2))

    def jacobian(self, X: np.ndarray, Z: np.ndarray, step: float = 1e-7) -> np.ndarray:
        """d residuals / d theta at theta = 0 (central differences)."""
        J = np.empty((self.c.size, 12))
        for k in range(12):
            e = np.zeros(12)
            e[k] = step
            J[:, k] = (self.residuals(*_apply(e, X, Z)) - self.residuals(*_apply(-e, X, Z))) / \
                (2 * step)
        return J


def _opencv_start(p: _Problem, marker: MarkerSpec, intr: CameraIntrinsics, X0: np.ndarray,
                  Z0: np.ndarray) -> tuple[np.ndarray, np.ndarray] | None:
    """X, Z from ``cv2.calibrateRobotWorldHandEye`` (module docstring), None if it fails."""
    cv2 = import_cv2()
    R_a, t_a, R_b, t_b = [], [], [], []
    hints = chain_optical_marker(X0, Z0, p.F, p.L, p.M)
    for o, hint in zip(p.obs, hints, strict=True):
        T_om = marker_pose(o.corners_px, marker, intr, hint)
        if T_om is None:
            continue
        A = T_om @ inverse(p.M) @ inverse(o.T_lbase_tool0)
        B = inverse(o.T_fbase_flange)
        R_a.append(A[:3, :3])
        t_a.append(A[:3, 3:])
        R_b.append(B[:3, :3])
        t_b.append(B[:3, 3:])
    if len(R_a) < 3:
        return None
    try:
        R_bw, t_bw, R_cg, t_cg = cv2.calibrateRobotWorldHandEye(
            R_a, t_a, R_b, t_b, method=cv2.CALIB_ROBOT_WORLD_HAND_EYE_SHAH)
    except cv2.error as exc:
        log.info("calibrateRobotWorldHandEye failed: %s", exc)
        return None
    T_lf, T_of = np.eye(4), np.eye(4)
    T_lf[:3, :3], T_lf[:3, 3] = R_bw, np.ravel(t_bw)
    T_of[:3, :3], T_of[:3, 3] = R_cg, np.ravel(t_cg)
    if not (np.all(np.isfinite(T_lf)) and np.all(np.isfinite(T_of))):
        return None
    return inverse(T_lf), inverse(T_of)


def _image_rms(p: _Problem, X: np.ndarray, Z: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    d = np.linalg.norm(p.predicted(X, Z) - p.c, axis=2)
    d = np.where(np.isfinite(d), d, 1e6)
    return np.sqrt(np.mean(d**2, axis=1)), d.max(axis=1)


def solve(observations: list[Observation], marker: MarkerSpec, intrinsics: CameraIntrinsics,
          T_fbase_lbase_nominal: np.ndarray, T_flange_optical_nominal: np.ndarray,
          rejected: tuple[ImageResidual, ...] = (), total_images: int | None = None
          ) -> Solution:
    """The calibration (module docstring). ``rejected``: pictures already left out (the marker
    not found), carried into the result's residual table."""
    total = len(observations) + len(rejected) if total_images is None else total_images
    if len(observations) < MIN_IMAGES:
        raise TooFewImagesError(len(observations), MIN_IMAGES, total)
    check_pose_set(observations)
    used = list(observations)
    dropped: list[ImageResidual] = []
    X0, Z0 = T_fbase_lbase_nominal, T_flange_optical_nominal
    while True:
        p = _Problem(used, marker, intrinsics)
        cv_start = _opencv_start(p, marker, intrinsics, X0, Z0)
        candidates = [("nominal", *p.refine(X0, Z0))]
        if cv_start is not None:
            candidates.append(("opencv", *p.refine(*cv_start)))
        start, X, Z, _ = min(candidates, key=lambda c: c[3])
        rms, worst = _image_rms(p, X, Z)
        limit = max(OUTLIER_FACTOR * float(np.median(rms)), OUTLIER_FLOOR_PX)
        k = int(np.argmax(rms))
        if rms[k] <= limit or len(used) <= MIN_IMAGES:
            break
        log.info("dropping picture %s: RMS residual %.3g px > %.3g px", used[k].name, rms[k],
                 limit)
        dropped.append(ImageResidual(used[k].name, float(rms[k]), float(worst[k]), False,
                                     f"outlier: RMS {rms[k]:.3g} px > {limit:.3g} px"))
        used.pop(k)
        check_pose_set(used)
    J = p.jacobian(X, Z)
    condition = check_jacobian(J)
    r = p.residuals(X, Z)
    if not np.all(np.isfinite(r)) or np.any(np.abs(r) >= 1e6):
        raise CalibrationError("the solution puts the marker behind the camera in some picture")
    table = [ImageResidual(o.name, float(a), float(b), True) for o, a, b in
             zip(used, rms, worst, strict=True)]
    table += dropped + list(rejected)
    order = {o.name: i for i, o in enumerate(observations)}
    table.sort(key=lambda t: order.get(t.name, len(order)))
    return Solution(X, Z, covariance(J, r), tuple(table),
                    float(np.sqrt(np.mean(np.sum(r.reshape(-1, 2) ** 2, axis=1)))), start,
                    condition, None if cv_start is None else cv_start[0],
                    None if cv_start is None else cv_start[1])
