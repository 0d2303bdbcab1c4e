"""The follower camera's image with the marker drawn at its true pose (the simulated cell).

The scene (the leader, the gantry, the floor) is the viewer's pinhole picture
(:class:`stereotrack.view.camera_image.CameraImageRenderer`, square pixels, focal length
``fx``, centre ((W - 1) / 2, (H - 1) / 2)); the marker is drawn into it through its
``overlay`` hook: the ArUco bits (``cv2.aruco.generateImageMarker``) on a white plate (a quiet
zone of a quarter side all round), warped by the homography H that maps the texture's corners
onto the projections of the marker's corners,

    [u, v, 1]^T ~ H [x_texture, y_texture, 1]^T,

rendered 4x supersampled over the plate's bounding box and averaged down (anti-aliased
edges, as a real sensor integrates over its pixels). It is drawn only when its face is turned
toward the camera and over whatever the scene has there (it is mounted in front of the tool,
facing the camera; occlusion by the leader's links is not modelled). Then, if the true
intrinsics are not that pinhole (another fy, principal point, distortion), the picture is
remapped onto them: each pixel of the true camera takes the pinhole's colour at its
undistorted ray (``cv2.undistortPoints``, bilinear).

Image defects (:class:`ImageDefects`), drawn from the renderer's seeded generator:
``corner_noise_px`` displaces each of the marker's four drawn corners by N(0, s^2) per
coordinate (the marker is drawn through the displaced corners, so a perfect detector sees
exactly that noise), ``blur_px`` a Gaussian blur of that standard deviation, and
``intensity_noise`` white noise on the grey levels (0-255).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from stereotrack.calibration.marker import CameraIntrinsics, MarkerSpec
from stereotrack.calibration.transforms import inverse
from stereotrack.errors import InvalidInputError
from stereotrack.robot import Robot

__all__ = ["ImageDefects", "MarkerImageRenderer", "RenderedImage", "import_cv2"]

_SUPERSAMPLE = 4
_CELL_PX = 40
_QUIET_ZONE = 0.25
"""The white plate's margin around the marker's black square, as a share of its side."""


def import_cv2():  # noqa: ANN201
    """OpenCV (extra ``calibrate``), or one clear error."""
    try:
        import cv2
    except ImportError:
        from stereotrack.view.errors import MissingExtraError

        raise MissingExtraError("cv2", "calibrate", "the marker calibration") from None
    return cv2


@dataclass(frozen=True)
class ImageDefects:
    corner_noise_px: float = 0.0
    blur_px: float = 0.0
    intensity_noise: float = 0.0

    def __post_init__(self) -> None:
        for name in ("corner_noise_px", "blur_px", "intensity_noise"):
            v = getattr(self, name)
            if not (math.isfinite(v) and 0.0 <= v <= 50.0):
                raise InvalidInputError(name, "a value in [0, 50]", f"{v}")


@dataclass(frozen=True)
class RenderedImage:
    image: np.ndarray
    """(H, W, 3) uint8."""
    corners_px: np.ndarray | None
    """(4, 2) the marker's corners as drawn (true pose, with the drawn noise; None: not drawn)."""


