"""A Kalman filter on the leader's position, predicting across a known measurement delay.

The follower sees the leader's end effector only as delayed, noisy positions: a measurement
taken at t_k (time stamp known) arrives at t_k + delay. The filter runs on the measurement
time stamps and extrapolates to the control time with the motion model:

    x_k = F(t_k - t_{k-1}) x_{k-1} + w,   w ~ N(0, Q(t_k - t_{k-1}))      (motion model, per axis)
    z_k = H x_k + r,                       r ~ N(0, sigma_m^2),  H = [1, 0(, 0)]

    predict(t): x(t) = F(t - t_k) x_k,     P(t) = F P_k F^T + Q(t - t_k)

with the model of :mod:`stereotrack.estimation.models` ("ca": white jerk, state [p, v, a];
"cv": white acceleration, state [p, v]; "cj": white snap, state [p, v, a, j]). The three world
axes share one covariance (isotropic noise), so each step is a handful of small products. The
estimated velocity is what the controller's feedforward P (eq 19) needs: P = (dPsi/dp) v.

Initialization: the first accepted measurement sets p, with v = 0 (and a = 0) and prior standard
deviations ``initial_velocity_std_m_s`` and ``initial_accel_std_m_s2``.

Bad input, without disturbing the state (a control loop should not have to catch anything):

* a non-finite measurement or time stamp is skipped and counted (``n_skipped_nonfinite``);
* a time stamp not later than the last accepted one (out of order, or a duplicate) is rejected
  and counted (``n_rejected_out_of_order``);
* before any measurement, :meth:`LeaderEstimator.predict` returns None and ``status`` is
  NO_DATA; until there are as many measurements as states it is INITIALIZING (velocity and
  acceleration not yet observed); a prediction more than ``max_horizon_s`` past the last
  measurement is flagged STALE.

Wrong shapes and predicting into the past (t before the last measurement) are programming
errors and raise InvalidInputError.
"""

from __future__ import annotations

import math
from enum import StrEnum
from typing import NamedTuple

import numpy as np

from stereotrack.errors import InvalidInputError
from stereotrack.estimation.models import motion_model, process_noise, transition

__all__ = ["EstimatorStatus", "LeaderEstimator", "TargetEstimate", "UpdateStatus"]

DEFAULT_JERK_PSD_M2_S5 = 1.0
"""White-jerk PSD default (model "ca"): with 0.5 mm noise at 12 ms a bandwidth of about 26 rad/s
(:func:`~stereotrack.estimation.models.filter_bandwidth_rad_s`); tuned on smooth and on
gamepad-like synthetic leader motion at up to 0.5 m/s (tests/test_estimation.py)."""
DEFAULT_ACCEL_PSD_M2_S3 = 0.03
"""White-acceleration PSD default (model "cv")."""
DEFAULT_SNAP_PSD_M2_S7 = 1000.0
"""White-snap PSD default (model "cj"): tuned in the closed loop on the simulator's jerk-limited
operator motion (0.5 m/s, 36 ms delay, 0.5 mm noise, 12 ms; ``benchmarks/leader_estimate.py``).
Against the former 3000 it lowers the tracking scenario's maximum and RMS error by 7 % (mean
of seeds 0-7), the static target's pointing jitter by 14 % and the errors at 2 mm noise by
5-7 % (mean of seeds 0-3); 300 and 10000 are worse on tracking. No position-only filter tried
did much better: an IMM of a quiet and a manoeuvring constant-jerk model, noise adapted to the
innovations, a constant-acceleration model or the operator motion's own third-order model
(all within 5 % of this or worse), and the best linear predictor fitted to the motion
(least squares over the last 40 measurements; 80 do no better) is only 12 % below it in
RMS: with 0.5 mm noise and 48 ms from the last measurement to the end of
the control step, the error is mostly the noise of the extrapolated velocity."""
DEFAULT_PSD = {"cv": DEFAULT_ACCEL_PSD_M2_S3, "ca": DEFAULT_JERK_PSD_M2_S5,
               "cj": DEFAULT_SNAP_PSD_M2_S7}


class EstimatorStatus(StrEnum):
    NO_DATA = "no_data"
    """No measurement accepted yet: predict() returns None."""
    INITIALIZING = "initializing"
    """Fewer measurements than states: velocity (acceleration) not yet observed."""
    TRACKING = "tracking"
    STALE = "stale"
    """The prediction reaches further than max_horizon_s past the last measurement."""


