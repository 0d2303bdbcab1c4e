"""Pictures of markers at known poses in each eye of a rig (:mod:`stereotrack.video.rig`): the
rendered truth the marker measurement is tested and benchmarked against.

Each marker (its pose T_camera_marker in the rig frame, the marker frame of
:mod:`stereotrack.calibration.marker`) is drawn as in :mod:`stereotrack.calibration.render`:
the ArUco / AprilTag bits (``cv2.aruco.generateImageMarker``) on a white plate (a quiet zone of
a quarter side all round), warped by the homography H that maps the texture's corners onto the
eye's ideal pinhole projections of the marker's corners (the eye's fx, fy, cx, cy without
distortion, where a plane's picture is exactly a homography),

    [u, v, 1]^T ~ H [x_texture, y_texture, 1]^T,

4x supersampled over the plate's bounding box and averaged down. A marker is drawn in an eye
only if all its corners are in front of the eye (Z > 1 cm) and its printed face is turned
toward the eye. If the eye has distortion, the picture is then remapped onto it: each pixel
takes the pinhole picture's colour at its undistorted ray (bilinear), so the drawn corners sit
at the eye's full projection (:meth:`stereotrack.video.rig.EyeModel.project`).

Defects: ``corner_noise_px`` displaces each drawn corner by N(0, s^2) per coordinate in the
pinhole picture (a perfect detector sees that noise), ``intensity_noise`` adds white noise to
the grey levels (0-255). The background is a fixed, seeded smooth grey texture. Markers drawn
later cover earlier ones; nothing else occludes.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import NamedTuple

import numpy as np

from stereotrack.calibration.marker import MarkerSpec
from stereotrack.calibration.render import import_cv2, warp_onto
from stereotrack.video.rig import CameraRig, EyeModel
from stereotrack.vision.eye_projection import K_matrix

__all__ = ["MarkerPairRenderer", "RenderedPair"]

_CELL_PX = 40
_QUIET_ZONE = 0.25
_NEAR_M = 0.01


class RenderedPair(NamedTuple):
    eyes: tuple[np.ndarray, ...]
    """One (H, W, 3) uint8 RGB picture per eye of the rig."""
    corners_px: tuple[tuple[np.ndarray | None, ...], ...]
    """Per eye, per marker: its (4, 2) corners as drawn (the noise included), None if not
    drawn in that eye."""


class MarkerPairRenderer:
    """Draws markers of one dictionary and size into each eye of ``rig`` (module docstring).

    Args:
        rig: the eyes (one or two).
        marker: the dictionary and the side ``size_m`` (its ``id`` is the default id drawn).
        seed: the background texture's and the noise's generator.
    """

    def __init__(self, rig: CameraRig, marker: MarkerSpec, seed: int = 0) -> None:
        cv2 = import_cv2()
        self._cv2 = cv2
        self.rig = rig
        self.marker = marker
        self._rng = np.random.default_rng(seed)
        self._dictionary = cv2.aruco.getPredefinedDictionary(getattr(cv2.aruco,
                                                                     marker.dictionary))
        self._textures: dict[int, np.ndarray] = {}
        w, h = rig.size_px
        coarse = self._rng.uniform(60.0, 200.0, (h // 16 + 2, w // 16 + 2)).astype(np.float32)
        self._background = cv2.resize(coarse, (w, h), interpolation=cv2.INTER_CUBIC)
        self._maps = tuple(self._undistort_maps(e) if any(e.distortion) else None
                           for e in rig.eyes)

    def _texture(self, marker_id: int) -> tuple[np.ndarray, np.ndarray]:
        """The plate's picture and its black square's corners (texture pixels)."""
        cv2 = self._cv2
        if marker_id not in self._textures:
            side = (self._dictionary.markerSize + 2) * _CELL_PX
            pad = int(round(_QUIET_ZONE * side))
            bitmap = cv2.aruco.generateImageMarker(self._dictionary, marker_id, side)
            self._textures[marker_id] = np.pad(bitmap, pad, constant_values=255)
        tex = self._textures[marker_id]
        pad = (tex.shape[0] - (self._dictionary.markerSize + 2) * _CELL_PX) // 2
        far = tex.shape[0] - pad
        corners = np.array([[pad, pad], [far, pad], [far, far], [pad, far]], float) - 0.5
        return tex, corners

    def _undistort_maps(self, eye: EyeModel) -> tuple[np.ndarray, np.ndarray]:
        cv2 = self._cv2
        v, u = np.mgrid[0:eye.height_px, 0:eye.width_px].astype(np.float64)
        pts = np.stack([u.ravel(), v.ravel()], axis=1)[:, None, :]
        xy = cv2.undistortPoints(pts, K_matrix(eye), np.asarray(eye.distortion))
        xy = xy.reshape(eye.height_px, eye.width_px, 2)
        return ((eye.fx_px * xy[..., 0] + eye.cx_px).astype(np.float32),
                (eye.fy_px * xy[..., 1] + eye.cy_px).astype(np.float32))

    def render(self, T_camera_marker: Sequence[np.ndarray], ids: Sequence[int] | None = None,
               corner_noise_px: float = 0.0, intensity_noise: float = 0.0) -> RenderedPair:
        """Every eye's picture of the markers at these poses (4 x 4, rig frame), of these ids
        (default: all the spec's id)."""
        cv2 = self._cv2
        ids = [self.marker.id] * len(T_camera_marker) if ids is None else list(ids)
        pictures, corners = [], []
        for k, eye in enumerate(self.rig.eyes):
            grey = self._background.copy()
            drawn: list[np.ndarray | None] = []
            for T, marker_id in zip(T_camera_marker, ids, strict=True):
                drawn.append(self._draw(grey, eye, np.asarray(T, float), marker_id,
                                        corner_noise_px))
            if self._maps[k] is not None:
                grey = cv2.remap(grey, *self._maps[k], cv2.INTER_LINEAR,
                                 borderMode=cv2.BORDER_REPLICATE)
                drawn = [None if c is None else self._distorted(eye, c) for c in drawn]
            if intensity_noise > 0.0:
                grey = grey + self._rng.normal(0.0, intensity_noise, grey.shape)
            grey8 = np.clip(np.rint(grey), 0, 255).astype(np.uint8)
            pictures.append(np.repeat(grey8[..., None], 3, axis=2))
            corners.append(tuple(drawn))
        return RenderedPair(tuple(pictures), tuple(corners))

    @staticmethod
    def _distorted(eye: EyeModel, uv_ideal: np.ndarray) -> np.ndarray:
        """Ideal pinhole pixels moved to where the distorted eye sees their rays."""
        x = (uv_ideal - (eye.cx_px, eye.cy_px)) / (eye.fx_px, eye.fy_px)
        R, t = eye.T_camera_eye[:3, :3], eye.T_camera_eye[:3, 3]
        rays = np.column_stack([x, np.ones(len(x))]) @ R.T + t
        return np.array([eye.project(p) for p in rays], dtype=float)

    def _draw(self, grey: np.ndarray, eye: EyeModel, T: np.ndarray, marker_id: int,
              noise_px: float) -> np.ndarray | None:
        """Warp one marker into the eye's pinhole picture; its drawn corners (4, 2), or None."""
        cv2 = self._cv2
        R_e, t_e = eye.T_camera_eye[:3, :3], eye.T_camera_eye[:3, 3]
        P = (self.marker.corners_marker_m() @ T[:3, :3].T + T[:3, 3] - t_e) @ R_e
        normal = R_e.T @ T[:3, 2]
        if np.any(P[:, 2] <= _NEAR_M) or float(normal @ P.mean(axis=0)) >= 0.0:
            return None
        uv = P[:, :2] / P[:, 2:] * (eye.fx_px, eye.fy_px) + (eye.cx_px, eye.cy_px)
        if noise_px > 0.0:
            uv = uv + self._rng.normal(0.0, noise_px, uv.shape)
        tex, tex_corners = self._texture(marker_id)
        H = cv2.getPerspectiveTransform(tex_corners.astype(np.float32), uv.astype(np.float32))
        if not warp_onto(grey, tex, H):
            return None
        return uv
