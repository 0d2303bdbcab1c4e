"""Kinematic motion models of the leader's end effector, per Cartesian axis.

Each axis of the target position p (world, metres) is an independent copy of one model, with
the same parameters (isotropic motion and measurement noise), so one n x n covariance serves
all three axes.

``"cv"``, constant velocity (white-acceleration, state [p, v], n = 2): the acceleration is
white noise of power spectral density q [m^2/s^3]. Over a step h (Bar-Shalom, Li and
Kirubarajan, *Estimation with Applications to Tracking and Navigation*, 6.2.2):

    F(h) = [[1, h], [0, 1]],       Q(h) = q [[h^3/3, h^2/2], [h^2/2, h]]

``"ca"``, constant acceleration (white-jerk, "Wiener-process acceleration", state [p, v, a],
n = 3): the jerk is white noise of PSD q [m^2/s^5] (ibid., 6.2.3):

    F(h) = [[1, h, h^2/2], [0, 1, h], [0, 0, 1]]

    Q(h) = q [[h^5/20, h^4/8, h^3/6],
              [h^4/8,  h^3/3, h^2/2],
              [h^3/6,  h^2/2, h    ]]

``"cj"``, constant jerk (white-snap, state [p, v, a, j], n = 4): the snap (the jerk's rate) is
white noise of PSD q [m^2/s^7]. It suits a leader whose motion planner limits jerk (a robot
jogged from a gamepad: the operator's steps in the commanded velocity reach the end effector
with continuous acceleration and jerk).

In general, for the n-fold integrator driven by white noise of PSD q on its n-th derivative,

    F(h)_ij = h^(j-i) / (j-i)!   (j >= i),
    Q(h)_ij = q h^(a+b+1) / (a! b! (a+b+1)),   a = n-1-i, b = n-1-j,

which gives the two matrices above for n = 2 and n = 3.

All are exact discretizations for any h >= 0 (irregular sampling is fine); F(0) = I, Q(0) = 0.
The functions write into preallocated arrays (the estimator calls them every cycle).

Tuning: sampled every T with measurement noise sigma, the steady-state filter behaves like a
low-pass of bandwidth w0 = (q / (sigma^2 T))^(1/(2n)) (n = 2 or 3 states; the continuous-time
Kalman-Bucy filter of the n-fold integrator). A larger q follows manoeuvres faster (lag bias of
order jerk / w0^2 in velocity for "ca") at the price of more noise (of order sigma sqrt(T w0^3)
in velocity). :func:`filter_bandwidth_rad_s` and :func:`process_psd_for_bandwidth` convert.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from stereotrack.errors import UnknownNameError

__all__ = [
    "MODELS",
    "MotionModel",
    "filter_bandwidth_rad_s",
    "motion_model",
    "process_noise",
    "process_psd_for_bandwidth",
    "transition",
]


class MotionModel(NamedTuple):
    name: str
    """"cv", "ca" or "cj"."""
    n_states: int
    """Per axis: 2 ([p, v]), 3 ([p, v, a]) or 4 ([p, v, a, j])."""
    psd_unit: str
    """Unit of the process-noise PSD q: "m^2/s^3" (white acceleration) or "m^2/s^5" (jerk)."""


MODELS: dict[str, MotionModel] = {
    "cv": MotionModel("cv", 2, "m^2/s^3"),
    "ca": MotionModel("ca", 3, "m^2/s^5"),
    "cj": MotionModel("cj", 4, "m^2/s^7"),
}


def motion_model(name: str) -> MotionModel:
    """The model by name; raises UnknownNameError."""
    try:
        return MODELS[name]
    except KeyError:
        raise UnknownNameError("motion model", name, list(MODELS)) from None


def transition(n_states: int, h: float, out: np.ndarray) -> np.ndarray:
    """F(h) into out (n x n): F_ij = h^(j-i)/(j-i)! for j >= i."""
    out[...] = 0.0
    for i in range(n_states):
        term = 1.0
        for j in range(i, n_states):
            out[i, j] = term
            term *= h / (j - i + 1)
    return out


def process_noise(n_states: int, psd: float, h: float, out: np.ndarray) -> np.ndarray:
    """Q(h) into out (n x n): Q_ij = q h^(a+b+1)/(a! b! (a+b+1)), a = n-1-i, b = n-1-j."""
    for i in range(n_states):
        a = n_states - 1 - i
        for j in range(n_states):
            b = n_states - 1 - j
            out[i, j] = psd * h ** (a + b + 1) / (_FACTORIAL[a] * _FACTORIAL[b] * (a + b + 1))
    return out


_FACTORIAL = (1.0, 1.0, 2.0, 6.0, 24.0)


def filter_bandwidth_rad_s(n_states: int, psd: float, measurement_noise_m: float,
                           period_s: float) -> float:
    """w0 = (q / (sigma^2 T))^(1/(2n)), the steady-state bandwidth (see the module docstring)."""
    return float((psd / (measurement_noise_m**2 * period_s)) ** (1.0 / (2 * n_states)))


def process_psd_for_bandwidth(n_states: int, bandwidth_rad_s: float, measurement_noise_m: float,
                              period_s: float) -> float:
    """The PSD q that gives the bandwidth w0: q = w0^(2n) sigma^2 T."""
    return float(bandwidth_rad_s ** (2 * n_states) * measurement_noise_m**2 * period_s)
