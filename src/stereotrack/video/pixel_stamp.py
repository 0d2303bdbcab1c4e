"""A frame's number and capture time written into its pixels, to be read back after the whole
chain (encoder, link, decoder, browser): the chain's latency and order measured from what the
viewer was shown, not from what the software says.

The stamp is a band at the top left of the (left) eye: four rows of ``PER_ROW`` square cells,
each ``1 / GRID`` of the eye's width across, black (0) or white (1), most significant bit first:
32 bits of the frame number, then 64 bits of the capture time in microseconds (the cell's
clock), then 8 bits of check sum (the bytes' sum plus 0xA5, mod 256: an all-black or all-white
band is no stamp). The layout is proportional to the eye's width, so a scaled picture (the
encoder's lower resolutions) reads back too; cells of 1/40 of the width (16 px at 640) survive
H.264 at any usable bitrate. A reader that finds the check sum wrong returns None rather than a
wrong figure. The station page's JavaScript reader follows ``STAMP_LAYOUT``.
"""

from __future__ import annotations

import numpy as np

from stereotrack.errors import InvalidInputError

__all__ = ["BITS", "GRID", "PER_ROW", "STAMP_LAYOUT", "read_stamp", "stamp"]

GRID = 40
SEQ_BITS, TIME_BITS, CHECK_BITS = 32, 64, 8
BITS = SEQ_BITS + TIME_BITS + CHECK_BITS
PER_ROW = BITS // 4
STAMP_LAYOUT = {"grid": GRID, "per_row": PER_ROW, "seq_bits": SEQ_BITS,
                "time_bits": TIME_BITS, "check_bits": CHECK_BITS, "check_offset": 0xA5}


def _bits(seq: int, t_us: int) -> np.ndarray:
    payload = seq.to_bytes(4, "big") + t_us.to_bytes(8, "big")
    raw = payload + bytes([(sum(payload) + 0xA5) % 256])
    return np.unpackbits(np.frombuffer(raw, dtype=np.uint8))


def stamp(eye_rgb: np.ndarray, seq: int, t_capture_s: float) -> None:
    """Write the stamp into one eye's image (uint8, HxWx3, W >= 128) in place."""
    if not 0 <= seq < 2**32:
        raise InvalidInputError("seq", "0 <= seq < 2**32", f"{seq}")
    t_us = int(round(t_capture_s * 1e6))
    if not 0 <= t_us < 2**63:
        raise InvalidInputError("t_capture_s", "0 <= t < 2**63 us", f"{t_capture_s}")
    for (r0, r1, c0, c1), b in zip(_cells(eye_rgb.shape, eye_rgb.shape[1], 0.0),
                                   _bits(seq, t_us), strict=True):
        eye_rgb[r0:r1, c0:c1] = 255 if b else 0


def read_stamp(image_rgb: np.ndarray, eyes: int = 1) -> tuple[int, float] | None:
    """``(seq, t_capture_s)`` from a stamped (possibly compressed or scaled) picture of
    ``eyes`` eyes side by side (the stamp in the left one); None when the check sum disagrees
    (no stamp, or damaged)."""
    luma = image_rgb.mean(axis=2) if image_rgb.ndim == 3 else image_rgb
    # each cell's middle half, away from its blurred edges
    bits = np.array([luma[r0:r1, c0:c1].mean() > 127.5
                     for r0, r1, c0, c1 in _cells(luma.shape, luma.shape[1] / eyes, 0.25)],
                    dtype=np.uint8)
    raw = np.packbits(bits).tobytes()
    if (sum(raw[:12]) + 0xA5) % 256 != raw[12]:
        return None
    return int.from_bytes(raw[:4], "big"), int.from_bytes(raw[4:12], "big") * 1e-6


def _cells(shape: tuple[int, ...], eye_width_px: float, margin: float
           ) -> list[tuple[int, int, int, int]]:
    """Each cell's pixel rows and columns ``(r0, r1, c0, c1)``, ``margin`` of a cell cut off
    each side."""
    size = eye_width_px / GRID
    if eye_width_px < 128 or shape[0] < 4 * size:
        raise InvalidInputError("image", "an eye >= 128 px wide", f"{shape[1]}x{shape[0]}")
    out = []
    for k in range(BITS):
        y, x = (k // PER_ROW) * size, (k % PER_ROW) * size
        out.append((round(y + margin * size), round(y + (1 - margin) * size),
                    round(x + margin * size), round(x + (1 - margin) * size)))
    return out
