"""A camera from a plug-in, ``module:factory`` (GenICam through harvesters, a vendor's SDK,
anything OpenCV does not open): ``factory`` is imported and called with those of ``size_px``,
``eyes``, ``fps`` that were asked and that it takes (by its signature), and returns either

- a :class:`~stereotrack.video.source.CameraSource` (``fps``, ``eyes``, ``size_px``, ``read``,
  ``close``): checked (1 or 2 eyes, a size, a rate; the size and eyes asked, if any) and read
  through, each frame checked; or
- a frame grabber: a callable that blocks until the camera's next frame and returns one eye's
  RGB image (``uint8``, ``(h, w, 3)``; two eyes side by side when ``eyes=2`` was asked), a
  sequence of images (one per eye), a :class:`~stereotrack.video.frame.VideoFrame` (its
  ``t_capture_s`` kept: the grabber maps its camera's clock onto ``time.perf_counter``), or
  None (no frame this time). It runs in a :class:`~stereotrack.video.grab_loop.GrabLoop`; the
  capture time is ``clock()`` when it returns. Its ``close()``, if it has one, is called at the
  end; its ``fps``, if it has one, is the source's rate (else the rate asked, else 30). Without
  a size asked, the first frame sets the size and eyes (:class:`PluginSource` waits
  ``open_timeout_s`` for it).

What else comes back is refused at open (:class:`~stereotrack.video.source_errors.
CameraSourceError`); a frame of the wrong size, eyes or type later is dropped, logged and
counted (``stats.rejected``), never passed on: the station sees a camera that stops.
"""

from __future__ import annotations

import importlib
import inspect
import logging
import math
import re
import time
from collections.abc import Callable
from typing import Any

import numpy as np

from stereotrack.video.frame import VideoFrame
from stereotrack.video.grab_loop import GrabLoop, SourceStats
from stereotrack.video.source import CameraSource
from stereotrack.video.source_errors import CameraSourceError

__all__ = ["PLUGIN_SPEC", "PluginSource", "load_factory"]

log = logging.getLogger(__name__)

PLUGIN_SPEC = re.compile(r"[A-Za-z_][\w]*(\.[A-Za-z_][\w]*)*:[A-Za-z_][\w]*(\.[A-Za-z_][\w]*)*")
"""``module:factory``: a dotted module, a colon, a dotted attribute of it."""


def load_factory(spec: str) -> Callable[..., Any]:
    """The callable ``module:factory`` names."""
    if PLUGIN_SPEC.fullmatch(spec) is None:
        raise CameraSourceError(spec, "expected module:factory (a dotted module, a colon, its "
                                      "callable)")
    module_name, _, attr = spec.partition(":")
    try:
        obj: Any = importlib.import_module(module_name)
    except ImportError as exc:
        raise CameraSourceError(spec, f"cannot import {module_name!r}: {exc}") from exc
    for part in attr.split("."):
        if not hasattr(obj, part):
            raise CameraSourceError(spec, f"{module_name!r} has no {attr!r}")
        obj = getattr(obj, part)
    if not callable(obj):
        raise CameraSourceError(spec, f"expected {attr!r} callable, got {type(obj).__name__}")
    return obj


def _call(spec: str, factory: Callable[..., Any], asked: dict[str, Any]) -> Any:
    try:
        params = inspect.signature(factory).parameters
        takes_all = any(p.kind is p.VAR_KEYWORD for p in params.values())
        kwargs = {k: v for k, v in asked.items() if v is not None and (takes_all or k in params)}
    except (TypeError, ValueError):  # no signature (a builtin): call it bare
        kwargs = {}
    try:
        return factory(**kwargs)
    except Exception as exc:
        raise CameraSourceError(spec, f"the factory failed: {type(exc).__name__}: {exc}") from exc


def _size(value: Any) -> tuple[int, int] | None:
    try:
        w, h = (int(v) for v in value)
    except (TypeError, ValueError):
        return None
    return (w, h) if 8 <= w <= 8192 and 8 <= h <= 8192 else None


