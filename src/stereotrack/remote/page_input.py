"""The operator's input from the station's browser page (its Gamepad API or keyboard), as the
station's command source.

The page posts ``{"v_world_m_s": [vx, vy, vz], "enabled": bool}`` at ~25 Hz (the enabling
button: the gamepad's right shoulder button, or the space bar held). :meth:`PageInput.command`
hands out the newest; older than ``timeout_s`` (a closed or frozen tab, a dropped connection)
it is (0, 0, 0) with the button released, so the cell's dead-man stops the leader. Speeds are
clipped to ``max_speed_m_s`` (direction kept); a malformed post is refused and counted.
"""

from __future__ import annotations

import math
import threading
import time
from typing import Any

import numpy as np

from stereotrack.errors import InvalidInputError

__all__ = ["PageInput"]


class PageInput:
    def __init__(self, max_speed_m_s: float, timeout_s: float = 0.3,
                 clock: Any = time.perf_counter) -> None:
        self.max_speed_m_s = float(max_speed_m_s)
        self.timeout_s = float(timeout_s)
        self.clock = clock
        self.refused = 0
        self.posts = 0
        self._lock = threading.Lock()
        self._v = np.zeros(3)
        self._enabled = False
        self._t: float | None = None

    def post(self, doc: Any) -> None:
        """One post from the page (InvalidInputError when malformed)."""
        try:
            v = np.asarray(doc["v_world_m_s"], dtype=float)
            enabled = doc["enabled"]
        except (KeyError, TypeError, ValueError):
            self.refused += 1
            raise InvalidInputError("page input", '{"v_world_m_s": [3 numbers], "enabled": '
                                    'bool}', repr(doc)[:80]) from None
        if v.shape != (3,) or not np.all(np.isfinite(v)) or not isinstance(enabled, bool):
            self.refused += 1
            raise InvalidInputError("page input", "3 finite numbers and a boolean",
                                    repr(doc)[:80])
        speed = float(np.linalg.norm(v))
        if speed > self.max_speed_m_s:
            v = v * (self.max_speed_m_s / speed)
        with self._lock:
            self._v, self._enabled, self._t = v, enabled, self.clock()
            self.posts += 1

    def command(self, t_s: float) -> tuple[tuple[float, float, float], bool]:
        """The station's command now (module docstring)."""
        with self._lock:
            t, v, enabled = self._t, self._v, self._enabled
        if t is None or not math.isfinite(t) or self.clock() - t > self.timeout_s:
            return (0.0, 0.0, 0.0), False
        return (float(v[0]), float(v[1]), float(v[2])), enabled