class UpdateStatus(StrEnum):
    ACCEPTED = "accepted"
    SKIPPED_NONFINITE = "skipped_nonfinite"
    REJECTED_OUT_OF_ORDER = "rejected_out_of_order"


class TargetEstimate(NamedTuple):
    """The leader's state predicted to one time (world coordinates)."""

    t_s: float
    p_world_m: np.ndarray
    """(3,)."""
    v_world_m_s: np.ndarray
    """(3,)."""
    a_world_m_s2: np.ndarray
    """(3,); zeros for the constant-velocity model."""
    horizon_s: float
    """t_s minus the time stamp of the last measurement used."""
    position_std_m: float
    """Per-axis standard deviation of p."""
    velocity_std_m_s: float
    axis_covariance: np.ndarray
    """(n, n) covariance of [p, v(, a)] along each axis (the same for all three)."""
    status: EstimatorStatus


def _positive(name: str, value: float, allow_zero: bool = False) -> float:
    v = float(value)
    if not (math.isfinite(v) and (v >= 0.0 if allow_zero else v > 0.0)):
        expected = "a finite value " + (">= 0" if allow_zero else "> 0")
        raise InvalidInputError(name, expected, f"{value}")
    return v


class LeaderEstimator:
    """Kalman filter on the leader's position (see the module docstring).

    Args:
        model: "ca" (constant acceleration, white jerk), "cv" (constant velocity) or "cj"
            (constant jerk, white snap).
        measurement_noise_m: standard deviation of each measured coordinate.
        jerk_psd_m2_s5: process noise of "ca" (default DEFAULT_JERK_PSD_M2_S5).
        accel_psd_m2_s3: process noise of "cv" (default DEFAULT_ACCEL_PSD_M2_S3).
        snap_psd_m2_s7: process noise of "cj" (default DEFAULT_SNAP_PSD_M2_S7).
        delay_s: the known measurement delay (used by :meth:`update_received`).
        initial_velocity_std_m_s, initial_accel_std_m_s2, initial_jerk_std_m_s3: prior spread
            at the first measurement.
        max_horizon_s: predictions further out than this are flagged STALE.
    """

    def __init__(
        self,
        model: str = "ca",
        *,
        measurement_noise_m: float = 5e-4,
        jerk_psd_m2_s5: float | None = None,
        accel_psd_m2_s3: float | None = None,
        snap_psd_m2_s7: float | None = None,
        delay_s: float = 0.0,
        initial_velocity_std_m_s: float = 1.0,
        initial_accel_std_m_s2: float = 10.0,
        initial_jerk_std_m_s3: float = 100.0,
        max_horizon_s: float = 0.5,
    ) -> None:
        self.model = motion_model(model)
        given = {"cv": accel_psd_m2_s3, "ca": jerk_psd_m2_s5, "cj": snap_psd_m2_s7}
        names = {"cv": "accel_psd_m2_s3", "ca": "jerk_psd_m2_s5", "cj": "snap_psd_m2_s7"}
        for other, value in given.items():
            if other != model and value is not None:
                raise InvalidInputError(names[other], f"{names[model]} for model {model!r}",
                                        names[other])
        psd = given[model] if given[model] is not None else DEFAULT_PSD[model]
        self.process_psd = _positive(names[model], psd)
        self.measurement_noise_m = _positive("measurement_noise_m", measurement_noise_m)
        self.delay_s = _positive("delay_s", delay_s, allow_zero=True)
        self.max_horizon_s = _positive("max_horizon_s", max_horizon_s)
        n = self.model.n_states
        prior = [self.measurement_noise_m**2,
                 _positive("initial_velocity_std_m_s", initial_velocity_std_m_s) ** 2,
                 _positive("initial_accel_std_m_s2", initial_accel_std_m_s2) ** 2,
                 _positive("initial_jerk_std_m_s3", initial_jerk_std_m_s3) ** 2]
        self._prior_diag = np.array(prior[:n])
        self._n = n
        self._X = np.zeros((n, 3))  # rows: p, v(, a); columns: world x, y, z
        self._P = np.zeros((n, n))
        self._F = np.zeros((n, n))
        self._Q = np.zeros((n, n))
        self._tmp = np.zeros((n, n))
        self._tmp_X = np.zeros((n, 3))
        self._IKH = np.zeros((n, n))
        self._eye = np.eye(n)
        self._innovation = np.zeros(3)
        self.reset()

    # -- state ---------------------------------------------------------------------------------
    def reset(self) -> None:
        """Forget everything (status NO_DATA); the counters restart too."""
        self._X[...] = 0.0
        self._P[...] = 0.0
        self._t_last = -math.inf
        self.n_accepted = 0
        self.n_skipped_nonfinite = 0
        self.n_rejected_out_of_order = 0
        self.last_nis = float("nan")
        """Normalized innovation squared |z - p|^2 / S of the last update (chi^2, 3 dof)."""

    @property
    def status(self) -> EstimatorStatus:
        if self.n_accepted == 0:
            return EstimatorStatus.NO_DATA
        if self.n_accepted < self._n:
            return EstimatorStatus.INITIALIZING
        return EstimatorStatus.TRACKING

    @property
    def last_measurement_time_s(self) -> float:
        """Time stamp of the last accepted measurement (-inf before any)."""
        return self._t_last

    # -- measurements --------------------------------------------------------------------------
    def update_received(self, t_received_s: float, p_world_m: np.ndarray) -> UpdateStatus:
        """A measurement that arrived at t_received_s, taken delay_s earlier."""
        return self.update(t_received_s - self.delay_s, p_world_m)

    def update(self, t_measured_s: float, p_world_m: np.ndarray) -> UpdateStatus:
        """Fuse a position measured at t_measured_s (see the module docstring for bad input)."""
        z = np.asarray(p_world_m, dtype=float)
        if z.shape != (3,):
            raise InvalidInputError("p_world_m", "shape (3,)", f"shape {z.shape}")
        t = float(t_measured_s)
        if not (math.isfinite(t) and math.isfinite(z[0]) and math.isfinite(z[1])
                and math.isfinite(z[2])):
            self.n_skipped_nonfinite += 1
            return UpdateStatus.SKIPPED_NONFINITE
        if self.n_accepted == 0:
            self._X[...] = 0.0
            self._X[0] = z
            self._P[...] = 0.0
            self._P[np.diag_indices(self._n)] = self._prior_diag
            self._t_last = t
            self.n_accepted = 1
            return UpdateStatus.ACCEPTED
        if not t > self._t_last:
            self.n_rejected_out_of_order += 1
            return UpdateStatus.REJECTED_OUT_OF_ORDER
        X, P, F, tmp = self._X, self._P, self._F, self._tmp
        h = t - self._t_last
        transition(self._n, h, F)
        np.matmul(F, X, out=self._tmp_X)
        X[...] = self._tmp_X
        np.matmul(F, P, out=tmp)
        np.matmul(tmp, F.T, out=P)
        P += process_noise(self._n, self.process_psd, h, self._Q)
        # scalar measurement of the first state, the same for each axis
        R = self.measurement_noise_m * self.measurement_noise_m
        S = P[0, 0] + R
        K = P[:, 0] / S
        innov = self._innovation
        np.subtract(z, X[0], out=innov)
        X += np.multiply.outer(K, innov)
        # Joseph form: P = (I - K H) P (I - K H)^T + K R K^T
        IKH = self._IKH
        IKH[...] = self._eye
        IKH[:, 0] -= K
        np.matmul(IKH, P, out=tmp)
        np.matmul(tmp, IKH.T, out=P)
        P += R * np.multiply.outer(K, K)
        self._t_last = t
        self.n_accepted += 1
        self.last_nis = float(innov @ innov) / S
        return UpdateStatus.ACCEPTED

    # -- prediction ----------------------------------------------------------------------------
    def predict(self, t_s: float) -> TargetEstimate | None:
        """The state extrapolated to t_s (>= the last measurement time); None without data."""
        if self.n_accepted == 0:
            return None
        t = float(t_s)
        h = t - self._t_last
        if not (math.isfinite(t) and h >= -1e-12):
            raise InvalidInputError(
                "t_s", f"a time at or after the last measurement ({self._t_last:.6f} s)", f"{t_s}")
        h = max(h, 0.0)
        F = transition(self._n, h, self._F)
        X = F @ self._X
        Pp = F @ self._P @ F.T + process_noise(self._n, self.process_psd, h, self._Q)
        status = self.status
        if h > self.max_horizon_s:
            status = EstimatorStatus.STALE
        a = X[2].copy() if self._n >= 3 else np.zeros(3)
        return TargetEstimate(t, X[0].copy(), X[1].copy(), a, h, math.sqrt(Pp[0, 0]),
                              math.sqrt(Pp[1, 1]), Pp, status)

    def __repr__(self) -> str:
        return (f"LeaderEstimator(model={self.model.name!r}, "
                f"measurement_noise_m={self.measurement_noise_m}, "
                f"process_psd={self.process_psd} {self.model.psd_unit}, delay_s={self.delay_s})")
