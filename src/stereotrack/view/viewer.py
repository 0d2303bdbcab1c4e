"""The viewer: a page on localhost with the cell in 3D, the camera image and live figures.

A :class:`CellViewer` owns a viser server bound to 127.0.0.1 (only this machine can connect),
the 3D scene (:mod:`stereotrack.view.scene`), the side panel (the follower camera's image,
:mod:`stereotrack.view.figures`, run controls) and the camera renderer. Any loop feeds it
frames with :meth:`CellViewer.push` (a :class:`ViewFrame`) or :meth:`CellViewer.show` (raw
joint positions and target); the page is redrawn at most ``publish_hz`` times a second and the
camera image rendered at most ``image_hz`` times a second of run time, so the caller's loop
can push every control cycle.

Controls in the page: pause/resume and restart (read by the runner through
:attr:`CellViewer.paused` and :meth:`CellViewer.take_restart`), and "save camera image" (a PNG
download).
"""

from __future__ import annotations

import contextlib
import io
import logging
import threading
import time
from types import TracebackType

import numpy as np

from stereotrack.errors import InvalidInputError
from stereotrack.sim.cell import Cell, paper_cell
from stereotrack.view.camera_image import CameraImageRenderer
from stereotrack.view.extras import require
from stereotrack.view.figures import LiveFigures
from stereotrack.view.frame import FrameBuilder, ViewFrame
from stereotrack.view.history import RunHistory
from stereotrack.view.pinhole import PinholeCamera
from stereotrack.view.recording import png_bytes
from stereotrack.view.robot_meshes import link_meshes
from stereotrack.view.scene import CellScene

__all__ = ["LOCALHOST", "CellViewer"]

log = logging.getLogger(__name__)

LOCALHOST = "127.0.0.1"


@contextlib.contextmanager
def _quiet():  # noqa: ANN202
    """Keep what viser prints off stdout (stdout may carry a command's JSON); log it instead."""
    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        yield
    if buf.getvalue().strip():
        log.debug("viser: %s", buf.getvalue().strip())


