"""Finding the marker in a picture and its pose in the camera: OpenCV's ArUco detector
(``cv2.aruco.ArucoDetector``, the API of OpenCV >= 4.7, with sub-pixel corner refinement) and
``cv2.solvePnPGeneric`` with ``SOLVEPNP_IPPE_SQUARE`` (the planar square's two candidate
poses) refined by Levenberg-Marquardt (``cv2.solvePnPRefineLM``).

A square seen nearly face-on has two poses that fit its corners almost equally well (IPPE's
ambiguity); with ``T_optical_marker_hint`` (e.g. the pose the nominal cell predicts) the
candidate nearer it in rotation is taken, else the one with the smaller reprojection error.
The pose only seeds the start of the calibration (:mod:`stereotrack.calibration.solver`),
which works on the corners themselves.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from stereotrack.calibration.marker import CameraIntrinsics, MarkerSpec
from stereotrack.calibration.render import import_cv2
from stereotrack.calibration.transforms import rotation_angle_rad

__all__ = ["Detection", "MarkerDetector", "marker_pose"]


class Detection(NamedTuple):
    corners_px: np.ndarray
    """(4, 2) the marker's corners (top-left, top-right, bottom-right, bottom-left)."""
    ids_seen: tuple[int, ...]
    """Every marker id the detector found in the picture (of the marker's dictionary)."""


class MarkerDetector:
    """Detects one marker (its dictionary and id) in pictures.

    ``min_marker_distance_rate`` (None: OpenCV's 0.125) is the detector's
    ``minMarkerDistanceRate``: of two candidate squares nearer than this share of the smaller
    one's perimeter only one is kept, and the outline of a white plate around the marker with
    a quiet zone of a quarter side or less is such a neighbour (0.05 keeps the marker).
    """

    def __init__(self, marker: MarkerSpec, min_marker_distance_rate: float | None = None
                 ) -> None:
        cv2 = import_cv2()
        self._cv2 = cv2
        self.marker = marker
        dictionary = cv2.aruco.getPredefinedDictionary(getattr(cv2.aruco, marker.dictionary))
        params = cv2.aruco.DetectorParameters()
        params.cornerRefinementMethod = cv2.aruco.CORNER_REFINE_SUBPIX
        params.cornerRefinementWinSize = 5
        params.cornerRefinementMaxIterations = 100
        params.cornerRefinementMinAccuracy = 1e-3
        if min_marker_distance_rate is not None:
            params.minMarkerDistanceRate = float(min_marker_distance_rate)
        self._detector = cv2.aruco.ArucoDetector(dictionary, params)

    def detect(self, image: np.ndarray) -> Detection | None:
        """The marker's corners in a picture ((H, W) or (H, W, 3) uint8), None if not found."""
        cv2 = self._cv2
        grey = image if image.ndim == 2 else cv2.cvtColor(image, cv2.COLOR_RGB2GRAY)
        corners, ids, _ = self._detector.detectMarkers(grey)
        if ids is None:
            return None
        seen = tuple(int(i) for i in ids.ravel())
        for c, i in zip(corners, seen, strict=True):
            if i == self.marker.id:
                return Detection(np.asarray(c, dtype=float).reshape(4, 2), seen)
        return None


def marker_pose(corners_px: np.ndarray, marker: MarkerSpec, intrinsics: CameraIntrinsics,
                T_optical_marker_hint: np.ndarray | None = None) -> np.ndarray | None:
    """T_optical_marker (4x4) from the four corners, None if PnP finds no pose."""
    cv2 = import_cv2()
    obj = marker.corners_marker_m().astype(np.float64)
    img = np.asarray(corners_px, dtype=np.float64).reshape(4, 1, 2)
    K, dist = intrinsics.K(), intrinsics.dist()
    n, rvecs, tvecs, errors = cv2.solvePnPGeneric(obj, img, K, dist,
                                                  flags=cv2.SOLVEPNP_IPPE_SQUARE)
    if n == 0:
        return None
    candidates = []
    for rvec, tvec in zip(rvecs, tvecs, strict=True):
        rvec, tvec = cv2.solvePnPRefineLM(obj, img, K, dist, rvec.copy(), tvec.copy())
        T = np.eye(4)
        T[:3, :3] = cv2.Rodrigues(rvec)[0]
        T[:3, 3] = tvec.ravel()
        if T[2, 3] > 0:
            candidates.append(T)
    if not candidates:
        return None
    if T_optical_marker_hint is not None:
        return min(candidates,
                   key=lambda T: rotation_angle_rad(T[:3, :3], T_optical_marker_hint[:3, :3]))
    return candidates[0]  # solvePnPGeneric sorts by reprojection error
