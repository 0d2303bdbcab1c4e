"""The fused target estimator's state, motion model and measurement models.

State (18,), world coordinates (the follower's base frame), metres, seconds, radians:

    x = [p, v, a, j, dt, dth]

p, v, a, j the target point's position and its first three derivatives (three components
each); dt and dth the error of the leader's base pose as the cell file believes it: the true
point is the believed one moved by the small transform

    p = p_b + dt + dth x (p_b - c),                                           (1)

p_b the point the leader's joints give through its kinematics on the believed base, c the
believed base's origin (the pivot: dth turns about it, so dt and dth stay apart).

Motion: each component of [p, v, a, j] is a constant-jerk model (white snap of PSD q, the
"cj" model of :mod:`stereotrack.estimation.models`); the base error is a random walk of PSDs
q_dt [m^2/s] and q_dth [rad^2/s] (nearly constant: a base does not move, but a slow drift is
allowed so old evidence fades):

    F(h) = blkdiag(F_cj(h) (x) I3, I6),   Q(h) = blkdiag(Q_cj(h) (x) I3, h q_dt I3, h q_dth I3).

Measurements, z = H x + r:

* the leader's joints, through its kinematics on the believed base: z = p_b. From (1),
  linearized about the measurement (r_b = z - c): z = p - dt + [r_b]_x dth, so

      H_joints = [I3, 0, 0, 0, -I3, [r_b]_x],    R = sigma_joints^2 I3;

* the image: the tracked point measured from the marker (:mod:`stereotrack.vision`), turned
  into the world with the follower's camera pose at the capture: z = p,
  H_vision = [I3, 0, ...], R the measurement's covariance turned likewise;
* the commanded motion (the leader's end-effector velocity set-point): z = v,
  H_command = [0, I3, 0, ...], R = sigma_command^2 I3 (the arm's tracking of its command).

dt and dth are observable only from the joints and the image together: with the joints alone
they keep their prior (and the estimate carries the base's error, as the kinematics do); with
the image alone they are never needed.
"""

from __future__ import annotations

import numpy as np

from stereotrack.estimation.models import process_noise, transition

__all__ = ["N_STATES", "SLICES", "joints_rows", "motion_matrices", "position_rows", "skew",
           "velocity_rows"]

N_STATES = 18
SLICES = {"p": slice(0, 3), "v": slice(3, 6), "a": slice(6, 9), "j": slice(9, 12),
          "dt": slice(12, 15), "dth": slice(15, 18)}
"""Where each part of x lies."""

_I3 = np.eye(3)


def skew(r: np.ndarray) -> np.ndarray:
    """[r]_x, the matrix of r x (.)."""
    return np.array([[0.0, -r[2], r[1]], [r[2], 0.0, -r[0]], [-r[1], r[0], 0.0]])


def _kron_i3_index() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Where (F4 (x) I3)'s entries go: row 3a + k, column 3b + k takes F4[a, b] (k = 0, 1, 2),
    and each entry's index a * 4 + b in F4.ravel()."""
    a, b, k = np.meshgrid(np.arange(4), np.arange(4), np.arange(3), indexing="ij")
    return (3 * a + k).ravel(), (3 * b + k).ravel(), (4 * a + b).ravel()


_ROWS, _COLS, _FROM = _kron_i3_index()
_DIAG_DT = np.arange(12, 15)
_DIAG_DTH = np.arange(15, 18)


def motion_matrices(h_s: float, snap_psd_m2_s7: float, dt_psd_m2_s: float,
                    dth_psd_rad2_s: float) -> tuple[np.ndarray, np.ndarray]:
    """F(h), Q(h) (18 x 18) of the module docstring; h >= 0. (F_cj (x) I3 is written entry by
    entry through index arrays: ~8x faster than ``np.kron``, the same values.)"""
    F4 = transition(4, h_s, np.empty((4, 4))).ravel()
    Q4 = process_noise(4, snap_psd_m2_s7, h_s, np.empty((4, 4))).ravel()
    F = np.eye(N_STATES)
    Q = np.zeros((N_STATES, N_STATES))
    F[_ROWS, _COLS] = F4[_FROM]
    Q[_ROWS, _COLS] = Q4[_FROM]
    Q[_DIAG_DT, _DIAG_DT] = h_s * dt_psd_m2_s
    Q[_DIAG_DTH, _DIAG_DTH] = h_s * dth_psd_rad2_s
    return F, Q


def joints_rows(z_world_m: np.ndarray, pivot_world_m: np.ndarray) -> np.ndarray:
    """H_joints (3 x 18) linearized at the measurement z (module docstring)."""
    H = np.zeros((3, N_STATES))
    H[:, 0:3] = _I3
    H[:, 12:15] = -_I3
    H[:, 15:18] = skew(z_world_m - pivot_world_m)
    return H


def position_rows() -> np.ndarray:
    """H_vision (3 x 18)."""
    H = np.zeros((3, N_STATES))
    H[:, 0:3] = _I3
    return H


def velocity_rows() -> np.ndarray:
    """H_command (3 x 18)."""
    H = np.zeros((3, N_STATES))
    H[:, 3:6] = _I3
    return H
