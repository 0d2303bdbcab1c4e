"""The station's browser page (``stereotrack station --connect``): served on 127.0.0.1 by a
small HTTP server in a thread (the standard library's), the page itself ``station.html``.
Only the tab the station opened may use it: every request carries the run's token and passes
the Host and Origin checks of :mod:`stereotrack.remote.page_guard` (``url`` has the token).

    GET  /?token=T      the page
    GET  /NAME.js       the page's scripts (the package's ``remote/*.js``: station_picture.js,
                        station_page.js, the video's station_video.js; 404 for another name)
    GET  /figures.json  the station's figures (delay, loss, latency, status, the alert), both
                        robots' link origins and the target (world, m) for the 3D view, the
                        ages the page marks stale by, each eye's overlay
    GET  /image.jpg     the newest camera frame (204 before any)
    POST /input         the operator's input from the page: {"v_world_m_s": [3], "enabled": b}
    POST /video/offer, POST /video/presented: the live video
                        (:mod:`stereotrack.remote.page_video`)

The page shows the live picture as its main element in a display mode the operator picks (both
eyes side by side, red-cyan anaglyph, either eye alone: ``station_picture.js``), with the target
point and each eye's view centre drawn over it, the cell in 3D (the robots as lines through
their link origins, seen from a view the operator can turn), the figures, and the alert
prominently (a red banner: why the cell does not follow); when news stops (the cell's status
older than ``STALE_AFTER_S``, no new picture) the picture is dimmed under a STALE banner and
the figures greyed with their age, until news returns. It reads the gamepad through the
browser's Gamepad API (left stick: x/y, right stick: z, right shoulder button held: enabled) or
the keyboard (w/s, a/d, r/f; space held: enabled) and posts it at 25 Hz.

Figures added here to the station's (:meth:`StationPage.figures`): ``status_age_ms`` (the
newest status's age on arrival, station clock; None before any), ``image_received_age_ms``
(the same for the newest JPEG), ``stale_after_s``, ``overlay`` (``{"eyes": [...]}``, each eye's
:class:`~stereotrack.remote.target_overlay.EyeOverlay` from the newest state; None without a
rig or a state).
"""

from __future__ import annotations

import errno
import json
import logging
import re
import sys
import threading
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from importlib import resources
from typing import Any

import numpy as np

from stereotrack.errors import InvalidInputError, StereotrackError
from stereotrack.json_figures import finite
from stereotrack.remote.page_guard import PageGuard
from stereotrack.remote.page_video import MAX_VIDEO_POST, VIDEO_POSTS, video_post

__all__ = ["STALE_AFTER_S", "StationPage", "rig_of"]

log = logging.getLogger(__name__)

_MAX_POST = 4096
STALE_AFTER_S = 1.0
"""News older than this is stale on the page (the station's alert says the link is down then)."""
_SCRIPT = re.compile(r"/([a-z_]+\.js)")


class _Poses:
    """Link origins of both robots (own Pinocchio data: the HTTP threads' own)."""

    def __init__(self, cell: Any) -> None:
        from stereotrack.view.link_poses import LinkPoser

        self._lock = threading.Lock()
        self._posers = {"follower": LinkPoser(cell.follower_robot()),
                        "leader": LinkPoser(cell.leader_robot())}

    def points(self, name: str, q: Any) -> list[list[float]]:
        poser = self._posers[name]
        with self._lock:
            poses = poser.poses(np.asarray(q, dtype=float))
        return [[round(float(v), 4) for v in poses[link].p_world_m] for link in poser.links
                if link in poses]


class _PageServer(ThreadingHTTPServer):
    """The page's HTTP server: a browser that leaves mid-answer (a closed tab, a reload) is a
    line in the debug log, not a traceback; any other failure of a request one line."""

    daemon_threads = True

    def handle_error(self, request: Any, client_address: Any) -> None:
        exc = sys.exc_info()[1]
        if isinstance(exc, ConnectionError):  # BrokenPipe, ConnectionReset, ConnectionAborted
            log.debug("page: %s:%d left mid-answer (%s)", *client_address[:2],
                      type(exc).__name__)
        else:
            log.error("page: a request from %s:%d failed: %s: %s", *client_address[:2],
                      type(exc).__name__, exc)


