"""Entry points: serve a live run, replay a finished run, or open a viewer to push frames to.

* :func:`serve_live`: the cell stepped in real time, the leader driven by an input device or
  by the scenario (``stereotrack view``);
* :func:`serve_run`: a :class:`~stereotrack.sim.SimResult` played back (``simulate --view``);
* :func:`open_viewer`: a :class:`CellViewer` for a loop of one's own (``rsi demo --view``):
  call ``viewer.show(t_s, q_follower_rad, p_target_world_m, q_leader_rad)`` every cycle.

``serve_*`` block until the run ends (``loop=False``), ``stop`` is set, ``max_wall_s`` passes
or Ctrl-C / SIGTERM (:func:`stereotrack.stopping.on_stop`), and always close the server. The
page is served on 127.0.0.1 only.
"""

from __future__ import annotations

import logging
import threading
import webbrowser
from collections.abc import Callable
from pathlib import Path

from stereotrack.sim.cell import Cell, paper_cell
from stereotrack.sim.simulator import SimConfig, SimResult
from stereotrack.stopping import on_stop
from stereotrack.teleop.device import InputDevice
from stereotrack.view.live_run import LiveRun
from stereotrack.view.pinhole import PinholeCamera
from stereotrack.view.recording import CameraRecorder
from stereotrack.view.replay import ReplayRun
from stereotrack.view.session import FrameSource, SessionStats, ViewerSession
from stereotrack.view.viewer import CellViewer

__all__ = ["Announce", "open_viewer", "serve_live", "serve_run"]

log = logging.getLogger(__name__)


Announce = Callable[[str], None]
"""Called with the page's URL once it is served (e.g. to print it); None logs it at INFO."""


def open_viewer(cell: Cell | None = None, *, port: int = 8080, open_browser: bool = True,
                camera: PinholeCamera | None = None, title: str = "stereotrack",
                announce: Announce | None = None) -> CellViewer:
    """A viewer serving now (use it as a context manager; it closes the server)."""
    viewer = CellViewer(cell, port=port, camera=camera, title=title)
    if announce is not None:
        announce(viewer.url)
    else:
        log.info("viewer at %s", viewer.url)
    if open_browser:
        webbrowser.open(viewer.url)
    return viewer


def _serve(viewer: CellViewer, source: FrameSource, *, loop: bool, realtime_factor: float,
           record_dir: Path | None, record_fps: float, stop: threading.Event | None,
           max_wall_s: float | None) -> SessionStats:
    recorder = CameraRecorder(record_dir, fps=record_fps) if record_dir is not None else None
    session = ViewerSession(viewer, source, realtime_factor=realtime_factor, loop=loop,
                            recorder=recorder)
    stop = stop or threading.Event()
    try:
        with on_stop(stop.set):  # Ctrl-C ends the run (stereotrack.stopping)
            session.run(stop, max_wall_s)
    except KeyboardInterrupt:  # a second Ctrl-C: the frames so far are kept
        if recorder is not None:
            recorder.close()
        raise
    finally:
        viewer.close()
    return session.stats


def serve_live(
    config: SimConfig,
    device: InputDevice | None = None,
    *,
    cell: Cell | None = None,
    port: int = 8080,
    open_browser: bool = True,
    camera: PinholeCamera | None = None,
    loop: bool = True,
    realtime_factor: float = 1.0,
    record_dir: Path | None = None,
    record_fps: float = 10.0,
    stop: threading.Event | None = None,
    max_wall_s: float | None = None,
    announce: Announce | None = None,
    wrap_source: Callable[[FrameSource], FrameSource] | None = None,
) -> SessionStats:
    """Run the cell live in the viewer (see module docstring); closes ``device`` at the end.
    ``wrap_source``: what steps the run instead of it (a recording of its frames)."""
    try:
        cell = cell or paper_cell()
        source: FrameSource = LiveRun(cell, config, device)
        if wrap_source is not None:
            source = wrap_source(source)
        viewer = open_viewer(cell, port=port, open_browser=open_browser, camera=camera,
                             announce=announce)
        return _serve(viewer, source, loop=loop, realtime_factor=realtime_factor,
                      record_dir=record_dir, record_fps=record_fps, stop=stop,
                      max_wall_s=max_wall_s)
    finally:
        if device is not None:  # always: a keyboard gives the terminal back
            device.close()


def serve_run(
    result: SimResult,
    *,
    cell: Cell | None = None,
    port: int = 8080,
    open_browser: bool = True,
    camera: PinholeCamera | None = None,
    loop: bool = True,
    realtime_factor: float = 1.0,
    record_dir: Path | None = None,
    record_fps: float = 10.0,
    stop: threading.Event | None = None,
    max_wall_s: float | None = None,
    announce: Announce | None = None,
    on_open: Callable[[CellViewer], object] | None = None,
) -> SessionStats:
    """Play a finished simulator run back in the viewer, in real time (see module docstring).

    ``cell`` must be the cell the run was simulated in (default: the paper's cell);
    ``on_open(viewer)``, once it serves: scene objects of the caller's (a painted part).
    """
    viewer = open_viewer(cell, port=port, open_browser=open_browser, camera=camera,
                         announce=announce)
    if on_open is not None:
        try:
            on_open(viewer)
        except BaseException:
            viewer.close()
            raise
    return _serve(viewer, ReplayRun(result), loop=loop, realtime_factor=realtime_factor,
                  record_dir=record_dir, record_fps=record_fps, stop=stop,
                  max_wall_s=max_wall_s)
