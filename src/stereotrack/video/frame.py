"""A frame of the follower's camera: one picture per eye, taken at one instant.

``eyes`` holds one RGB image (``uint8``, ``(height, width, 3)``) per eye: one for a mono camera,
two (left, right) for a stereo rig, both of one size. ``t_capture_s`` is the capture instant on
the cell PC's clock (``time.perf_counter`` there; a camera's own clock is mapped onto it by its
source), ``seq`` counts the source's frames from 1 (a gap is a frame the source dropped).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from stereotrack.errors import InvalidInputError

__all__ = ["VideoFrame"]


@dataclass(frozen=True)
class VideoFrame:
    seq: int
    t_capture_s: float
    eyes: tuple[np.ndarray, ...]

    def __post_init__(self) -> None:
        if not 1 <= len(self.eyes) <= 2:
            raise InvalidInputError("eyes", "one image (mono) or two (left, right)",
                                    f"{len(self.eyes)}")
        shape = self.eyes[0].shape
        for k, e in enumerate(self.eyes):
            if e.dtype != np.uint8 or e.ndim != 3 or e.shape[2] != 3 or e.shape != shape:
                raise InvalidInputError(f"eyes[{k}]", f"uint8 RGB of shape {shape}",
                                        f"{e.dtype} {e.shape}")
        if not math.isfinite(self.t_capture_s):
            raise InvalidInputError("t_capture_s", "a finite time", f"{self.t_capture_s}")

    @property
    def size_px(self) -> tuple[int, int]:
        """One eye's (width, height)."""
        h, w = self.eyes[0].shape[:2]
        return w, h

    def side_by_side(self) -> np.ndarray:
        """The eyes next to each other, left first (a copy for two eyes; the image for one)."""
        return self.eyes[0] if len(self.eyes) == 1 else np.concatenate(self.eyes, axis=1)