class StationPage:
    """Args: station: the :class:`~stereotrack.remote.station.Station`; page_input: its
    :class:`~stereotrack.remote.page_input.PageInput`; cell: the cell file (robots to draw);
    port: on 127.0.0.1 (0: any free port, see ``url``); token: the run's page token (None: a
    fresh one, see :class:`~stereotrack.remote.page_guard.PageGuard`); rig: the camera rig
    (:class:`~stereotrack.video.rig.CameraRig`; None: no target overlay)."""

    def __init__(self, station: Any, page_input: Any, cell: Any, port: int = 8090,
                 token: str | None = None, rig: Any = None) -> None:
        from stereotrack.remote.target_overlay import TargetOverlay

        self.station = station
        self.page_input = page_input
        self.poses = _Poses(cell)
        self.overlay = None if rig is None else TargetOverlay(cell.follower_robot(), rig)
        files = resources.files("stereotrack.remote")
        self.html = files.joinpath("station.html").read_bytes()
        self.scripts = {f.name: f.read_bytes() for f in files.iterdir()
                        if _SCRIPT.fullmatch("/" + f.name)}
        page = self

        class Handler(BaseHTTPRequestHandler):
            def log_message(self, fmt: str, *args: Any) -> None:
                log.debug("page: " + fmt, *args)

            def _send(self, code: int, body: bytes, ctype: str) -> None:
                self.send_response(code)
                self.send_header("Content-Type", ctype)
                self.send_header("Cache-Control", "no-store")
                self.send_header("X-Frame-Options", "DENY")
                self.send_header("Referrer-Policy", "no-referrer")
                self.send_header("X-Content-Type-Options", "nosniff")
                self.send_header("Content-Length", str(len(body)))
                self.end_headers()
                self.wfile.write(body)

            def _allowed(self) -> bool:
                reason = page.guard.check(self.command, self.path, self.headers)
                if reason is not None:
                    self._send(403, f"refused: {reason}".encode(), "text/plain")
                return reason is None

            def do_GET(self) -> None:  # noqa: N802 (the standard library's name)
                if not self._allowed():
                    return
                path = self.path.split("?")[0]
                if path == "/":
                    self._send(200, page.html, "text/html; charset=utf-8")
                elif path == "/figures.json":
                    body = json.dumps(page.figures(), allow_nan=False, default=float).encode()
                    self._send(200, body, "application/json")
                elif _SCRIPT.fullmatch(path) and path[1:] in page.scripts:
                    self._send(200, page.scripts[path[1:]], "text/javascript; charset=utf-8")
                elif path == "/image.jpg":
                    jpeg = page.station.jpeg
                    if jpeg is None:
                        self._send(204, b"", "image/jpeg")
                    else:
                        self._send(200, jpeg, "image/jpeg")
                else:
                    self._send(404, b"not found", "text/plain")

            def do_POST(self) -> None:  # noqa: N802
                if not self._allowed():
                    return
                path = self.path.split("?")[0]
                if path in VIDEO_POSTS:
                    n = int(self.headers.get("Content-Length") or 0)
                    if not 0 < n <= MAX_VIDEO_POST:
                        self._send(400, b"bad length", "text/plain")
                        return
                    self._send(*video_post(page.station, path, self.rfile.read(n)))
                    return
                if path != "/input":
                    self._send(404, b"not found", "text/plain")
                    return
                n = int(self.headers.get("Content-Length") or 0)
                if not 0 < n <= _MAX_POST:
                    self._send(400, b"bad length", "text/plain")
                    return
                try:
                    page.page_input.post(json.loads(self.rfile.read(n)))
                except (ValueError, InvalidInputError) as exc:
                    self._send(400, str(exc).encode(), "text/plain")
                    return
                self._send(204, b"", "text/plain")

        try:
            self.server = _PageServer(("127.0.0.1", port), Handler)
        except OSError as exc:
            if exc.errno == errno.EADDRINUSE:
                raise StereotrackError(f"port {port} is in use; choose another with --port"
                                       ) from None
            raise StereotrackError(f"cannot serve the page on 127.0.0.1:{port}: {exc}"
                                   ) from None
        self.guard = PageGuard(self.server.server_address[1], token)
        self.url = self.guard.url
        self._thread: threading.Thread | None = None

    def figures(self) -> dict[str, Any]:
        f = self.station.figures()
        st = self.station.state
        scene = None
        if st is not None:
            scene = {"follower": self.poses.points("follower", st.q_follower_rad),
                     "leader": self.poses.points("leader", st.q_leader_rad),
                     "target": None if st.p_target_world_m is None
                     else list(st.p_target_world_m)}
        last = self.station.images[-1] if self.station.images else None
        now = self.station.now()
        t_status = self.station.t_status_s
        overlay = None
        if self.overlay is not None and st is not None:
            eyes = self.overlay.overlays(st.q_follower_rad, st.p_target_world_m)
            overlay = {"eyes": [e.to_dict() for e in eyes]}
        f.update(scene=scene, image_seq=None if last is None else last.seq,
                 status_age_ms=None if t_status is None else 1e3 * (now - t_status),
                 image_received_age_ms=None if last is None
                 else 1e3 * (now - last.t_receive_s),
                 stale_after_s=STALE_AFTER_S, overlay=overlay,
                 page_input={"posts": self.page_input.posts, "refused": self.page_input.refused},
                 page_refused=sum(self.guard.refused.values()))
        return finite(f)

    def start(self) -> StationPage:
        self._thread = threading.Thread(target=self.server.serve_forever, name="station-page",
                                        daemon=True)
        self._thread.start()
        return self

    def close(self) -> None:
        self.server.shutdown()
        self.server.server_close()

    def __enter__(self) -> StationPage:
        return self.start()

    def __exit__(self, *exc: object) -> None:
        self.close()


def rig_of(cell: Any) -> Any:
    """The cell's camera rig (:meth:`stereotrack.video.rig.CameraRig.from_cell`) for the
    overlays; None where this installation has no rig module yet (no overlays then)."""
    try:
        from stereotrack.video.rig import CameraRig
    except ImportError:
        log.info("page: no camera rig (stereotrack.video.rig): no target overlay")
        return None
    return CameraRig.from_cell(cell)
