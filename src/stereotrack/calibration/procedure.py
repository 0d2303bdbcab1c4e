"""The calibration from pictures: detect the marker in each, solve, and state the result in
the cell file's terms.

Each :class:`Frame` is a picture with both robots' joint positions when it was taken. A
picture without the marker (or with a marker PnP cannot place) is left out and said so in the
residual table. The result (:class:`Calibration`) holds the solution and the cell file's
values with their standard deviations (first-order propagation,
:func:`stereotrack.calibration.uncertainty.propagate`):

    leader base  T_world_lbase = T_world_fbase X           -> [leader] base_xyz_m, base_rpy_deg
    camera       T_flange_camera = Z T_camera_optical^-1    -> [follower.camera] xyz_m, rpy_deg
"""

from __future__ import annotations

import logging
from dataclasses import dataclass
from typing import Any

import numpy as np

from stereotrack.calibration.cell_model import CellModel
from stereotrack.calibration.detect import MarkerDetector
from stereotrack.calibration.observations import Observation
from stereotrack.calibration.solver import ImageResidual, Solution, solve
from stereotrack.calibration.transforms import perturbed, xyz_rpy_from_T
from stereotrack.calibration.uncertainty import propagate

log = logging.getLogger(__name__)

__all__ = ["Calibration", "Frame", "PoseValue", "calibrate_frames"]


@dataclass(frozen=True)
class Frame:
    name: str
    image: np.ndarray
    """(H, W) or (H, W, 3) uint8."""
    q_follower_rad: np.ndarray
    q_leader_rad: np.ndarray


@dataclass(frozen=True)
class PoseValue:
    """A pose as the cell file writes it, with standard deviations."""

    xyz_m: tuple[float, float, float]
    rpy_deg: tuple[float, float, float]
    xyz_std_mm: tuple[float, float, float]
    rpy_std_deg: tuple[float, float, float]


@dataclass(frozen=True)
class Calibration:
    solution: Solution
    leader_base: PoseValue
    """In the world (the cell file's frame)."""
    camera: PoseValue
    """On the flange link ``flange``."""
    flange: str
    T_world_lbase: np.ndarray
    T_flange_camera: np.ndarray


def _pose_value(g_of_theta, cov: np.ndarray) -> PoseValue:  # noqa: ANN001
    value, c = propagate(g_of_theta, cov)
    std = np.sqrt(np.clip(np.diag(c), 0.0, None))
    return PoseValue(tuple(value[:3]), tuple(value[3:]), tuple(1e3 * std[:3]),  # type: ignore[arg-type]
                     tuple(std[3:]))  # type: ignore[arg-type]


def calibrate_frames(cell: Any, frames: list[Frame], model: CellModel | None = None
                     ) -> Calibration:
    """Detect, solve, state (module docstring); raises CalibrationError and its subclasses."""
    model = model or CellModel(cell)
    detector = MarkerDetector(cell.marker)
    observations: list[Observation] = []
    rejected: list[ImageResidual] = []
    for f in frames:
        d = detector.detect(f.image)
        if d is None:
            rejected.append(ImageResidual(f.name, float("nan"), float("nan"), False,
                                          "marker not found"))
            continue
        observations.append(Observation(f.name, d.corners_px, model.T_fbase_flange(
            f.q_follower_rad), model.T_lbase_tool0(f.q_leader_rad)))
    log.info("marker found in %d of %d pictures", len(observations), len(frames))
    return calibrate_observations(cell, observations, tuple(rejected), len(frames), model)


def calibrate_observations(cell: Any, observations: list[Observation],
                           rejected: tuple[ImageResidual, ...] = (), total: int | None = None,
                           model: CellModel | None = None) -> Calibration:
    model = model or CellModel(cell)
    sol = solve(observations, cell.marker, cell.intrinsics, model.X_nominal, model.Z_nominal,
                rejected, total)
    X, Z = sol.T_fbase_lbase, sol.T_flange_optical
    cov = sol.uncertainty.covariance

    def base(theta: np.ndarray) -> np.ndarray:
        xyz, rpy = xyz_rpy_from_T(model.T_world_fbase @ perturbed(X, theta[0:3], theta[3:6]))
        return np.concatenate([xyz, rpy])

    def camera(theta: np.ndarray) -> np.ndarray:
        T = model.T_flange_camera(perturbed(Z, theta[6:9], theta[9:12]))
        xyz, rpy = xyz_rpy_from_T(T)
        return np.concatenate([xyz, rpy])

    return Calibration(sol, _pose_value(base, cov), _pose_value(camera, cov), model.flange,
                       model.T_world_fbase @ X, model.T_flange_camera(Z))