class PluginSource:
    """Module docstring."""

    def __init__(self, spec: str, *, size_px: tuple[int, int] | None = None,
                 eyes: int | None = None, fps: float | None = None, open_timeout_s: float = 10.0,
                 clock: Callable[[], float] = time.perf_counter) -> None:
        self.spec = spec
        self._clock = clock
        made = _call(spec, load_factory(spec), {"size_px": size_px, "eyes": eyes, "fps": fps})
        self._source: CameraSource | None = None
        self._grabber: GrabLoop | None = None
        self.rejected = 0
        if isinstance(made, CameraSource):
            self._source = made
            try:
                self._adopt(made, size_px, eyes)
            except CameraSourceError:
                made.close()
                raise
        elif callable(made):
            self._open_grabber(made, size_px, eyes, fps, open_timeout_s)
        else:
            raise CameraSourceError(spec, f"expected the factory to return a CameraSource or a "
                                          f"callable frame grabber, got {type(made).__name__}")

    def _adopt(self, src: CameraSource, size_px: tuple[int, int] | None, eyes: int | None
               ) -> None:
        size = _size(getattr(src, "size_px", None))
        n, f = getattr(src, "eyes", None), getattr(src, "fps", None)
        if size is None or n not in (1, 2) or not (
                isinstance(f, int | float) and math.isfinite(f) and 0 < f <= 240):
            raise CameraSourceError(self.spec, f"expected a source with eyes 1 or 2, size_px "
                                               f"(w, h) and fps in (0, 240], got eyes {n!r}, "
                                               f"size_px {getattr(src, 'size_px', None)!r}, "
                                               f"fps {f!r}")
        self._expect(size, int(n), size_px, eyes)  # type: ignore[arg-type]
        self.size_px, self.eyes, self.fps = size, int(n), float(f)  # type: ignore[arg-type]

    def _expect(self, size: tuple[int, int], n: int, size_px: tuple[int, int] | None,
                eyes: int | None) -> None:
        if size_px is not None and tuple(size_px) != size:
            raise CameraSourceError(self.spec, f"gives {size[0]}x{size[1]} per eye, "
                                               f"{size_px[0]}x{size_px[1]} was asked (the cell "
                                               "file's follower.camera.intrinsics)")
        if eyes is not None and eyes != n:
            raise CameraSourceError(self.spec, f"gives {n} eye(s), {eyes} were asked")

    def _open_grabber(self, grab: Callable[[], Any], size_px: tuple[int, int] | None,
                      eyes: int | None, fps: float | None, open_timeout_s: float) -> None:
        self._grab_fn = grab
        self._split = eyes == 2
        self.eyes = eyes
        self.size_px = None if size_px is None else (int(size_px[0]), int(size_px[1]))
        f = getattr(grab, "fps", None)
        self.fps = float(f) if isinstance(f, int | float) and math.isfinite(f) and f > 0 else \
            float(fps or 30.0)
        closer = getattr(grab, "close", None)
        self._grabber = GrabLoop(self.spec, self._grab, self._check,
                                 release=closer if callable(closer) else None, clock=self._clock)
        if self.size_px is None or self.eyes is None:
            deadline = time.monotonic() + open_timeout_s
            while self.size_px is None or self.eyes is None:
                if time.monotonic() > deadline or self._grabber.stats.ended:
                    self._grabber.close()
                    raise CameraSourceError(self.spec, f"the grabber gave no valid frame within "
                                                       f"{open_timeout_s:g} s (to learn its size)")
                time.sleep(0.01)

    def _grab(self) -> object:
        got = self._grab_fn()
        t = self._clock()
        if got is None:
            time.sleep(0.005)
            return None
        if isinstance(got, VideoFrame):
            return got.eyes, got.t_capture_s
        if isinstance(got, np.ndarray):
            if self._split and got.ndim == 3:
                w = got.shape[1] // 2
                return (np.ascontiguousarray(got[:, :w]), np.ascontiguousarray(got[:, w:2 * w])), t
            return (got,), t
        if isinstance(got, list | tuple) and all(isinstance(e, np.ndarray) for e in got):
            return tuple(got), t
        raise TypeError(f"expected an image, images or a VideoFrame, got {type(got).__name__}")

    def _check(self, frame: VideoFrame) -> str | None:
        if self.size_px is None or self.eyes is None:  # the first frame sets them
            self.size_px, self.eyes = frame.size_px, len(frame.eyes)
            return None
        if frame.size_px != self.size_px or len(frame.eyes) != self.eyes:
            return (f"expected {self.eyes} x {self.size_px[0]}x{self.size_px[1]}, got "
                    f"{len(frame.eyes)} x {frame.size_px[0]}x{frame.size_px[1]}")
        return None

    @property
    def stats(self) -> SourceStats | None:
        """The grab loop's counts (None for a plug-in that is a source itself)."""
        return None if self._grabber is None else self._grabber.stats

    def read(self, timeout_s: float) -> VideoFrame | None:
        if self._grabber is not None:
            return self._grabber.read(timeout_s)
        deadline = time.monotonic() + max(0.0, timeout_s)
        while True:
            frame = self._source.read(max(0.0, deadline - time.monotonic()))  # type: ignore[union-attr]
            if frame is None:
                return None
            if isinstance(frame, VideoFrame) and frame.size_px == self.size_px and \
                    len(frame.eyes) == self.eyes:
                return frame
            self.rejected += 1
            if self.rejected == 1 or self.rejected % 100 == 0:
                log.warning("%s: frame refused (%d so far): expected a VideoFrame of %d x %s, "
                            "got %r", self.spec, self.rejected, self.eyes, self.size_px,
                            getattr(frame, "size_px", type(frame).__name__))
            if time.monotonic() >= deadline:
                return None

    def close(self) -> None:
        if self._grabber is not None:
            self._grabber.close()
        elif self._source is not None:
            self._source.close()

    def __enter__(self) -> PluginSource:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
