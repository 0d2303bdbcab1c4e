"""Null-space objectives for the gradient projection method (paper, Section II-C).

An objective is a cost U(q) (a "goodness" to minimize in the task null space); it reports its
gradient dU/dq, gain included. The controller forms F = -sum of the gradients and adds
(I - J+ Jt) F to the joint velocity (eq 8), which changes nothing in the task while Jt has
full rank (strict priority).
"""

from __future__ import annotations

from typing import Protocol, runtime_checkable

import numpy as np

from stereotrack.line_of_sight import LineOfSight

__all__ = ["NullSpaceObjective"]


@runtime_checkable
class NullSpaceObjective(Protocol):
    """A cost U(q) whose gradient the controller descends in the task null space."""

    def gradient(self, q_rad: np.ndarray, los: LineOfSight) -> np.ndarray:
        """dU/dq at q, shape (n,), gain included (units of U per rad)."""
        ...
