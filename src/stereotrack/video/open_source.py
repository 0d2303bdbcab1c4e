"""One camera source from one string (the command line's ``--video SOURCE``):

    simulated            the simulated stereo camera (:mod:`~stereotrack.video.simulated_source`)
                         at the cell file's rig, the joints from ``joints``
    synthetic            the test pattern (:mod:`stereotrack.video.synthetic_source`)
    0, /dev/video0       a V4L2 / UVC device (:mod:`~stereotrack.video.opencv_source`);
                         with two eyes (asked, or a stereo cell file) one side-by-side
                         device split into eyes
    0,2                  two devices: a stereo pair (left, right)
    PATH                 a video file (played at its frame rate, in a loop)
    gst:PIPELINE         a GStreamer pipeline ending in appsink (where OpenCV has GStreamer)
    module:factory       a plug-in (:mod:`~stereotrack.video.plugin_source`)

``size_px`` (one eye's width, height), ``eyes`` and ``fps`` default to the cell file's camera
(:class:`~stereotrack.video.rig.CameraRig`: the intrinsics' size, ``[follower.camera.stereo]``,
``fps``) when ``cell`` is given; a device or a file is then refused if it does not give that
size. Without a cell, a device gives what it gives, and the synthetic pattern is 2 x 640x480 at
30 fps. Anything else is refused with :class:`~stereotrack.video.source_errors.
CameraSourceError` naming what was given.
"""

from __future__ import annotations

import importlib
import re
from pathlib import Path
from typing import Any

from stereotrack.video.plugin_source import PLUGIN_SPEC
from stereotrack.video.source import CameraSource
from stereotrack.video.source_errors import CameraSourceError

__all__ = ["SOURCE_KINDS", "open_source"]

SOURCE_KINDS = ("simulated", "synthetic", "DEVICE", "DEVICE,DEVICE", "FILE", "gst:PIPELINE",
                "module:factory")
_DEVICE = re.compile(r"\d+|/dev/\S+")


def _rig_defaults(cell: Any, size_px: tuple[int, int] | None, eyes: int | None,
                  fps: float | None) -> tuple[tuple[int, int] | None, int | None, float | None]:
    if cell is None:
        return size_px, eyes, fps
    from stereotrack.video.rig import CameraRig

    rig = CameraRig.from_cell(cell)
    return (size_px or rig.size_px, eyes or len(rig.eyes), fps or rig.fps)


def _check_size(spec: str, size_px: Any) -> tuple[int, int] | None:
    if size_px is None:
        return None
    try:
        w, h = (int(v) for v in size_px)
    except (TypeError, ValueError):
        raise CameraSourceError(spec, f"expected a size (width, height), got {size_px!r}") from None
    if not (16 <= w <= 8192 and 16 <= h <= 8192):
        raise CameraSourceError(spec, f"expected a size within 16..8192 px, got {w}x{h}")
    return w, h


def open_source(spec: str, *, size_px: tuple[int, int] | None = None, eyes: int | None = None,
                fps: float | None = None, cell: Any = None, joints: Any = None) -> CameraSource:
    """The camera source ``spec`` names (module docstring)."""
    spec = str(spec).strip()
    size_px = _check_size(spec, size_px)
    if eyes is not None and eyes not in (1, 2):
        raise CameraSourceError(spec, f"expected 1 or 2 eyes, got {eyes!r}")
    if spec == "simulated":
        from stereotrack.video.simulated_source import SimulatedSource

        if cell is None:
            from stereotrack.cell.cell_file import default_cell_file

            cell = default_cell_file()
        return SimulatedSource(cell, joints, size_px=size_px, eyes=eyes, fps=fps)
    if spec == "synthetic":
        try:
            module = importlib.import_module("stereotrack.video.synthetic_source")
        except ModuleNotFoundError as exc:
            raise CameraSourceError(spec, f"the synthetic source is not in this installation "
                                          f"({exc})") from exc
        s, e, f = _rig_defaults(cell, size_px, eyes, fps)
        return module.SyntheticSource(size_px=s or (640, 480), eyes=e or 2, fps=f or 30.0)
    from stereotrack.video.opencv_source import OpenCVSource

    s, e, f = _rig_defaults(cell, size_px, eyes, fps)
    if spec.startswith("gst:"):
        return OpenCVSource([spec], eyes=e, size_px=s, fps=f)
    parts = [p.strip() for p in spec.split(",")]
    if len(parts) == 2 and all(_DEVICE.fullmatch(p) for p in parts):
        return OpenCVSource(parts, eyes=2, size_px=s, fps=f)
    if _DEVICE.fullmatch(spec):
        return OpenCVSource([spec], eyes=e, size_px=s, fps=f)
    if PLUGIN_SPEC.fullmatch(spec):
        from stereotrack.video.plugin_source import PluginSource

        return PluginSource(spec, size_px=s, eyes=e, fps=f)
    if not spec or "," in spec or not Path(spec).exists():
        raise CameraSourceError(spec, "no such device or file; expected one of "
                                      + ", ".join(SOURCE_KINDS))
    return OpenCVSource([spec], eyes=e, size_px=s, fps=f, loop=True)
