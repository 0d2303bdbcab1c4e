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
rendering competes with the RSI answers for the interpreter. A real camera plugs in as another
implementation of this protocol; none is built in.
"""

from __future__ import annotations

from typing import Protocol

import numpy as np

from stereotrack.calibration.procedure import Frame
from stereotrack.calibration.render import MarkerImageRenderer

__all__ = ["ImageSource", "RenderedImages"]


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
