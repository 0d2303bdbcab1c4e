"""One Kalman filter on the target point from every source, each with its own noise and
latency: the leader's joints (through its kinematics on the base the cell file believes), its
commanded motion, and the image (the marker measured by the follower's camera).

The state, motion and measurement models are those of :mod:`stereotrack.estimation.
fusion_model`. Every measurement carries the time it refers to (``t_s``: a joints sample's
instant, an image's capture) and may arrive late and out of order (an image result comes
tens of ms after its capture, after the joints samples taken meanwhile). The filter keeps the
measurements of the last ``window_s`` in time order with the posterior after each; a
measurement older than the newest one is inserted in its place and the filter re-runs from the
posterior before it (state buffering and re-filtering: the result is the one the filter would
have given had everything arrived in order). A measurement older than the window is refused.

Gating: a position measurement (joints, image) whose normalized innovation squared
nu^T S^-1 nu exceeds ``gate_nis`` (chi^2, 3 dof: 16.3 is 1 in 1000) is refused and leaves the
state as it was (a jump, a mismatched marker). The commanded motion is not gated.

Lost and found, by the age of the last accepted position measurement at the time predicted:

* up to ``stale_s``: TRACKING;
* up to ``coast_s``: COASTING: the motion model carries the estimate (up to
  ``model_horizon_s`` past the last measurement its full constant-jerk prediction, beyond it
  constant velocity, so a stale jerk does not fling it away);
* beyond: HOLDING: the position reached at ``coast_s``, at rest (v = 0).

A position measurement after more than ``coast_s`` without one re-acquires: the kinematic
states restart from it (the base error estimate is kept), without the gate. The image's own
state (seen, lost) is reported beside: ``vision_age_s``.

Bad input: non-finite values are skipped and counted (``n_skipped_nonfinite``); wrong shapes
and a negative noise raise InvalidInputError.
"""

from __future__ import annotations

import bisect
import math
from dataclasses import dataclass, field
from enum import StrEnum
from typing import NamedTuple

import numpy as np

from stereotrack.errors import InvalidInputError
from stereotrack.estimation.fusion_model import (
    N_STATES,
    joints_rows,
    motion_matrices,
    position_rows,
    velocity_rows,
)

__all__ = ["FusedEstimate", "FusedStatus", "FusedTargetEstimator", "FusionSettings", "Source",
           "UpdateResult"]


_POSITION_PRIOR_M = 1.0
"""The position's spread before its first measurement (and at a re-acquisition): the first
measurement is an ordinary update from it, so the position inherits the base error's
uncertainty through the joints' model."""


class Source(StrEnum):
    JOINTS = "joints"
    VISION = "vision"
    COMMAND = "command"


class FusedStatus(StrEnum):
    NO_DATA = "no_data"
    TRACKING = "tracking"
    COASTING = "coasting"
    HOLDING = "holding"


class UpdateResult(StrEnum):
    ACCEPTED = "accepted"
    REACQUIRED = "reacquired"
    WAITING = "waiting"
    """A commanded velocity before any position: kept, used once a position comes."""
    REJECTED_GATE = "rejected_gate"
    REJECTED_TOO_OLD = "rejected_too_old"
    SKIPPED_NONFINITE = "skipped_nonfinite"


