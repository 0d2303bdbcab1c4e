"""White grey-level noise for the emulated camera's pictures, from a bank drawn once: each
picture gets one of ``count`` fields n ~ N(0, sigma^2) per pixel (rounded to integers), flipped
in x and / or y at random, so 4 ``count`` distinct fields,

    I'(u, v) = clip(I(u, v) + n(u, v), 0, 255),

the same value on the three channels (a grey picture, as :class:`~stereotrack.vision.
MarkerPairRenderer` draws them). Drawing 2 x 640 x 480 normals per pair costs ~16 ms, more than
drawing the marker; a field from the bank ~1.5 ms. The detector sees noise of the same level;
that two pictures share a field (rotated) does not matter to it.
"""

from __future__ import annotations

import numpy as np

__all__ = ["GreyNoiseBank"]


class GreyNoiseBank:
    """Args: size_px: (width, height) of the pictures; sigma: the noise's standard deviation
    (grey levels); count: fields drawn; seed: the generator's."""

    def __init__(self, size_px: tuple[int, int], sigma: float, count: int = 8,
                 seed: int = 0) -> None:
        w, h = (int(v) for v in size_px)
        self._rng = np.random.default_rng(seed)
        self._fields = np.rint(self._rng.normal(0.0, float(sigma), (count, h, w))).astype(
            np.int16)

    def add(self, picture: np.ndarray) -> np.ndarray:
        """The (H, W, 3) uint8 grey picture with a field of the bank added (a new array)."""
        field = self._fields[int(self._rng.integers(len(self._fields)))]
        flip = int(self._rng.integers(4))
        if flip & 1:
            field = field[:, ::-1]
        if flip & 2:
            field = field[::-1]
        grey = np.clip(picture[..., 0].astype(np.int16) + field, 0, 255).astype(np.uint8)
        return np.repeat(grey[..., None], 3, axis=2)
