"""A frame's number and capture time written into its pixels, to be read back after the whole
chain (encoder, link, decoder, browser): the chain's latency and order measured from what the
viewer was shown, not from what the software says.

The stamp is one band at the top of the image, ``BITS`` cells of ``CELL_PX`` x ``CELL_PX``
pixels, black (0) or white (1), most significant bit first: 32 bits of the frame number, then
64 bits of the capture time in microseconds (the cell's clock), then 8 bits of check sum (the
bytes' sum plus 0xA5, mod 256: an all-black or all-white band is no stamp). Large cells
survive H.264 at any usable bitrate; a reader that finds the
check sum wrong returns None rather than a wrong figure. The JavaScript reader in the station
page follows the same layout (``STAMP_LAYOUT``).
"""

from __future__ import annotations

import numpy as np

from stereotrack.errors import InvalidInputError

__all__ = ["BITS", "CELL_PX", "STAMP_LAYOUT", "read_stamp", "stamp"]

CELL_PX = 8
SEQ_BITS, TIME_BITS, CHECK_BITS = 32, 64, 8
BITS = SEQ_BITS + TIME_BITS + CHECK_BITS
STAMP_LAYOUT = {"cell_px": CELL_PX, "seq_bits": SEQ_BITS, "time_bits": TIME_BITS,
                "check_bits": CHECK_BITS}


def _bits(seq: int, t_us: int) -> np.ndarray:
    payload = seq.to_bytes(4, "big") + t_us.to_bytes(8, "big")
    raw = payload + bytes([(sum(payload) + 0xA5) % 256])
    return np.unpackbits(np.frombuffer(raw, dtype=np.uint8))


def stamp(image_rgb: np.ndarray, seq: int, t_capture_s: float) -> None:
    """Write the stamp into ``image_rgb`` (uint8, HxWx3) in place; its width must hold
    ``BITS`` cells (832 px: use two rows of cells below that, see ``_cells``)."""
    if not 0 <= seq < 2**32:
        raise InvalidInputError("seq", "0 <= seq < 2**32", f"{seq}")
    t_us = int(round(t_capture_s * 1e6))
    if not 0 <= t_us < 2**63:
        raise InvalidInputError("t_capture_s", "0 <= t < 2**63 us", f"{t_capture_s}")
    for (r, c), b in zip(_cells(image_rgb.shape), _bits(seq, t_us), strict=True):
        image_rgb[r:r + CELL_PX, c:c + CELL_PX] = 255 if b else 0


def read_stamp(image_rgb: np.ndarray) -> tuple[int, float] | None:
    """``(seq, t_capture_s)`` from a stamped (possibly compressed) image; None when the check
    sum disagrees (no stamp, or damaged)."""
    luma = image_rgb.mean(axis=2) if image_rgb.ndim == 3 else image_rgb
    m = CELL_PX // 4  # read the cell's middle, away from its blurred edges
    bits = np.array([luma[r + m:r + CELL_PX - m, c + m:c + CELL_PX - m].mean() > 127.5
                     for r, c in _cells(image_rgb.shape)], dtype=np.uint8)
    raw = np.packbits(bits).tobytes()
    if (sum(raw[:12]) + 0xA5) % 256 != raw[12]:
        return None
    return int.from_bytes(raw[:4], "big"), int.from_bytes(raw[4:12], "big") * 1e-6


def _cells(shape: tuple[int, ...]) -> list[tuple[int, int]]:
    """Top-left corners of the stamp's cells, row after row of as many as the width holds."""
    per_row = shape[1] // CELL_PX
    if per_row < 8 or shape[0] < CELL_PX * -(-BITS // per_row):
        raise InvalidInputError("image", f"room for {BITS} cells of {CELL_PX} px",
                                f"{shape[1]}x{shape[0]}")
    return [((k // per_row) * CELL_PX, (k % per_row) * CELL_PX) for k in range(BITS)]
