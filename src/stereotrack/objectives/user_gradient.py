"""Any user cost, given by its gradient function."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from stereotrack.errors import InvalidInputError
from stereotrack.line_of_sight import LineOfSight

__all__ = ["UserGradient"]


@dataclass(frozen=True)
class UserGradient:
    """Wraps ``fn(q_rad, los) -> dU/dq`` (shape (n,)); a non-finite result is an error."""

    fn: Callable[[np.ndarray, LineOfSight], np.ndarray]

    def gradient(self, q_rad: np.ndarray, los: LineOfSight) -> np.ndarray:
        g = np.asarray(self.fn(q_rad, los), dtype=float)
        if g.shape != q_rad.shape or not np.all(np.isfinite(g)):
            raise InvalidInputError("user gradient", f"finite, shape {q_rad.shape}",
                                    f"shape {g.shape}")
        return g
