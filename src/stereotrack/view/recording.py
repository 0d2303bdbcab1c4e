"""Saving the camera image: single PNGs, numbered PNG frames of a run, an animated GIF.

PNG and GIF writing use Pillow (a dependency of matplotlib, so always present). A
:class:`CameraRecorder` writes ``frame_00000.png``, ``frame_00001.png``, ... into a directory
at a fixed rate of run time and, on :meth:`~CameraRecorder.close`, ``run.gif`` from the first
``MAX_GIF_FRAMES`` of them (a short video; PNG frames can be made into an MP4 with e.g.
``ffmpeg -framerate 10 -i frame_%05d.png run.mp4``).
"""

from __future__ import annotations

import io
import logging
from pathlib import Path

import numpy as np
from PIL import Image

from stereotrack.errors import InvalidInputError

__all__ = ["MAX_GIF_FRAMES", "CameraRecorder", "png_bytes", "save_png"]

log = logging.getLogger(__name__)

MAX_GIF_FRAMES = 600


def png_bytes(image: np.ndarray) -> bytes:
    """The image (H, W, 3) uint8 encoded as PNG."""
    buf = io.BytesIO()
    Image.fromarray(np.ascontiguousarray(image, dtype=np.uint8)).save(buf, format="PNG")
    return buf.getvalue()


def save_png(image: np.ndarray, path: str | Path) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_bytes(png_bytes(image))
    return path


class CameraRecorder:
    """Numbered PNG frames every 1/fps s of run time, and a GIF of them when closed."""

    def __init__(self, directory: str | Path, fps: float = 10.0, gif: bool = True) -> None:
        if not (np.isfinite(fps) and 0 < fps <= 100):
            raise InvalidInputError("fps", "a rate in (0, 100] frames/s", f"{fps}")
        self.directory = Path(directory)
        self.directory.mkdir(parents=True, exist_ok=True)
        self.fps = float(fps)
        self.gif = gif
        self.paths: list[Path] = []
        self._next_t = -np.inf

    def due(self, t_s: float) -> bool:
        """Whether a frame at run time t_s should be recorded."""
        return t_s >= self._next_t - 1e-9

    def add(self, t_s: float, image: np.ndarray) -> Path | None:
        """Write the image if a frame is due at t_s; its path, or None."""
        if not self.due(t_s):
            return None
        period = 1.0 / self.fps
        # on schedule: the next slot; late by more than a slot (or first): restart from t_s
        late = not np.isfinite(self._next_t) or t_s - self._next_t > period
        self._next_t = (t_s if late else self._next_t) + period
        path = save_png(image, self.directory / f"frame_{len(self.paths):05d}.png")
        self.paths.append(path)
        return path

    def close(self) -> Path | None:
        """Write ``run.gif`` (if enabled and there are frames); its path, or None."""
        if not (self.gif and self.paths):
            return None
        frames = [Image.open(p).convert("P", palette=Image.Palette.ADAPTIVE)
                  for p in self.paths[:MAX_GIF_FRAMES]]
        out = self.directory / "run.gif"
        frames[0].save(out, save_all=True, append_images=frames[1:],
                       duration=int(round(1000 / self.fps)), loop=0)
        log.info("wrote %s (%d frames) and %d PNG frames in %s", out.name, len(frames),
                 len(self.paths), self.directory)
        return out
