"""The calibration's solver on exact synthetic projections: recovery, coverage of the stated
uncertainty, degenerate pose sets, too few pictures, the projection against OpenCV's."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation
from scipy.stats import chi2

from stereotrack.calibration import (
    CameraIntrinsics,
    DegeneratePosesError,
    MarkerSpec,
    TooFewImagesError,
)
from stereotrack.calibration.observations import Observation
from stereotrack.calibration.projection import chain_optical_marker, project_points
from stereotrack.calibration.simulated import theta_between
from stereotrack.calibration.solver import solve
from stereotrack.calibration.transforms import perturbed
from stereotrack.calibration.uncertainty import propagate

MARKER = MarkerSpec()
INTR = CameraIntrinsics(distortion=(-0.05, 0.01, 0.001, -0.0005, 0.0))


def _rot(rng: np.random.Generator, deg: float) -> np.ndarray:
    return Rotation.from_rotvec(rng.normal(size=3) * np.radians(deg)).as_matrix()


def _truth(rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    X = np.eye(4)
    X[:3, :3] = np.diag([-1.0, 1.0, -1.0]) @ _rot(rng, 2)
    X[:3, 3] = [3.8, 0.0, 2.6] + rng.normal(size=3) * 0.02
    Z = np.eye(4)
    Z[:3, :3] = _rot(rng, 5)
    Z[:3, 3] = rng.normal(size=3) * 0.03
    return X, Z


def _corners(X, Z, F, L):  # noqa: ANN001, ANN202
    T = chain_optical_marker(X, Z, F[None], L[None], MARKER.T_tool0_marker())[0]
    return project_points(INTR, MARKER.corners_marker_m() @ T[:3, :3].T + T[:3, 3])


def _observations(rng, X, Z, n=20, noise_px=0.0, rotate=True, one_pose=False):  # noqa: ANN001, ANN202
    obs = []
    F0 = L0 = None
    for i in range(n):
        F = np.eye(4)
        F[:3, :3] = _rot(rng, 20) if rotate else np.eye(3)
        F[:3, 3] = [0.8, 0.0, 1.5] + rng.normal(size=3) * 0.3
        T_om = np.eye(4)  # the marker ~2 m in front of the camera, facing it
        T_om[:3, :3] = Rotation.from_euler("x", 180, degrees=True).as_matrix() @ _rot(rng, 15)
        T_om[:3, 3] = [rng.normal() * 0.2, rng.normal() * 0.2, 2.0 + rng.normal() * 0.2]
        L = np.linalg.inv(X) @ F @ Z @ T_om @ np.linalg.inv(MARKER.T_tool0_marker())
        if one_pose:
            F0 = F if F0 is None else F0
            L0 = L if L0 is None else L0
            F, L = F0, L0
        c = _corners(X, Z, F, L) + rng.normal(size=(4, 2)) * noise_px
        obs.append(Observation(f"img{i}", c, F, L))
    return obs


def _nominal(rng, X, Z):  # noqa: ANN001, ANN202
    def off(a_deg, t_m):  # noqa: ANN001, ANN202
        w = rng.normal(size=3)
        d = rng.normal(size=3)
        return np.radians(a_deg) * w / np.linalg.norm(w), t_m * d / np.linalg.norm(d)

    return perturbed(X, *off(2.0, 0.02)), perturbed(Z, *off(1.0, 0.005))


def test_projection_is_opencvs() -> None:
    import cv2

    rng = np.random.default_rng(1)
    P = rng.normal(size=(50, 3)) * [0.5, 0.4, 0.3] + [0, 0, 2]
    mine = project_points(INTR, P)
    theirs = cv2.projectPoints(P, np.zeros(3), np.zeros(3), INTR.K(), INTR.dist())[0]
    np.testing.assert_allclose(mine, theirs.reshape(-1, 2), atol=1e-6)
    assert np.all(np.isnan(project_points(INTR, np.array([[0.0, 0.0, -1.0]]))))


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_recovers_exact_transforms(seed: int) -> None:
    rng = np.random.default_rng(seed)
    X, Z = _truth(rng)
    obs = _observations(rng, X, Z)
    sol = solve(obs, MARKER, INTR, *_nominal(rng, X, Z))
    np.testing.assert_allclose(sol.T_fbase_lbase, X, atol=1e-6)
    np.testing.assert_allclose(sol.T_flange_optical, Z, atol=1e-6)
    assert sol.images_used == 20 and sol.rms_px < 1e-6
    assert sol.T_fbase_lbase_opencv is not None  # OpenCV's start exists and is near
    np.testing.assert_allclose(sol.T_fbase_lbase_opencv, X, atol=1e-4)


def test_noise_within_stated_uncertainty_coverage() -> None:
    """theta's error against the covariance: chi^2 (12 dof) within its 95 % quantile in most
    trials, and every parameter within 3 sigma in nearly all."""
    rng = np.random.default_rng(7)
    inside, within_3s, trials = 0, 0, 16
    for _ in range(trials):
        X, Z = _truth(rng)
        obs = _observations(rng, X, Z, noise_px=0.5)
        sol = solve(obs, MARKER, INTR, *_nominal(rng, X, Z))
        err = theta_between(X, Z, sol.T_fbase_lbase, sol.T_flange_optical)
        inside += sol.uncertainty.mahalanobis2(err) <= chi2.ppf(0.95, 12)
        within_3s += int(np.sum(np.abs(err) <= 3 * sol.uncertainty.std))
        assert 0.35 < sol.uncertainty.sigma_px < 0.65
    assert inside / trials >= 0.8
    assert within_3s / (12 * trials) >= 0.95


def test_an_outlier_is_dropped() -> None:
    rng = np.random.default_rng(3)
    X, Z = _truth(rng)
    obs = _observations(rng, X, Z, noise_px=0.3)
    bad = obs[5]
    obs[5] = bad._replace(corners_px=bad.corners_px + [25.0, -10.0])
    sol = solve(obs, MARKER, INTR, *_nominal(rng, X, Z))
    dropped = [r for r in sol.residuals if not r.used]
    assert [r.name for r in dropped] == ["img5"] and "outlier" in dropped[0].reason
    assert sol.images_used == 19
    np.testing.assert_allclose(sol.T_fbase_lbase[:3, 3], X[:3, 3], atol=2e-3)


def test_one_pose_refused() -> None:
    rng = np.random.default_rng(4)
    X, Z = _truth(rng)
    obs = _observations(rng, X, Z, one_pose=True)
    with pytest.raises(DegeneratePosesError, match="one pose"):
        solve(obs, MARKER, INTR, X, Z)


def test_pure_translation_refused() -> None:
    rng = np.random.default_rng(5)
    X, Z = _truth(rng)
    obs = _observations(rng, X, Z, rotate=False)
    with pytest.raises(DegeneratePosesError, match="pure translation"):
        solve(obs, MARKER, INTR, X, Z)


def test_rotation_about_one_axis_refused() -> None:
    rng = np.random.default_rng(6)
    X, Z = _truth(rng)
    obs = _observations(rng, X, Z)
    axis_only = []
    for k, o in enumerate(obs):
        F = o.T_fbase_flange.copy()
        F[:3, :3] = Rotation.from_rotvec([0, 0, 0.05 * k]).as_matrix()
        axis_only.append(o._replace(T_fbase_flange=F))
    with pytest.raises(DegeneratePosesError, match="one axis"):
        solve(axis_only, MARKER, INTR, X, Z)


def test_too_few_pictures_said() -> None:
    rng = np.random.default_rng(8)
    X, Z = _truth(rng)
    obs = _observations(rng, X, Z, n=3)
    with pytest.raises(TooFewImagesError, match="seen in 3 of 3 images"):
        solve(obs, MARKER, INTR, X, Z)
    with pytest.raises(TooFewImagesError, match="not seen in any image"):
        solve([], MARKER, INTR, X, Z)


def test_propagation_against_monte_carlo() -> None:
    """The delta method of the uncertainty module against samples of a smooth map."""
    rng = np.random.default_rng(9)
    A = rng.normal(size=(3, 3))
    cov = A @ A.T * 1e-6

    def g(t: np.ndarray) -> np.ndarray:
        return np.array([np.sin(t[0]) + t[1] ** 2, np.exp(t[2]), t[0] * 3 - t[1]])

    _, c = propagate(g, cov)
    samples = np.array([g(s) for s in rng.multivariate_normal(np.zeros(3), cov, 20000)])
    np.testing.assert_allclose(c, np.cov(samples.T), rtol=0.05, atol=0.05 * float(np.max(c)))
