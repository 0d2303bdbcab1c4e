"""The operator-like leader motion's filter loop (:class:`stereotrack.sim.OperatorMotion`),
compiled. The random set-points are drawn beforehand; ``operator_kernel.py_func`` is the same
loop in Python (the tests compare the two).
"""

from __future__ import annotations

import numpy as np

from stereotrack.fast.jit import kernel

__all__ = ["operator_kernel"]


@kernel
def operator_kernel(t_s, r0, box, setpoints, holds, wn, max_speed, r, v):
    """Fill r, v (K, 3): set-point i (a velocity, (M, 3)) is held for holds[i] seconds.

    Each step: reverse the set-point's components that point out of the box (looking ahead by
    3 / wn), then integrate v''' = wn^3 (s - v) - 3 wn^2 v' - 3 wn v'' (explicit Euler), cap
    the speed, integrate the position.
    """
    K = t_s.shape[0]
    pos = r0.copy()
    vel = np.zeros(3)
    acc = np.zeros(3)
    jerk = np.zeros(3)
    s = np.zeros(3)
    nxt = 0.0
    i = 0
    lookahead = 3.0 / wn
    for k in range(K):
        t = t_s[k]
        dt = t_s[k] - t_s[k - 1] if k > 0 else 0.0
        if t >= nxt and i < setpoints.shape[0]:
            for a in range(3):
                s[a] = setpoints[i, a]
            nxt = t + holds[i]
            i += 1
        for a in range(3):
            off = pos[a] + lookahead * vel[a] - r0[a]
            if abs(off) > 0.8 * box[a] and s[a] * off > 0.0:
                s[a] = -s[a]
        if dt > 0.0:
            for a in range(3):
                snap = wn * wn * wn * (s[a] - vel[a]) - 3.0 * wn * wn * acc[a] - 3.0 * wn * jerk[a]
                jerk[a] += dt * snap
                acc[a] += dt * jerk[a]
                vel[a] += dt * acc[a]
            speed = np.sqrt(vel[0] ** 2 + vel[1] ** 2 + vel[2] ** 2)
            if speed > max_speed:
                for a in range(3):
                    vel[a] *= max_speed / speed
            for a in range(3):
                pos[a] += dt * vel[a]
        for a in range(3):
            r[k, a] = pos[a]
            v[k, a] = vel[a]