def warp_onto(image: np.ndarray, texture: np.ndarray, H: np.ndarray) -> bool:
    """Paint ``texture`` (2-D uint8, its pixels' centres at integers) into ``image`` (H x W
    grey, or H x W x 3: the same grey in each channel; uint8 rounded, or float) through the
    homography ``H`` (texture to image pixels), anti-aliased: warped ``_SUPERSAMPLE`` times
    finer over the texture's bounding box, averaged down, blended by its coverage. False when
    nothing of it lands in the picture (or it is behind the camera)."""
    cv2 = import_cv2()
    h_t, w_t = texture.shape
    plate = np.array([[-0.5, -0.5, 1], [w_t - 0.5, -0.5, 1], [w_t - 0.5, h_t - 0.5, 1],
                      [-0.5, h_t - 0.5, 1]]) @ H.T
    if np.any(plate[:, 2] <= 0.0):
        return False
    plate = plate[:, :2] / plate[:, 2:]
    rows, cols = image.shape[:2]
    u0 = max(int(np.floor(plate[:, 0].min())) - 1, 0)
    v0 = max(int(np.floor(plate[:, 1].min())) - 1, 0)
    u1 = min(int(np.ceil(plate[:, 0].max())) + 2, cols)
    v1 = min(int(np.ceil(plate[:, 1].max())) + 2, rows)
    if u1 <= u0 or v1 <= v0:
        return False
    ss = _SUPERSAMPLE
    S = np.array([[ss, 0.0, ss * (0.5 - u0) - 0.5], [0.0, ss, ss * (0.5 - v0) - 0.5],
                  [0.0, 0.0, 1.0]])
    size = ((u1 - u0) * ss, (v1 - v0) * ss)
    hi = cv2.warpPerspective(texture, S @ H, size, flags=cv2.INTER_LINEAR,
                             borderMode=cv2.BORDER_CONSTANT, borderValue=255)
    mask = cv2.warpPerspective(np.full_like(texture, 255), S @ H, size,
                               flags=cv2.INTER_LINEAR, borderMode=cv2.BORDER_CONSTANT,
                               borderValue=0)
    grey = cv2.resize(hi, (u1 - u0, v1 - v0), interpolation=cv2.INTER_AREA).astype(float)
    alpha = cv2.resize(mask, (u1 - u0, v1 - v0), interpolation=cv2.INTER_AREA) / 255.0
    if image.ndim == 3:
        grey, alpha = grey[..., None], alpha[..., None]
    roi = alpha * grey + (1.0 - alpha) * image[v0:v1, u0:u1].astype(float)
    if image.dtype == np.uint8:
        roi = np.clip(np.rint(roi), 0, 255)
    image[v0:v1, u0:u1] = roi.astype(image.dtype)
    return True


def _T(robot: Robot, q_rad: np.ndarray) -> np.ndarray:
    x, R = robot.camera_pose(np.asarray(q_rad, dtype=float))
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = R, x
    return T


