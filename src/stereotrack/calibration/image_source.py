"""Where the live calibration's pictures come from: the follower camera at each planned pose.

The live drive (:mod:`stereotrack.calibration.rsi_live`) calls :meth:`ImageSource.take` once
per pose, while both robots stand at rest, with the joints they reported over RSI at that
moment (their last AIPos, radians); the pictures and those joints come back as
:class:`~stereotrack.calibration.procedure.Frame` objects from :meth:`ImageSource.frames` once
the robots have stopped, for the solve (:func:`~stereotrack.calibration.procedure.
calibrate_frames`, as ``--images`` reads them).

``take`` must return quickly (the robots hold while it runs; it runs beside the RSI loops, not
in them): a frame grabber exposes and copies the frame there. The emulated cell's source,
:class:`RenderedImages`, only notes the joints there and renders the pictures in ``frames``
(:class:`~stereotrack.calibration.render.MarkerImageRenderer` on the true cell), so that no
rendering competes with the RSI answers for the interpreter. A real camera is
:class:`CameraImages` over a :class:`~stereotrack.video.source.CameraSource` (any of
:func:`stereotrack.video.open_source.open_source`'s): ``take`` waits for the first frame
captured after it was called (the robots already at rest: no picture of the motion before) and
keeps one eye of it (the left: the eye ``[follower.camera.intrinsics]`` describes; with a stereo
rig the solved camera pose is that eye's, the rig's centre b/2 along its image x).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any, Protocol

import numpy as np

from stereotrack.calibration.procedure import Frame
from stereotrack.calibration.render import MarkerImageRenderer
from stereotrack.errors import InvalidInputError

__all__ = ["CameraImages", "ImageSource", "RenderedImages"]


class ImageSource(Protocol):
    def take(self, name: str, q_follower_rad: np.ndarray, q_leader_rad: np.ndarray) -> None:
        """The picture now, both robots at rest at these (measured) joints."""
        ...

    def frames(self) -> list[Frame]:
        """Every picture taken, in order, with its joints."""
        ...

    def close(self) -> None: ...


class RenderedImages:
    """The emulated cell's camera: the pictures rendered on the true cell at the joints each
    was taken at (module docstring)."""

    def __init__(self, renderer: MarkerImageRenderer) -> None:
        self.renderer = renderer
        self._taken: list[tuple[str, np.ndarray, np.ndarray]] = []

    def take(self, name: str, q_follower_rad: np.ndarray, q_leader_rad: np.ndarray) -> None:
        self._taken.append((name, np.array(q_follower_rad, dtype=float),
                            np.array(q_leader_rad, dtype=float)))

    def frames(self) -> list[Frame]:
        return [Frame(name, self.renderer.render(q_f, q_l).image, q_f, q_l)
                for name, q_f, q_l in self._taken]

    def close(self) -> None:
        return None


class CameraImages:
    """A camera source's pictures (module docstring). Args: source: a
    :class:`~stereotrack.video.source.CameraSource` (closed with this); eye: which eye's
    picture (0: left or the only one); timeout_s: how long ``take`` waits for a fresh frame."""

    def __init__(self, source: Any, eye: int = 0, timeout_s: float = 5.0,
                 clock: Callable[[], float] = time.perf_counter) -> None:
        if not 0 <= eye < int(source.eyes):
            raise InvalidInputError("eye", f"0..{int(source.eyes) - 1} (the source's eyes)",
                                    f"{eye}")
        self.source, self.eye, self.timeout_s, self._clock = source, eye, timeout_s, clock
        self._taken: list[Frame] = []

    def take(self, name: str, q_follower_rad: np.ndarray, q_leader_rad: np.ndarray) -> None:
        t_asked = self._clock()
        deadline = time.monotonic() + self.timeout_s
        while True:
            frame = self.source.read(max(0.0, deadline - time.monotonic()))
            if frame is not None and frame.t_capture_s >= t_asked:
                break
            if time.monotonic() >= deadline:
                raise InvalidInputError("camera", f"a frame captured after {name!r} was asked "
                                        f"for, within {self.timeout_s:g} s", "none (the camera "
                                        "stopped delivering?)")
        self._taken.append(Frame(name, frame.eyes[self.eye].copy(),
                                 np.array(q_follower_rad, dtype=float),
                                 np.array(q_leader_rad, dtype=float)))

    def frames(self) -> list[Frame]:
        return list(self._taken)

    def close(self) -> None:
        self.source.close()