@dataclass(frozen=True)
class FusionSettings:
    """The filter's noises, priors and time limits (module docstrings)."""

    snap_psd_m2_s7: float = 1000.0
    joints_noise_m: float = 5e-4
    command_noise_m_s: float = 0.05
    """The commanded velocity's spread about the arm's actual one: tuned in the simulator's
    closed loop (``--target fused``, tracking, seeds 0 and 1): max / RMS error 0.075 / 0.034
    deg against 0.089 / 0.041 with 0.02 and 0.10 / 0.040 with 0.1."""
    base_prior_m: float = 0.05
    """Prior standard deviation of each component of dt."""
    base_prior_deg: float = 3.0
    """Prior standard deviation of each component of dth."""
    base_drift_m2_s: float = 1e-9
    base_drift_rad2_s: float = 1e-9
    initial_velocity_std_m_s: float = 1.0
    initial_accel_std_m_s2: float = 10.0
    initial_jerk_std_m_s3: float = 100.0
    window_s: float = 0.5
    gate_nis: float = 16.27
    stale_s: float = 0.1
    coast_s: float = 0.5
    model_horizon_s: float = 0.1
    pivot_world_m: tuple[float, float, float] = (0.0, 0.0, 0.0)
    """The believed leader base's origin (c of fusion_model's eq 1)."""

    def __post_init__(self) -> None:
        for name in ("snap_psd_m2_s7", "joints_noise_m", "command_noise_m_s", "base_prior_m",
                     "base_prior_deg", "initial_velocity_std_m_s", "initial_accel_std_m_s2",
                     "initial_jerk_std_m_s3", "window_s", "gate_nis", "stale_s", "coast_s",
                     "model_horizon_s"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0.0):
                raise InvalidInputError(name, "a finite value > 0", f"{v}")
        for name in ("base_drift_m2_s", "base_drift_rad2_s"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v >= 0.0):
                raise InvalidInputError(name, "a finite value >= 0", f"{v}")
        c = np.asarray(self.pivot_world_m, dtype=float)
        if c.shape != (3,) or not np.all(np.isfinite(c)):
            raise InvalidInputError("pivot_world_m", "3 finite coordinates", f"{c}")
        if self.stale_s > self.coast_s:
            raise InvalidInputError("stale_s", f"at most coast_s ({self.coast_s} s)",
                                    f"{self.stale_s}")


class FusedEstimate(NamedTuple):
    """The target predicted to one time (world coordinates)."""

    t_s: float
    p_world_m: np.ndarray
    v_world_m_s: np.ndarray
    position_cov_m2: np.ndarray
    """(3, 3), propagated by the motion model up to ``model_horizon_s`` past the newest
    measurement (not further: past it the estimate is an extrapolation the status flags)."""
    status: FusedStatus
    position_age_s: float
    """t_s minus the last accepted position measurement's time."""
    vision_age_s: float
    """t_s minus the last accepted image's capture (inf: none yet)."""
    base_error_m: np.ndarray
    """dt, the believed base's translation error as estimated."""
    base_error_rad: np.ndarray
    """dth, its rotation error (about the pivot)."""


@dataclass
class _Post:
    """The filter after one measurement: its state at t_state and what it has seen."""

    t_state: float
    x: np.ndarray | None
    P: np.ndarray | None
    last_position_s: float = -math.inf
    last_vision_s: float = -math.inf
    result: UpdateResult = UpdateResult.ACCEPTED


@dataclass(order=True)
class _Entry:
    t_s: float
    seq: int
    source: Source = field(compare=False)
    z: np.ndarray = field(compare=False)
    R: np.ndarray = field(compare=False)


