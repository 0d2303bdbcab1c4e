"""The tracked point's position in the camera (rig) frame, measured from a marker seen by one
or both eyes of the follower's camera, with its covariance.

Frames: the rig frame and each eye's optical frame of :mod:`stereotrack.video.rig`; the marker
frame of :mod:`stereotrack.calibration.marker` (origin at the marker's centre, z out of its
face; corners c_i in the detector's order). The tracked point sits at ``p_marker_point_m`` in
the marker frame (:func:`tracked_point_in_marker_m` from the cell file's tool0 offsets), so

    p_camera = t + R p_marker_point,     T_camera_marker = (R, t).

Steps, per frame (:meth:`MarkerMeasurer.measure`):

1. Each eye: the marker's corners z_ki (:class:`~stereotrack.calibration.detect.
   MarkerDetector`, sub-pixel; two markers of the id in one eye refuse the frame). An eye
   whose corners come within ``border_px`` of the image's edge is dropped (a clipped
   sub-pixel window, a marker half out of view).
2. Two eyes: epipolar consistency. With E = [t_lr]_x R_lr (the right eye's pose in the left
   one's, T_lr = T_camera_left^-1 T_camera_right) and x_l, x_r the corners' undistorted
   normalized points, the Sampson distance in pixels

       d = f |x_l^T E x_r| / sqrt((E x_r)_1^2 + (E x_r)_2^2 + (E^T x_l)_1^2 + (E^T x_l)_2^2)

   (f the eyes' mean focal length; on the rectified rig d = |v_l - v_r| / sqrt 2) must be at
   most ``epipolar_tol_px`` at every corner. Then each corner is triangulated (linear DLT on
   the normalized points: per eye the rows x P_3 - P_1, y P_3 - P_2 of P = [R_e^T | -R_e^T
   t_e], the null vector by SVD); every corner must lie in front of both eyes (Z > 0). The
   start pose is the rigid fit (Kabsch) of the marker's corners onto the triangulated ones.
3. Start poses: each eye's two candidates of ``cv2.solvePnPGeneric`` with
   ``SOLVEPNP_IPPE_SQUARE`` (as :mod:`stereotrack.calibration.detect` has it; a square seen
   nearly face-on has two poses that fit its corners almost equally well), after the rigid fit
   with two eyes. One eye alone (a mono rig, or the marker usable in one eye only) has only
   the marker's known size to give the range.
4. Gauss-Newton from each start (once a minimum is known, of an eye's two candidates only
   the one farther from the minima found: its twin leads to one of them; a start turned less
   than 1 deg from a minimum found is skipped) on the reprojection error over every corner of
   every eye used, the pose perturbed as T (+) [w, d] = [R Exp(w), t + d]
   (:mod:`stereotrack.calibration.transforms`), residual r_ki = pi_k(R c_i + t) - z_ki
   (:mod:`stereotrack.vision.eye_projection`), Jacobian J (2 n x 6). With the corners' noise
   N(0, sigma^2 I) per pixel coordinate, a minimum's pose covariance is
   Sigma = sigma^2 (J^T J)^-1 and its point's

       C = G Sigma G^T,    G = dp / d[w, d] = [-R [p_marker_point]_x, I].

   Of the minima found (cost c_j = |r_j|^2, point p_j, C_j) the cheapest is the measurement;
   its covariance also covers the others by their likelihood (a pose flip the corners cannot
   tell apart widens it, instead of being hidden):

       w_j ~ exp(-(c_j - c_best) / (2 sigma^2)),
       cov_camera = sum_j w_j (C_j + (p_j - p_best) (p_j - p_best)^T).

   One eye has the range from the marker's apparent size only, two also from the disparity:
   one eye's covariance is the larger, most along the line of sight (by how much depends on
   the baseline against the marker's side: 1.8-3x the variance for the shipped 0.12 m pair
   and a 0.15 m marker at 0.7-2 m).

Rejections (the measurement has ``rejected`` set, NaN position and covariance; nothing is
raised for what a picture can contain): ``"eye_count"``, ``"frame_size"`` (the frame is not the
rig's), ``"nan_input"`` (non-finite corners or capture time), ``"not_found"``,
``"duplicate_id"`` (two markers of the id in one eye: which one is the target is unknown),
``"at_border"`` (the only detections touch the border), ``"epipolar"``, ``"behind_camera"``
(a triangulated corner at or behind an eye: e.g. the eyes swapped), ``"pnp_failed"``,
``"degenerate"`` (no finite, well-conditioned fit), ``"reprojection"`` (RMS reprojection
error above ``max_reprojection_rms_px`` after the fit). ``detail`` says the values.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from stereotrack.calibration.detect import MarkerDetector
from stereotrack.calibration.marker import MarkerSpec
from stereotrack.calibration.render import import_cv2
from stereotrack.calibration.transforms import inverse, rotation_angle_rad
from stereotrack.errors import InvalidInputError
from stereotrack.video.frame import VideoFrame
from stereotrack.video.rig import CameraRig
from stereotrack.vision.eye_projection import EyeStack, K_matrix, normalized_points

__all__ = ["REJECTIONS", "MarkerMeasurement", "MarkerMeasurer", "tracked_point_in_marker_m"]

REJECTIONS = ("eye_count", "frame_size", "nan_input", "not_found", "duplicate_id", "at_border",
              "epipolar", "behind_camera", "pnp_failed", "degenerate", "reprojection")
"""Every value ``MarkerMeasurement.rejected`` can take besides None (module docstring)."""

_SAME_START_RAD = math.radians(1.0)
"""A start turned less than this from a minimum already found leads to that minimum."""
_MIN_MARKER_DISTANCE_RATE = 0.05
"""OpenCV's 0.125 drops a marker inside the outline of its white plate (:class:`~stereotrack.
calibration.detect.MarkerDetector`): 7-15 of 300 rendered views (by the background) missed
with it, none with 0.05."""
_EYE6 = np.eye(6)
_NAN3 = np.full(3, np.nan)
_NAN33 = np.full((3, 3), np.nan)
for _a in (_NAN3, _NAN33):
    _a.setflags(write=False)


@dataclass(frozen=True, eq=False)
class MarkerMeasurement:
    """The tracked point seen in one frame (module docstring)."""

    t_capture_s: float
    """The frame's capture instant (the cell PC's clock, :class:`~stereotrack.video.frame.
    VideoFrame`)."""
    p_camera_m: np.ndarray
    """(3,) the tracked point in the rig frame (NaN when rejected)."""
    cov_camera_m2: np.ndarray
    """(3, 3) its covariance from the corners' pixel noise (NaN when rejected)."""
    eyes_used: tuple[int, ...]
    """The eyes whose corners went into it (0 left or the mono eye, 1 right); for a rejection
    the eyes that were being used when it was refused."""
    reprojection_rms_px: float
    """sqrt(mean over the corners used of |pi(R c_i + t) - z_i|^2) (NaN if no fit)."""
    rejected: str | None = None
    """None, or one of :data:`REJECTIONS`."""
    detail: str = ""
    """The rejection's values in words ("" when accepted)."""

    @property
    def ok(self) -> bool:
        return self.rejected is None


def tracked_point_in_marker_m(marker: MarkerSpec, p_tool0_m: Sequence[float]) -> np.ndarray:
    """The tracked point (given in the leader's tool0, e.g. the cell file's
    ``target_point_m``) in the marker frame: T_tool0_marker^-1 p_tool0."""
    T = inverse(marker.T_tool0_marker())
    return T[:3, :3] @ np.asarray(p_tool0_m, dtype=float) + T[:3, 3]


def _skew(v: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


def _exp_so3(w: np.ndarray) -> np.ndarray:
    theta = math.sqrt(float(w @ w))
    K = _skew(w)
    if theta < 1e-12:
        return np.eye(3) + K
    return np.eye(3) + math.sin(theta) / theta * K + (1.0 - math.cos(theta)) / theta ** 2 * K @ K


def _kabsch(model: np.ndarray, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(R, t) minimizing sum |R model_i + t - points_i|^2."""
    cm, cp = model.mean(axis=0), points.mean(axis=0)
    U, _, Vt = np.linalg.svd((model - cm).T @ (points - cp))
    d = np.sign(np.linalg.det(Vt.T @ U.T)) or 1.0
    R = Vt.T @ np.diag([1.0, 1.0, d]) @ U.T
    return R, cp - R @ cm


class MarkerMeasurer:
    """Measures the tracked point from the frames of one rig (module docstring).

    Args:
        rig: the camera's eyes (intrinsics, distortion, poses in the rig frame).
        marker: the marker's dictionary, id and side.
        p_marker_point_m: the tracked point in the marker frame (default its centre).
        sigma_px: the corners' noise, per pixel coordinate (standard deviation).
        epipolar_tol_px: the largest Sampson distance of a corner between the eyes.
        border_px: a detection with a corner nearer the image's edge is dropped.
        max_reprojection_rms_px: a fit with a larger RMS reprojection error is refused.
        iterations: Gauss-Newton steps at most from each start (it stops earlier when a step
            lowers |r|^2 by less than 1e-3 sigma_px^2).
    """

    def __init__(self, rig: CameraRig, marker: MarkerSpec,
                 p_marker_point_m: Sequence[float] = (0.0, 0.0, 0.0), sigma_px: float = 0.5,
                 epipolar_tol_px: float = 2.0, border_px: float = 8.0,
                 max_reprojection_rms_px: float = 3.0, iterations: int = 10) -> None:
        o = np.array(p_marker_point_m, dtype=float)
        if o.shape != (3,) or not np.all(np.isfinite(o)):
            raise InvalidInputError("p_marker_point_m", "3 finite coordinates (m)", f"{o}")
        for name, v in (("sigma_px", sigma_px), ("epipolar_tol_px", epipolar_tol_px),
                        ("max_reprojection_rms_px", max_reprojection_rms_px)):
            if not (math.isfinite(v) and v > 0.0):
                raise InvalidInputError(name, "a finite value > 0 px", f"{v}")
        if not (math.isfinite(border_px) and border_px >= 0.0):
            raise InvalidInputError("border_px", "a finite value >= 0 px", f"{border_px}")
        if not 1 <= iterations <= 100:
            raise InvalidInputError("iterations", "1..100", f"{iterations}")
        o.setflags(write=False)
        self.rig, self.marker, self.p_marker_point_m = rig, marker, o
        self.sigma_px, self.epipolar_tol_px, self.border_px = sigma_px, epipolar_tol_px, border_px
        self.max_reprojection_rms_px, self.iterations = max_reprojection_rms_px, iterations
        self._detector = MarkerDetector(marker, _MIN_MARKER_DISTANCE_RATE)
        self._corners_m = marker.corners_marker_m()
        self._cv2 = import_cv2()
        self._K = tuple((K_matrix(e), np.asarray(e.distortion, dtype=float)) for e in rig.eyes)
        self._skew_corners = np.stack([_skew(c) for c in self._corners_m])
        n = len(rig.eyes)
        self._stacks = {k: EyeStack(tuple(rig.eyes[i] for i in k))
                        for k in ((0,), (1,), (0, 1))[:2 * n - 1]}
        if len(rig.eyes) == 2:
            left, right = rig.eyes
            T_lr = inverse(left.T_camera_eye) @ right.T_camera_eye
            self._E = _skew(T_lr[:3, 3]) @ T_lr[:3, :3]
            self._f_px = 0.25 * (left.fx_px + left.fy_px + right.fx_px + right.fy_px)

    # -- the frame --------------------------------------------------------------------------

    def measure(self, frame: VideoFrame) -> MarkerMeasurement:
        """The tracked point in this frame, or a rejection (module docstring)."""
        t = frame.t_capture_s
        if len(frame.eyes) != len(self.rig.eyes):
            return self._refuse(t, "eye_count", (), f"{len(frame.eyes)} eyes in the frame, "
                                f"{len(self.rig.eyes)} in the rig")
        if frame.size_px != self.rig.size_px:
            return self._refuse(t, "frame_size", (), f"frame {frame.size_px}, rig "
                                f"{self.rig.size_px}")
        corners: list[np.ndarray | None] = []
        for k, image in enumerate(frame.eyes):
            det = self._detector.detect(image)
            n = 0 if det is None else det.ids_seen.count(self.marker.id)
            if n > 1:
                return self._refuse(t, "duplicate_id", (k,), f"{n} markers of id "
                                    f"{self.marker.id} in eye {k}")
            corners.append(None if det is None else det.corners_px)
        return self.measure_corners(t, corners)

    def measure_corners(self, t_capture_s: float, corners_px: Sequence[np.ndarray | None]
                        ) -> MarkerMeasurement:
        """The tracked point from detected corners, per eye a (4, 2) array in the detector's
        order or None (steps 1-4 of the module docstring, detection aside).

        Raises:
            InvalidInputError: not one entry per eye of the rig, or an entry not (4, 2).
        """
        if len(corners_px) != len(self.rig.eyes):
            raise InvalidInputError("corners_px", f"one entry per eye ({len(self.rig.eyes)})",
                                    f"{len(corners_px)}")
        z = [None if c is None else np.asarray(c, dtype=float) for c in corners_px]
        for k, c in enumerate(z):
            if c is not None and c.shape != (4, 2):
                raise InvalidInputError(f"corners_px[{k}]", "a (4, 2) array", f"{c.shape}")
        t = float(t_capture_s)
        if not math.isfinite(t) or any(c is not None and not np.all(np.isfinite(c)) for c in z):
            return self._refuse(t, "nan_input", (), "non-finite corners or capture time")
        used, clipped = [], []
        w, h = self.rig.size_px
        b = self.border_px
        for k, c in enumerate(z):
            if c is None:
                continue
            if np.any((c < b) | (c > (w - 1 - b, h - 1 - b))):
                clipped.append(k)
            else:
                used.append(k)
        if not used:
            if clipped:
                return self._refuse(t, "at_border", tuple(clipped), f"corners within {b:g} px "
                                    f"of the image's edge in eye(s) {clipped}")
            return self._refuse(t, "not_found", (), f"no marker of id {self.marker.id}")
        eyes = tuple(used)
        starts: list[list[tuple[np.ndarray, np.ndarray]]] = []
        if len(eyes) == 2:
            kabsch = self._stereo_start(t, z[0], z[1])
            if isinstance(kabsch, MarkerMeasurement):
                return kabsch
            starts.append([kabsch])
        for k in eyes:
            starts.append(self._pnp_starts(k, z[k]))
        if not any(starts):
            return self._refuse(t, "pnp_failed", eyes, "no pose in front of the eye")
        return self._fit(t, eyes, [z[k] for k in eyes], starts)

    # -- the start poses --------------------------------------------------------------------

    def _stereo_start(self, t: float, z_left: np.ndarray, z_right: np.ndarray
                      ) -> tuple[np.ndarray, np.ndarray] | MarkerMeasurement:
        """The epipolar check, the corners' DLT and the rigid fit onto them (step 2)."""
        left, right = self.rig.eyes
        xl, xr = normalized_points(left, z_left), normalized_points(right, z_right)
        hl, hr = np.column_stack([xl, np.ones(4)]), np.column_stack([xr, np.ones(4)])
        Exr, Etxl = hr @ self._E.T, hl @ self._E
        num = np.abs(np.einsum("ij,ij->i", hl, Exr))
        den = np.sqrt(Exr[:, 0] ** 2 + Exr[:, 1] ** 2 + Etxl[:, 0] ** 2 + Etxl[:, 1] ** 2)
        d_px = self._f_px * num / np.maximum(den, 1e-300)
        if float(d_px.max()) > self.epipolar_tol_px:
            return self._refuse(t, "epipolar", (0, 1), f"Sampson distance {d_px.max():.2f} px "
                                f"> {self.epipolar_tol_px:g} px")
        A = np.empty((4, 4, 4))
        for k, (eye, x) in enumerate(((left, xl), (right, xr))):
            R, te = eye.T_camera_eye[:3, :3], eye.T_camera_eye[:3, 3]
            P = np.column_stack([R.T, -R.T @ te])
            A[:, 2 * k] = x[:, :1] * P[2] - P[0]
            A[:, 2 * k + 1] = x[:, 1:] * P[2] - P[1]
        X = np.linalg.svd(A)[2][:, -1, :]
        if np.any(np.abs(X[:, 3]) < 1e-12):
            return self._refuse(t, "behind_camera", (0, 1), "a corner at infinity (parallel "
                                "rays)")
        Q = X[:, :3] / X[:, 3:]
        for k, eye in enumerate(self.rig.eyes):
            Z = (Q - eye.T_camera_eye[:3, 3]) @ eye.T_camera_eye[:3, 2]
            if np.any(Z <= 0.0):
                return self._refuse(t, "behind_camera", (0, 1), f"triangulated depth "
                                    f"{Z.min():.3f} m in eye {k}")
        return _kabsch(self._corners_m, Q)

    def _pnp_starts(self, k: int, z: np.ndarray) -> list[tuple[np.ndarray, np.ndarray]]:
        """Eye k's IPPE candidates in front of it, in the rig frame (step 3)."""
        cv2 = self._cv2
        K, dist = self._K[k]
        n, rvecs, tvecs, _ = cv2.solvePnPGeneric(self._corners_m, z.reshape(4, 1, 2), K, dist,
                                                 flags=cv2.SOLVEPNP_IPPE_SQUARE)
        T_ce = self.rig.eyes[k].T_camera_eye
        out = []
        for rvec, tvec in zip(rvecs[:n], tvecs[:n], strict=True):
            if tvec[2, 0] > 0.0:
                R = T_ce[:3, :3] @ cv2.Rodrigues(rvec)[0]
                out.append((R, T_ce[:3, :3] @ tvec.ravel() + T_ce[:3, 3]))
        return out

    # -- the fit and its covariance ---------------------------------------------------------

    def _residuals(self, eyes: EyeStack, z: np.ndarray, R: np.ndarray, t: np.ndarray
                   ) -> tuple[np.ndarray, np.ndarray, float]:
        """r (2 n,), J = dr / d[w, d] (2 n, 6), the smallest depth of a corner in an eye
        (z: (E, 4, 2) the corners seen by the E eyes)."""
        P = self._corners_m @ R.T + t
        uv, J_P, Z = eyes.project(P)
        J = np.empty(J_P.shape[:3] + (6,))
        J[..., :3] = J_P @ (-R @ self._skew_corners)
        J[..., 3:] = J_P
        return (uv - z).ravel(), J.reshape(-1, 6), float(Z.min())

    def _gauss_newton(self, eyes: EyeStack, z: np.ndarray, R: np.ndarray,
                      t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray,
                                              float]:
        """The pose minimizing |r|^2 from (R, t): R, t, r, J, the smallest corner depth."""
        r, J, z_min = self._residuals(eyes, z, R, t)
        tol = 1e-3 * self.sigma_px ** 2
        for _ in range(self.iterations):
            if not (z_min > 0.0 and np.all(np.isfinite(J))):
                break
            JtJ = J.T @ J
            step = np.linalg.solve(JtJ + 1e-9 * np.trace(JtJ) * _EYE6, -J.T @ r)
            cost = float(r @ r)
            R, t = R @ _exp_so3(step[:3]), t + step[3:]
            r, J, z_min = self._residuals(eyes, z, R, t)
            if abs(cost - float(r @ r)) < tol:
                break
        return R, t, r, J, z_min

    def _fit(self, t_s: float, used: tuple[int, ...], z: list[np.ndarray],
             starts: list[list[tuple[np.ndarray, np.ndarray]]]) -> MarkerMeasurement:
        """Step 4 from the start groups (the rigid fit, each eye's IPPE twins); the best
        minimum, the covariance over the plausible ones."""
        eyes = self._stacks[used]
        z = np.stack(z)
        o, s2 = self.p_marker_point_m, self.sigma_px ** 2
        minima = []  # (cost, p, cov)
        found: list[np.ndarray] = []
        behind_m: list[float] = []
        for group in starts:
            if found and len(group) == 2:  # the twin nearer a minimum found leads to it
                group = [max(group, key=lambda s: min(rotation_angle_rad(s[0], Rf)
                                                      for Rf in found))]
            for R0, t0 in group:
                if any(rotation_angle_rad(R0, Rf) < _SAME_START_RAD for Rf in found):
                    continue
                R, t, r, J, z_min = self._gauss_newton(eyes, z, R0, t0)
                found.append(R)
                if z_min <= 0.0:
                    behind_m.append(z_min)
                    continue
                JtJ = J.T @ J
                if not np.all(np.isfinite(JtJ)) or np.linalg.cond(JtJ) > 1e14:
                    continue
                G = np.hstack([-R @ _skew(o), np.eye(3)])
                cov = G @ (s2 * np.linalg.inv(JtJ)) @ G.T
                minima.append((float(r @ r), t + R @ o, 0.5 * (cov + cov.T)))
        if not minima:
            if behind_m:
                return self._refuse(t_s, "behind_camera", used, f"a fitted corner at depth "
                                    f"{min(behind_m):.3f} m")
            return self._refuse(t_s, "degenerate", used, "no finite, well-conditioned fit")
        cost, p, cov = min(minima, key=lambda m: m[0])
        rms = math.sqrt(cost / (4 * len(used)))
        if rms > self.max_reprojection_rms_px:
            return self._refuse(t_s, "reprojection", used, f"RMS reprojection error {rms:.2f} "
                                f"px > {self.max_reprojection_rms_px:g} px", rms)
        w = np.array([math.exp(-0.5 * (c - cost) / s2) for c, _, _ in minima])
        w /= w.sum()
        cov = sum(wi * (ci + np.outer(pi - p, pi - p))
                  for wi, (_, pi, ci) in zip(w, minima, strict=True))
        p = p.copy()
        for a in (p, cov):
            a.setflags(write=False)
        return MarkerMeasurement(t_s, p, cov, used, rms)

    @staticmethod
    def _refuse(t: float, reason: str, eyes: tuple[int, ...], detail: str,
                rms: float = math.nan) -> MarkerMeasurement:
        return MarkerMeasurement(t, _NAN3, _NAN33, eyes, rms, reason, detail)