class MarkerImageRenderer:
    """The follower camera's pictures of the marker on the leader's tool.

    Args:
        follower: the follower with its true camera frame and base (world = cell).
        leader: the leader with its true base; its camera frame is its tool0.
        marker: the marker and its true pose on tool0.
        intrinsics: the true camera.
        defects: image defects (module docstring).
        seed: the defects' generator.
    """

    def __init__(self, follower: Robot, leader: Robot, marker: MarkerSpec,
                 intrinsics: CameraIntrinsics, defects: ImageDefects | None = None,
                 seed: int = 0) -> None:
        from stereotrack.sim.cell import Cell
        from stereotrack.view.camera_image import CameraImageRenderer
        from stereotrack.view.pinhole import PinholeCamera

        cv2 = import_cv2()
        self._cv2 = cv2
        self.marker = marker
        self.intrinsics = intrinsics
        self.defects = defects or ImageDefects()
        self._rng = np.random.default_rng(seed)
        self._leader = leader.placed(leader.T_world_base)
        W, H = intrinsics.width_px, intrinsics.height_px
        fov = math.degrees(2 * math.atan(0.5 * W / intrinsics.fx_px))
        self._pinhole = PinholeCamera(W, H, fov, intrinsics.roll_deg)
        self._scene = CameraImageRenderer(Cell(follower, leader), self._pinhole, None,
                                          crosshair=False)
        dictionary = cv2.aruco.getPredefinedDictionary(getattr(cv2.aruco, marker.dictionary))
        bits = dictionary.markerSize + 2
        side = bits * _CELL_PX
        pad = int(round(_QUIET_ZONE * side))
        bitmap = cv2.aruco.generateImageMarker(dictionary, marker.id, side)
        self._texture = np.pad(bitmap, pad, constant_values=255)
        self._texture_corners = np.array([[pad, pad], [pad + side, pad], [pad + side, pad + side],
                                          [pad, pad + side]], float) - 0.5
        self._maps = None if self._is_pinhole() else self._undistort_maps()

    def _is_pinhole(self) -> bool:
        i, p = self.intrinsics, self._pinhole
        cu, cv = p.centre_px
        return (not any(i.distortion) and abs(i.fy_px - i.fx_px) < 1e-9
                and abs(i.cx_px - cu) < 1e-9 and abs(i.cy_px - cv) < 1e-9)

    def _undistort_maps(self) -> tuple[np.ndarray, np.ndarray]:
        cv2, i = self._cv2, self.intrinsics
        v, u = np.mgrid[0:i.height_px, 0:i.width_px].astype(np.float64)
        pts = np.stack([u.ravel(), v.ravel()], axis=1)[:, None, :]
        xy = cv2.undistortPoints(pts, i.K(), i.dist()).reshape(i.height_px, i.width_px, 2)
        f = self._pinhole.focal_px
        cu, cv = self._pinhole.centre_px
        return ((f * xy[..., 0] + cu).astype(np.float32), (f * xy[..., 1] + cv).astype(np.float32))

    def true_corners_px(self, q_follower_rad: np.ndarray, q_leader_rad: np.ndarray
                        ) -> np.ndarray:
        """(4, 2) projections of the marker's corners through the true camera (no noise)."""
        cv2 = self._cv2
        x, R_wi = self._scene.camera_pose(q_follower_rad)
        R_wi = self._pinhole.R_world_image(R_wi)
        T_world_optical = np.eye(4)
        T_world_optical[:3, :3], T_world_optical[:3, 3] = R_wi, x
        T_om = inverse(T_world_optical) @ _T(self._leader, q_leader_rad) @ \
            self.marker.T_tool0_marker()
        rvec = cv2.Rodrigues(T_om[:3, :3])[0]
        pts, _ = cv2.projectPoints(self.marker.corners_marker_m(), rvec, T_om[:3, 3],
                                   self.intrinsics.K(), self.intrinsics.dist())
        return pts.reshape(4, 2)

    def render(self, q_follower_rad: np.ndarray, q_leader_rad: np.ndarray) -> RenderedImage:
        """The picture at these joints (true poses), with the defects."""
        cv2 = self._cv2
        T_world_marker = _T(self._leader, q_leader_rad) @ self.marker.T_tool0_marker()
        drawn: list[np.ndarray] = []

        def overlay(image: np.ndarray, inv_depth: np.ndarray, x_world_m: np.ndarray,
                    R_world_image: np.ndarray) -> None:
            corners = self._draw_marker(image, T_world_marker, x_world_m, R_world_image)
            if corners is not None:
                drawn.append(corners)

        image = self._scene.render(q_follower_rad, q_leader_rad, None, overlay)
        if self._maps is not None:
            image = cv2.remap(image, self._maps[0], self._maps[1], cv2.INTER_LINEAR,
                              borderMode=cv2.BORDER_REPLICATE)
        d = self.defects
        if d.blur_px > 0:
            image = cv2.GaussianBlur(image, (0, 0), d.blur_px)
        if d.intensity_noise > 0:
            noisy = image + self._rng.normal(0.0, d.intensity_noise, image.shape)
            image = np.clip(np.rint(noisy), 0, 255).astype(np.uint8)
        corners = None
        if drawn:
            corners = self.true_corners_px(q_follower_rad, q_leader_rad) + \
                (drawn[0] - self._ideal_corners)
        return RenderedImage(image, corners)

    def _draw_marker(self, image: np.ndarray, T_world_marker: np.ndarray, x_world_m: np.ndarray,
                     R_world_image: np.ndarray) -> np.ndarray | None:
        """Warp the marker into the pinhole picture; its drawn corners (4, 2), or None."""
        cv2 = self._cv2
        corners_world = self.marker.corners_marker_m() @ T_world_marker[:3, :3].T + \
            T_world_marker[:3, 3]
        P = (corners_world - x_world_m) @ R_world_image
        normal = R_world_image.T @ T_world_marker[:3, 2]
        centre = P.mean(axis=0)
        if np.any(P[:, 2] <= self._pinhole.near_m) or float(normal @ centre) >= 0.0:
            self._ideal_corners = None
            return None
        f = self._pinhole.focal_px
        cu, cv = self._pinhole.centre_px
        ideal = np.column_stack([f * P[:, 0] / P[:, 2] + cu, f * P[:, 1] / P[:, 2] + cv])
        self._ideal_corners = ideal
        s = self.defects.corner_noise_px
        uv = ideal + (self._rng.normal(0.0, s, ideal.shape) if s > 0 else 0.0)
        H = cv2.getPerspectiveTransform(self._texture_corners.astype(np.float32),
                                        uv.astype(np.float32))
        if not warp_onto(image, self._texture, H):
            return None
        return uv
