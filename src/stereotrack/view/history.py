"""The recent past of a run, for the live figures: a sliding window of samples.

Samples are kept at most every ``min_interval_s`` (of run time) and for the last ``window_s``;
the figures show angle error (deg), each joint's speed as a percentage of its limit, and the
leader's speed (m/s) against time.
"""

from __future__ import annotations

import math
from collections import deque
from typing import NamedTuple

import numpy as np

from stereotrack.view.frame import ViewFrame

__all__ = ["HistoryArrays", "RunHistory"]


class HistoryArrays(NamedTuple):
    t_s: np.ndarray
    angle_error_deg: np.ndarray
    joint_speed_pct: np.ndarray
    """(n, K) one row per joint."""
    leader_speed_m_s: np.ndarray


class RunHistory:
    def __init__(self, n_joints: int, window_s: float = 10.0, min_interval_s: float = 0.04
                 ) -> None:
        self.n_joints = n_joints
        self.window_s = window_s
        self.min_interval_s = min_interval_s
        self.clear()

    def clear(self) -> None:
        self._rows: deque[np.ndarray] = deque()
        self._last_t = -math.inf

    def __len__(self) -> int:
        return len(self._rows)

    def append(self, frame: ViewFrame) -> bool:
        """Keep the frame if due; True if kept. A time going backwards starts a new window."""
        t = frame.t_s
        if t < self._last_t:
            self.clear()
        if t - self._last_t < self.min_interval_s:
            return False
        self._last_t = t
        row = np.empty(3 + self.n_joints)
        row[0] = t
        row[1] = math.degrees(frame.angle_error_rad)
        row[2] = frame.leader_speed_m_s
        row[3:] = 100.0 * frame.joint_speed_ratio
        self._rows.append(row)
        while self._rows and self._rows[0][0] < t - self.window_s:
            self._rows.popleft()
        return True

    def arrays(self) -> HistoryArrays:
        if not self._rows:
            empty = np.empty(0)
            return HistoryArrays(empty, empty, np.empty((self.n_joints, 0)), empty)
        a = np.array(self._rows)
        return HistoryArrays(a[:, 0], a[:, 1], a[:, 3:].T.copy(), a[:, 2])
