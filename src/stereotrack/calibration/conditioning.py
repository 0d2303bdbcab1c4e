"""Whether a set of pictures can determine the leader's base and the camera on the flange.

The unknowns X (leader base) and Z (camera on the flange) are separable only through the
follower's flange rotating between pictures (the hand-eye condition of AX = ZB): with the
flange's orientation the same in every picture (one pose, or a pure translation), a shift d of
the camera on the flange is undone by shifting the leader's base by R_flange d; with rotations
about one axis only, the camera's offset along that axis stays free. So, before any solve:

* all pictures from one pose (both robots' tool0 poses within 1 mm and 0.1 degrees): refused;
* the follower's flange rotations R_F0^T R_Fi spanning less than ``MIN_SPREAD_DEG`` about any
  second axis (the second singular value of the stacked rotation vectors, in degrees): refused
  as a pure translation or a rotation about one axis;

and after the solve, the Jacobian with its columns scaled to unit length (metres and radians
made comparable) must have a condition number below ``MAX_CONDITION``.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.spatial.transform import Rotation

from stereotrack.calibration.errors import DegeneratePosesError
from stereotrack.calibration.observations import Observation

__all__ = ["MAX_CONDITION", "MIN_SPREAD_DEG", "check_pose_set", "check_jacobian"]

MIN_SPREAD_DEG = 2.0
MAX_CONDITION = 1e6
PARAMETER_NAMES = ("base rx", "base ry", "base rz", "base x", "base y", "base z",
                   "camera rx", "camera ry", "camera rz", "camera x", "camera y", "camera z")


def _same_pose(A: np.ndarray, B: np.ndarray) -> bool:
    angle = math.degrees(Rotation.from_matrix(A[:3, :3].T @ B[:3, :3]).magnitude())
    return angle < 0.1 and float(np.linalg.norm(A[:3, 3] - B[:3, 3])) < 1e-3


def check_pose_set(observations: list[Observation]) -> None:
    """Refuse a set of pictures whose poses cannot determine X and Z (module docstring)."""
    F = [o.T_fbase_flange for o in observations]
    L = [o.T_lbase_tool0 for o in observations]
    n = len(observations)
    if all(_same_pose(F[0], f) and _same_pose(L[0], m) for f, m in zip(F, L, strict=True)):
        raise DegeneratePosesError(
            f"all {n} pictures were taken from one pose (both robots' tool0 within 1 mm and "
            f"0.1 deg): the leader's base and the camera on the flange cannot be told apart; "
            f"move the leader (and the follower after it) between pictures")
    rotvecs = np.array([Rotation.from_matrix(F[0][:3, :3].T @ f[:3, :3]).as_rotvec()
                        for f in F])
    s = np.degrees(np.linalg.svd(rotvecs, compute_uv=False)) if n > 1 else np.zeros(1)
    if s[0] < MIN_SPREAD_DEG:
        raise DegeneratePosesError(
            f"the follower's flange turns by at most {s[0]:.2g} deg between the {n} pictures (a "
            f"pure translation): the camera's place on the flange is then not determined; the "
            f"flange must turn about two different axes (at least {MIN_SPREAD_DEG:g} deg)")
    if s.size < 2 or s[1] < MIN_SPREAD_DEG:
        second = 0.0 if s.size < 2 else s[1]
        raise DegeneratePosesError(
            f"the follower's flange turns about one axis only ({second:.2g} deg about any "
            f"other): the camera's offset along that axis is then not determined; the flange "
            f"must turn about two different axes (at least {MIN_SPREAD_DEG:g} deg)")


def check_jacobian(J: np.ndarray) -> float:
    """The column-scaled condition number of the solve's Jacobian; refuses above
    ``MAX_CONDITION`` naming the least determined parameter combination."""
    norms = np.linalg.norm(J, axis=0)
    if np.any(norms == 0):
        i = int(np.flatnonzero(norms == 0)[0])
        raise DegeneratePosesError(f"the pictures say nothing about the {PARAMETER_NAMES[i]} "
                                   f"parameter (its Jacobian column is zero)")
    _, s, Vt = np.linalg.svd(J / norms, full_matrices=False)
    cond = float(s[0] / s[-1]) if s[-1] > 0 else math.inf
    if not cond < MAX_CONDITION:
        weak = np.argsort(-np.abs(Vt[-1]))[:3]
        names = ", ".join(PARAMETER_NAMES[i] for i in weak)
        raise DegeneratePosesError(f"the pictures do not determine the unknowns (condition "
                                   f"number {cond:.3g} > {MAX_CONDITION:.0e}); least determined: "
                                   f"{names}")
    return cond
