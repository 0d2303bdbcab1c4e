"""The station page served for real (StationPage over a Station without Zenoh) in headless
Chromium, its video a test pattern: for the page's tests and its screenshots.

The video stands in for ``/station_video.js``'s contract (``window.stereotrackVideo.start(
video, {token, onStats})``: plays into the <video>, both eyes side by side in one frame) with a
canvas ``captureStream()`` of a pattern drawn at 30 fps: by default the left eye white in its
top half, the right eye white in its left half, black elsewhere (so each display mode has its
own picture: the anaglyph is white top-left, red top-right, cyan bottom-left, black
bottom-right), or given pictures (data: URLs, one per eye). The stand-in is installed before
the page's scripts run and ignores a real station_video.js's assignment.
"""

from __future__ import annotations

import json
import threading
import time
from contextlib import contextmanager

import numpy as np

CELL = "paper-lab"

VIDEO_STUB = """
(() => {
  const cfg = Object.assign({eyes: 2, w: 640, h: 480, fps: 30, images: null, latency_ms: 42},
                            window.__patternConfig || {});
  window.__pattern = {running: true, frames: 0, started: false};
  const pictures = (cfg.images || []).map((src) => {
    const i = new Image(); i.src = src; return i;
  });
  const stub = {start(video, opts) {
    window.__pattern.started = true;
    window.__pattern.token = opts.token;
    const c = document.createElement("canvas");
    c.width = cfg.eyes * cfg.w; c.height = cfg.h;
    const g = c.getContext("2d");
    const draw = () => {
      if (!window.__pattern.running) return;
      const n = ++window.__pattern.frames;
      g.fillStyle = "#000"; g.fillRect(0, 0, c.width, c.height);
      if (pictures.length) {
        pictures.forEach((p, i) => { if (p.complete) g.drawImage(p, i * cfg.w, 0, cfg.w, cfg.h); });
      } else {
        g.fillStyle = "#fff"; g.fillRect(0, 0, cfg.w, cfg.h / 2);
        if (cfg.eyes === 2) g.fillRect(cfg.w, 0, cfg.w / 2, cfg.h);
      }
      g.fillStyle = "#808080"; g.fillRect((4 * n) % c.width, cfg.h - 4, 4, 4);  // a new frame
    };
    setInterval(draw, 1000 / cfg.fps);
    draw();
    video.srcObject = c.captureStream();
    video.play();
    setInterval(() => opts.onStats({fps: cfg.fps, latency_ms: cfg.latency_ms,
                                    size_px: [c.width, c.height], eyes: cfg.eyes,
                                    stale: !window.__pattern.running}), 250);
  }};
  Object.defineProperty(window, "stereotrackVideo", {get: () => cfg.eyes ? stub : undefined,
                                                      set: () => {}});
})();
"""


class _Pub:
    def __init__(self, key, sent):
        self.key, self.sent = key, sent

    def put(self, payload):
        self.sent.append((self.key, bytes(payload)))

    def undeclare(self):
        pass


class FakeSession:
    """Records what the station publishes; no subscriber is called (the harness hands the
    cell's messages to the station's receive)."""

    def __init__(self):
        self.sent = []

    def declare_publisher(self, key, **_):
        return _Pub(key, self.sent)

    def declare_subscriber(self, key, callback):
        return _Pub(key, [])