class FusedTargetEstimator:
    """The fused filter (module docstring); ``settings`` None: the defaults."""

    def __init__(self, settings: FusionSettings | None = None) -> None:
        self.settings = s = settings or FusionSettings()
        self._pivot = np.asarray(s.pivot_world_m, dtype=float)
        prior = np.concatenate([np.full(3, _POSITION_PRIOR_M ** 2),
                                np.full(3, s.initial_velocity_std_m_s ** 2),
                                np.full(3, s.initial_accel_std_m_s2 ** 2),
                                np.full(3, s.initial_jerk_std_m_s3 ** 2),
                                np.full(3, s.base_prior_m ** 2),
                                np.full(3, math.radians(s.base_prior_deg) ** 2)])
        self._prior = np.diag(prior)
        self._H_position = position_rows()
        self._H_velocity = velocity_rows()
        self._R_joints = s.joints_noise_m ** 2 * np.eye(3)
        self._R_command = s.command_noise_m_s ** 2 * np.eye(3)
        self._entries: list[_Entry] = []
        self._posts: list[_Post] = []
        self._base = _Post(-math.inf, None, None)
        self._seq = 0
        self.n_skipped_nonfinite = 0
        self.n_rejected_gate = 0
        self.n_rejected_too_old = 0
        self.n_refiltered = 0
        """Measurements re-run because one older arrived later."""

    # -- measurements ------------------------------------------------------------------------
    def update_joints(self, t_s: float, p_believed_world_m: np.ndarray) -> UpdateResult:
        """The point from the leader's joints on the believed base, at t_s."""
        return self._add(Source.JOINTS, t_s, _vector(p_believed_world_m, "p_believed_world_m"),
                         self._R_joints)

    def update_vision(self, t_capture_s: float, p_world_m: np.ndarray,
                      cov_world_m2: np.ndarray) -> UpdateResult:
        """The point measured in an image captured at t_capture_s, with its covariance."""
        C = np.asarray(cov_world_m2, dtype=float)
        if C.shape != (3, 3):
            raise InvalidInputError("cov_world_m2", "a (3, 3) covariance", f"shape {C.shape}")
        return self._add(Source.VISION, t_capture_s, _vector(p_world_m, "p_world_m"),
                         0.5 * (C + C.T))

    def update_command(self, t_s: float, v_world_m_s: np.ndarray) -> UpdateResult:
        """The leader's commanded end-effector velocity at t_s."""
        return self._add(Source.COMMAND, t_s, _vector(v_world_m_s, "v_world_m_s"),
                         self._R_command)

    def _add(self, source: Source, t_s: float, z: np.ndarray, R: np.ndarray) -> UpdateResult:
        t = float(t_s)
        if not (math.isfinite(t) and np.all(np.isfinite(z)) and np.all(np.isfinite(R))):
            self.n_skipped_nonfinite += 1
            return UpdateResult.SKIPPED_NONFINITE
        newest = self._entries[-1].t_s if self._entries else -math.inf
        if t < newest - self.settings.window_s or t < self._base.t_state:
            self.n_rejected_too_old += 1
            return UpdateResult.REJECTED_TOO_OLD
        self._seq += 1
        entry = _Entry(t, self._seq, source, z, R)
        i = bisect.bisect_right(self._entries, entry)
        self._entries.insert(i, entry)
        del self._posts[i:]
        self.n_refiltered += len(self._entries) - 1 - i
        for k in range(i, len(self._entries)):
            prev = self._posts[k - 1] if k > 0 else self._base
            self._posts.append(self._process(prev, self._entries[k]))
        result = self._posts[i].result
        if result is UpdateResult.REJECTED_GATE:
            self.n_rejected_gate += 1
        self._prune()
        return result

    def _prune(self) -> None:
        newest = self._entries[-1].t_s
        n = bisect.bisect_left([e.t_s for e in self._entries], newest - self.settings.window_s)
        if n > 0:
            self._base = self._posts[n - 1]
            del self._entries[:n]
            del self._posts[:n]

    # -- one step of the filter --------------------------------------------------------------
    def _process(self, prev: _Post, e: _Entry) -> _Post:
        s = self.settings
        post = _Post(prev.t_state, prev.x, prev.P, prev.last_position_s, prev.last_vision_s)
        is_position = e.source is not Source.COMMAND
        if prev.x is None or prev.P is None:
            if not is_position:
                post.result = UpdateResult.WAITING
                return post
            x = np.zeros(N_STATES)
            x[0:3] = e.z
            out = self._update(e, x, self._prior.copy(), prev, gate=False)
            return self._seen(out, e, UpdateResult.ACCEPTED)
        h = max(e.t_s - prev.t_state, 0.0)
        if h == 0.0:  # F = I, Q = 0 (a command at its joints sample's time): the same x, P
            x, P = prev.x.copy(), prev.P.copy()
        else:
            F, Q = motion_matrices(h, s.snap_psd_m2_s7, s.base_drift_m2_s, s.base_drift_rad2_s)
            x = F @ prev.x
            P = F @ prev.P @ F.T + Q
        if is_position and e.t_s - prev.last_position_s > s.coast_s:
            # re-acquire: the kinematic states restart about the measurement, the base error
            # estimate (and its covariance) kept
            x[0:3], x[3:12] = e.z, 0.0
            P[:12, :] = 0.0
            P[:, :12] = 0.0
            P[:12, :12] = self._prior[:12, :12]
            out = self._update(e, x, P, prev, gate=False)
            return self._seen(out, e, UpdateResult.REACQUIRED)
        out = self._update(e, x, P, prev, gate=is_position)
        if out is None:
            post.result = UpdateResult.REJECTED_GATE
            return post
        return self._seen(out, e, UpdateResult.ACCEPTED) if is_position else out

    def _update(self, e: _Entry, x: np.ndarray, P: np.ndarray, prev: _Post,
                gate: bool) -> _Post | None:
        """The Kalman update of (x, P) at e.t_s by e; None if the gate refuses it."""
        if e.source is Source.JOINTS:
            H = joints_rows(e.z, self._pivot)
            r = e.z - (x[0:3] - x[12:15] + H[:, 15:18] @ x[15:18])
        elif e.source is Source.VISION:
            H = self._H_position
            r = e.z - x[0:3]
        else:
            H = self._H_velocity
            r = e.z - x[3:6]
        S = H @ P @ H.T + e.R
        if gate and float(r @ np.linalg.solve(S, r)) > self.settings.gate_nis:
            return None
        K = np.linalg.solve(S, H @ P).T
        x = x + K @ r
        IKH = np.eye(N_STATES) - K @ H
        P = IKH @ P @ IKH.T + K @ e.R @ K.T  # Joseph form
        return _Post(e.t_s, x, 0.5 * (P + P.T), prev.last_position_s, prev.last_vision_s)

    @staticmethod
    def _seen(post: _Post, e: _Entry, result: UpdateResult) -> _Post:
        post.last_position_s = max(post.last_position_s, e.t_s)
        if e.source is Source.VISION:
            post.last_vision_s = max(post.last_vision_s, e.t_s)
        post.result = result
        return post

    # -- prediction --------------------------------------------------------------------------
    def _latest(self) -> _Post:
        return self._posts[-1] if self._posts else self._base

    def predict(self, t_s: float) -> FusedEstimate | None:
        """The target at t_s (module docstring); None before any position measurement.
        A t_s before the newest measurement predicts from it (h = 0)."""
        post = self._latest()
        if post.x is None or post.P is None:
            return None
        t = float(t_s)
        if not math.isfinite(t):
            raise InvalidInputError("t_s", "a finite time", f"{t_s}")
        s = self.settings
        age = t - post.last_position_s
        h = max(t - post.t_state, 0.0)
        h_model = min(h, s.model_horizon_s)
        F, Q = motion_matrices(h_model, s.snap_psd_m2_s7, s.base_drift_m2_s,
                               s.base_drift_rad2_s)
        x = F @ post.x
        P = F @ post.P @ F.T + Q
        p, v = x[0:3].copy(), x[3:6].copy()
        if age > s.coast_s:
            status = FusedStatus.HOLDING
            p = p + v * max(s.coast_s - (post.t_state - post.last_position_s) - h_model, 0.0)
            v = np.zeros(3)
        else:
            p = p + v * (h - h_model)
            status = FusedStatus.TRACKING if age <= s.stale_s else FusedStatus.COASTING
        return FusedEstimate(t, p, v, P[0:3, 0:3].copy(), status, age,
                             t - post.last_vision_s, x[12:15].copy(), x[15:18].copy())


def _vector(value: np.ndarray, name: str) -> np.ndarray:
    z = np.asarray(value, dtype=float)
    if z.shape != (3,):
        raise InvalidInputError(name, "shape (3,)", f"shape {z.shape}")
    return z.copy()