class CellViewer:
    """The page (see module docstring).

    Args:
        cell: the robots (default: the paper's cell).
        port: TCP port on 127.0.0.1; 0 picks a free one; a busy port is skipped upward.
        camera: the follower camera's pinhole.
        publish_hz: page updates per second (wall time) at most.
        image_hz: camera images per second of run time at most.
        history_s: the figures' time window.
        title: the panel's label.
    """

    def __init__(self, cell: Cell | None = None, *, port: int = 8080,
                 camera: PinholeCamera | None = None, publish_hz: float = 30.0,
                 image_hz: float = 10.0, history_s: float = 10.0,
                 title: str = "stereotrack") -> None:
        if not (isinstance(port, int) and 0 <= port <= 65535):  # viser would hang on it
            raise InvalidInputError("port", "a TCP port 0..65535 (0: any free port)", f"{port}")
        viser = require("viser", "view", "the viewer")
        self.cell = cell or paper_cell()
        self.camera = camera or PinholeCamera()
        follower_meshes = link_meshes(self.cell.follower)
        leader_meshes = link_meshes(self.cell.leader)
        with _quiet():  # viser prints a banner to stdout; the caller announces the URL
            self.server = viser.ViserServer(host=LOCALHOST, port=port, label=title,
                                            verbose=False)
        self._closed = False
        self._lock = threading.Lock()
        self._publish_interval_s = 1.0 / publish_hz
        self._image_interval_s = 1.0 / image_hz
        self._last_publish_wall = -np.inf
        self._last_image_t = -np.inf
        self._paused = False
        self._restart = threading.Event()
        self.frames_pushed = 0
        self.frames_published = 0
        self.latest_frame: ViewFrame | None = None
        self.latest_image: np.ndarray | None = None
        self.renderer = CameraImageRenderer(self.cell, self.camera, leader_meshes)
        self.history = RunHistory(self.cell.follower.n_joints, window_s=history_s)
        self._builder = FrameBuilder(self.cell.follower)
        self.scene = CellScene(self.server, self.cell, follower_meshes, leader_meshes,
                               self.camera)
        gui = self.server.gui
        with gui.add_folder("Follower camera"):
            blank = np.full((self.camera.height_px, self.camera.width_px, 3), 200, np.uint8)
            self._image = gui.add_image(blank, format="jpeg", jpeg_quality=85)
        with gui.add_folder("Live figures"):
            self.figures = LiveFigures(gui, self.cell.follower.joint_names, self.history)
        with gui.add_folder("Run"):
            self._pause_button = gui.add_button("Pause")
            restart = gui.add_button("Restart")
            save = gui.add_button("Save camera image")
        self._pause_button.on_click(lambda _: self._toggle_pause())
        restart.on_click(lambda _: self._restart.set())
        save.on_click(self._send_image)

    # -- page ----------------------------------------------------------------------------------
    @property
    def port(self) -> int:
        return int(self.server.get_port())

    @property
    def url(self) -> str:
        return f"http://{LOCALHOST}:{self.port}/"

    @property
    def paused(self) -> bool:
        return self._paused

    def take_restart(self) -> bool:
        """True once after the page's Restart button was pressed."""
        if self._restart.is_set():
            self._restart.clear()
            return True
        return False

    def _toggle_pause(self) -> None:
        self._paused = not self._paused
        self._pause_button.label = "Resume" if self._paused else "Pause"

    def _send_image(self, event: object) -> None:
        image = self.latest_image
        client = getattr(event, "client", None)
        if image is not None and client is not None:
            client.send_file_download(f"camera_{self.frames_pushed:06d}.png", png_bytes(image))

    # -- frames --------------------------------------------------------------------------------
    def push(self, frame: ViewFrame, now_wall_s: float | None = None) -> bool:
        """Take one frame; redraw the page if due. True if the page was redrawn."""
        now = time.perf_counter() if now_wall_s is None else now_wall_s
        with self._lock:
            self.frames_pushed += 1
            self.latest_frame = frame
            self.history.append(frame)
            if frame.t_s < self._last_image_t:  # a restarted run
                self._last_image_t = -np.inf
            image = None
            if frame.t_s - self._last_image_t >= self._image_interval_s - 1e-9:
                image = self.render_image(frame)
                self._last_image_t = frame.t_s
            if image is None and now - self._last_publish_wall < self._publish_interval_s:
                return False
            self._last_publish_wall = now
            self.scene.update(frame, None if image is None else image[::4, ::4])
            if image is not None:
                self._image.image = image
            self.figures.update(frame)
            self.frames_published += 1
            return True

    def render_image(self, frame: ViewFrame) -> np.ndarray:
        """The follower camera's image of the frame (kept as :attr:`latest_image`)."""
        image = self.renderer.render(frame.q_follower_rad, frame.q_leader_rad,
                                     frame.p_target_world_m)
        self.latest_image = image
        return image

    def show(self, t_s: float, q_follower_rad: np.ndarray, p_target_world_m: np.ndarray,
             q_leader_rad: np.ndarray | None = None, **kwargs: object) -> bool:
        """:meth:`push` from raw states (speeds by finite differences unless given; keyword
        arguments as :meth:`FrameBuilder.frame`)."""
        frame = self._builder.frame(t_s, q_follower_rad, p_target_world_m, q_leader_rad,
                                    **kwargs)  # type: ignore[arg-type]
        return self.push(frame)

    def reset_history(self) -> None:
        with self._lock:
            self.history.clear()
            self._builder.reset()
            self._last_image_t = -np.inf

    # -- lifetime ------------------------------------------------------------------------------
    def close(self) -> None:
        """Stop the server (once; later calls do nothing)."""
        if not self._closed:
            self._closed = True
            with _quiet():
                self.server.stop()

    def __enter__(self) -> CellViewer:
        return self

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        self.close()