class News:
    """The cell's status and state (and, with ``jpeg``, its image) to the station, 10 a second,
    while ``on`` is set; ``p_target_world_m`` and the joints as the test sets them."""

    def __init__(self, station, cell, jpeg=None):
        self.station, self.cell, self.jpeg = station, cell, jpeg
        self.on = threading.Event()
        self.on.set()
        self.q_follower_rad = np.radians(cell.follower.start_deg)
        self.p_target_world_m = (2.9, 0.0, 1.4)
        self.pointing_error_deg = 0.021
        self.seq = 1000
        self._done = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)

    def send(self):
        from stereotrack.remote.codec import (
            CellState,
            CellStatus,
            ImageFrame,
            LinkQuality,
            encode,
        )

        st, now = self.station, self.station.now()
        self.seq += 1
        st.receive("status", encode(CellStatus(
            CELL, self.seq, now - 0.15, "following", None, self.pointing_error_deg, 3, (),
            None, None, 1, LinkQuality(0.15, 0.0, 0.15, 10.0, 0.03))))
        st.receive("state", encode(CellState(
            CELL, self.seq, now - 0.15, tuple(self.q_follower_rad),
            tuple(np.radians(self.cell.leader.start_deg)), self.p_target_world_m)))
        if self.jpeg is not None:
            st.receive("image", encode(ImageFrame(CELL, self.seq, now - 0.15, now - 0.2,
                                                  160, 120, self.jpeg)))

    def _run(self):
        while not self._done.wait(0.1):
            if self.on.is_set():
                self.send()

    def __enter__(self):
        self.send()
        self._thread.start()
        return self

    def __exit__(self, *exc):
        self._done.set()
        self._thread.join()


@contextmanager
def served_page(rig=None, eyes=2, width_px=640, height_px=480, images=None, jpeg=None,
                viewport=(1400, 820), mode=None):
    """(page, news, browser): the page open in headless Chromium, its video the pattern
    (``eyes`` 0: no video, the page shows the cell's JPEG), the news flowing. ``mode``: the
    display mode stored before the page loads (None: whatever it keeps)."""
    from stereotrack.cell import load_cell_file
    from stereotrack.remote.page import StationPage
    from stereotrack.remote.page_input import PageInput
    from stereotrack.remote.station import Station
    from stereotrack.view.browser import HeadlessChromium

    cell = load_cell_file(None)
    page_input = PageInput(cell.operator.max_speed_m_s)
    config = {"eyes": eyes, "w": width_px, "h": height_px, "images": images}
    with Station(FakeSession(), CELL, page_input.command) as station, \
            StationPage(station, page_input, cell, port=0, rig=rig) as page, \
            News(station, cell, jpeg) as news, HeadlessChromium(*viewport) as browser:
        setup = f"window.__patternConfig = {json.dumps(config)};"
        if mode is not None:
            setup += f"localStorage.setItem('stereotrack.station.display_mode', '{mode}');"
        browser.command("Page.addScriptToEvaluateOnNewDocument", {"source": setup})
        browser.command("Page.addScriptToEvaluateOnNewDocument", {"source": VIDEO_STUB})
        browser.open(page.url)
        browser.wait_for("window.stationPicture && window.stationPicture.state.drawn > 2", 60)
        yield page, news, browser


def picture_state(browser) -> dict:
    """The page's picture state (mode, eyes, frames presented and drawn, stale and why)."""
    return browser.evaluate("(() => { const s = window.stationPicture.state; return {mode: "
                            "s.mode, eyes: s.eyes, source: s.source, presented: s.presented, "
                            "drawn: s.drawn, stale: s.stale, reasons: s.reasons}; })()")


def canvas_pixels(browser, canvas_id: str) -> np.ndarray:
    """A canvas's pixels (H, W, 4) uint8, read back in the page."""
    doc = browser.evaluate(f"""(() => {{ const c = document.getElementById("{canvas_id}");
        const d = c.getContext("2d").getImageData(0, 0, c.width, c.height).data;
        let s = ""; for (let i = 0; i < d.length; i += 8192) s += String.fromCharCode.apply(
        null, d.subarray(i, i + 8192)); return {{w: c.width, h: c.height, b: btoa(s)}}; }})()""")
    import base64

    raw = np.frombuffer(base64.b64decode(doc["b"]), dtype=np.uint8)
    return raw.reshape(doc["h"], doc["w"], 4)


def wait_frames(browser, n: int = 3, timeout_s: float = 30.0) -> None:
    """Until the page has drawn n more frames."""
    d0 = browser.evaluate("window.stationPicture.state.drawn")
    browser.wait_for(f"window.stationPicture.state.drawn >= {d0 + n}", timeout_s)


def until(pred, timeout_s: float = 30.0) -> bool:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if pred():
            return True
        time.sleep(0.05)
    return False
