"""``stereotrack station --connect ENDPOINT``: the station on the operator's machine, its page
in the browser, until SIGINT/SIGTERM or ``duration_s``.

    Zenoh session (connects to the cell's endpoint) -> Station (set-points at 50 Hz from the
    page's input; status, state, image in) -> StationPage on http://127.0.0.1:PORT/
"""

from __future__ import annotations

import logging
import threading
import time
from typing import Any

__all__ = ["NewsLog", "serve_station"]

log = logging.getLogger(__name__)


class NewsLog:
    """What the station's log says of the cell's alerts: each change of alert once; a silence
    of the cell (no status for longer than ``silent_s``) once when it starts and once when the
    news comes back, with the gap's length (the page shows the silence growing, the log does
    not repeat it)."""

    def __init__(self, silent_s: float = 1.0) -> None:
        self.silent_s = silent_s
        self._last: str | None = None
        self._said = False
        self._gap_from_s: float | None = None

    def update(self, now_s: float, t_status_s: float | None, alert: str | None) -> list[str]:
        """The lines to log now (``t_status_s``: the last status's arrival, station clock)."""
        lines = []
        if t_status_s is not None and now_s - t_status_s > self.silent_s:
            if self._gap_from_s is None:
                self._gap_from_s = t_status_s
                lines.append(f"no news from the cell for {now_s - t_status_s:.1f} s: the link "
                             f"is down?")
            return lines
        if self._gap_from_s is not None and t_status_s is not None:
            lines.append(f"news from the cell again after a gap of "
                         f"{t_status_s - self._gap_from_s:.1f} s")
            self._gap_from_s = None
            self._said = False
        if not self._said or alert != self._last:
            lines.append(alert or "the cell follows")
            self._last, self._said = alert, True
        return lines


def serve_station(cell: Any, endpoint: str, *, port: int = 8090, open_browser: bool = True,
                  duration_s: float | None = None, on_ready: Any = None,
                  security: Any = None) -> dict[str, Any]:
    """Module docstring; ``security``: the station's keys and rules
    (:class:`~stereotrack.remote.link_security.LinkSecurity`; None: plain, ``--insecure``);
    ``on_ready(url)`` once the page is served. Returns the last figures."""
    from stereotrack.remote.page import StationPage, rig_of
    from stereotrack.remote.page_input import PageInput
    from stereotrack.remote.session import open_session
    from stereotrack.remote.station import Station
    from stereotrack.stopping import on_stop

    page_input = PageInput(cell.operator.max_speed_m_s)
    if security is None:
        log.warning("link: --insecure: the cell is not authenticated and the link not "
                    "encrypted")
    session = open_session(connect=(endpoint,), security=security)
    stop = threading.Event()
    try:
        with Station(session, cell.name, page_input.command) as station, \
                StationPage(station, page_input, cell, port, rig=rig_of(cell)) as page, \
                on_stop(stop.set):
            print(f"stereotrack station: {page.url} (cell {cell.name} at {endpoint})",
                  flush=True)
            if open_browser:
                import webbrowser

                webbrowser.open(page.url)
            if on_ready is not None:
                on_ready(page.url)
            t0 = time.perf_counter()
            news = NewsLog()
            while not stop.wait(0.2):
                for line in news.update(station.now(), station.t_status_s, station.alert()):
                    log.warning("station: %s", line)
                if duration_s is not None and time.perf_counter() - t0 >= duration_s:
                    break
            return page.figures()
    finally:
        session.close()
