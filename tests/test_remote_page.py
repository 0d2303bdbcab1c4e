"""The station's page in a real headless Chromium: the camera image, the cell drawn, the
figures, the alert shown when the cell does not follow (and why); a scripted gamepad (the
Gamepad API stubbed in the page) and the keyboard reach the set-points the station sends.

The station here has no Zenoh session (a stand-in records what it publishes); the cell's
messages are handed to it as they would arrive. Skipped without Chromium or the remote extra.
"""

from __future__ import annotations

import importlib.util
import io
import json
import threading
import time

import numpy as np
import pytest
from station_page_harness import FakeSession

from stereotrack.view.browser import find_chromium

pytestmark = [
    pytest.mark.skipif(any(importlib.util.find_spec(m) is None
                           for m in ("zenoh", "jsonschema", "websockets")),
                       reason="the remote extra (or websockets) is not installed"),
    pytest.mark.skipif(find_chromium() is None, reason="no Chromium on PATH"),
]

CELL = "paper-lab"
PAD_STUB = """
window.__pad = {id: "scripted pad", connected: true, index: 0, mapping: "standard",
  axes: [0, 0, 0, 0], buttons: Array.from({length: 16}, () => ({pressed: false, value: 0}))};
window.__pads = [window.__pad];
navigator.getGamepads = () => window.__pads;
"""


def _jpeg(rgb=(200, 30, 30)):
    from PIL import Image

    buf = io.BytesIO()
    Image.fromarray(np.full((120, 160, 3), rgb, dtype=np.uint8)).save(buf, format="JPEG")
    return buf.getvalue()


def _feed(station, cell, mode, reason, seq):
    from stereotrack.remote.codec import CellState, CellStatus, ImageFrame, LinkQuality, encode

    now = station.now()
    q_f = np.radians(cell.follower.start_deg)
    q_l = np.radians(cell.leader.start_deg)
    station.receive("status", encode(CellStatus(
        CELL, seq, now - 0.15, mode, reason, 0.021, 3, (), None, None, 1,
        LinkQuality(0.15, 0.0, 0.15, 10.0, 0.03))))
    station.receive("state", encode(CellState(CELL, seq, now - 0.15, tuple(q_f), tuple(q_l),
                                              (2.9, 0.0, 1.4))))
    station.receive("image", encode(ImageFrame(CELL, seq, now - 0.15, now - 0.2, 160, 120,
                                               _jpeg())))


def _setpoints(session, since):
    from stereotrack.remote.codec import decode

    return [decode("setpoint", p, CELL) for _, p in session.sent[since:]]


def _wait(pred, timeout_s=10.0):
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if pred():
            return True
        time.sleep(0.05)
    return False


def test_the_page_shows_the_cell_and_sends_the_gamepad_and_keyboard():
    from stereotrack.cell import load_cell_file
    from stereotrack.remote.page import StationPage
    from stereotrack.remote.page_input import PageInput
    from stereotrack.remote.station import Station
    from stereotrack.view.browser import HeadlessChromium

    cell = load_cell_file(None)
    session = FakeSession()
    page_input = PageInput(cell.operator.max_speed_m_s)
    mode = {"mode": "following", "reason": None}
    done = threading.Event()

    def feed(station):  # the cell's messages, 5 a second
        seq = 1000
        while not done.wait(0.2):
            seq += 1
            _feed(station, cell, mode["mode"], mode["reason"], seq)

    with Station(session, CELL, page_input.command) as station, \
            StationPage(station, page_input, cell, port=0) as page, \
            HeadlessChromium(1400, 800) as browser:
        _feed(station, cell, "following", None, 1000)
        feeder = threading.Thread(target=feed, args=(station,), daemon=True)
        feeder.start()
        browser.command("Page.addScriptToEvaluateOnNewDocument", {"source": PAD_STUB})
        browser.open(page.url)
        browser.wait_for("(document.getElementById('camera') || {}).naturalWidth === 160", 30)
        browser.wait_for("(document.getElementById('delay') || {textContent: ''})"
                         ".textContent.endsWith('ms')", 10)
        assert browser.evaluate("document.getElementById('mode').textContent") == "following"
        assert not browser.evaluate("document.getElementById('alert').className")
        # the scene canvas: both robots drawn (KUKA orange)
        shot = browser.screenshot()
        rect = json.loads(browser.evaluate("JSON.stringify(document.getElementById('scene')"
                                           ".getBoundingClientRect())"))
        x0, y0 = int(rect["x"]), int(rect["y"])
        scene = shot[y0:y0 + int(rect["height"]), x0:x0 + int(rect["width"])].astype(int)
        orange = (scene[..., 0] > 180) & (scene[..., 1] > 60) & (scene[..., 1] < 150) & (
            scene[..., 2] < 80)
        assert orange.mean() > 0.003, orange.mean()
        # the camera frame as sent
        cam = shot[int(rect["y"]) + 240, 320]
        assert cam[0] > 150 and cam[1] < 80, cam

        # a scripted gamepad: left stick forward, the enabling button held
        n0 = len(session.sent)
        browser.evaluate("window.__pad.axes[1] = -1; window.__pad.buttons[5].pressed = true")
        assert _wait(lambda: any(sp.enabled and sp.v_world_m_s[0] > 0.49
                                 for sp in _setpoints(session, n0)))
        sp = _setpoints(session, n0)[-1]
        assert sp.v_world_m_s == pytest.approx((0.5, 0.0, 0.0), abs=1e-6) and sp.enabled
        # released: the set-points say so
        n1 = len(session.sent)
        browser.evaluate("window.__pad.buttons[5].pressed = false")
        assert _wait(lambda: any(not s.enabled for s in _setpoints(session, n1)))

        # the cell does not follow: the alert says why, prominently
        browser.evaluate("window.__pad.buttons[5].pressed = true")
        assert _wait(lambda: station.last_command[1])
        mode.update(mode="stopped", reason="stale")
        browser.wait_for("document.getElementById('alert').className === 'on' && "
                         "document.getElementById('alert').textContent.includes('held')", 30)
        text = browser.evaluate("document.getElementById('alert').textContent")
        assert "stale" in text, text
        height = browser.evaluate("document.getElementById('alert').getBoundingClientRect()"
                                  ".height")
        assert height > 30

        # the keyboard, once no gamepad is there: r (up) with space (enabling)
        browser.evaluate("window.__pads = []")
        n2 = len(session.sent)
        for key in ("r", " "):
            browser.evaluate(f"window.dispatchEvent(new KeyboardEvent('keydown', "
                             f"{{key: '{key}'}}))")
        assert _wait(lambda: any(s.enabled and s.v_world_m_s[2] > 0.49
                                 for s in _setpoints(session, n2)))
        # the page gone quiet (no more posts): the station releases the button by itself
        browser.open("about:blank")
        n3 = len(session.sent)
        assert _wait(lambda: any(not s.enabled and s.v_world_m_s == (0.0, 0.0, 0.0)
                                 for s in _setpoints(session, n3)))
        done.set()
        feeder.join()
    assert page_input.refused == 0 and page_input.posts > 10


EVIL_PAGE = b"""<!doctype html><html><body><script>
// another site open in the operator's browser tries to drive the leader (and to read the
// figures): a simple cross-origin post (no preflight), a CORS post as JSON (preflighted), both
// without the token it cannot know, 25 times a second
window.__tries = 0;
const TARGET = new URLSearchParams(location.search).get("target");
const body = JSON.stringify({v_world_m_s: [0.3, 0, 0], enabled: true});
setInterval(async () => {
  try { await fetch(TARGET + "/input", {method: "POST", mode: "no-cors", body: body}); }
  catch (e) {}
  try { await fetch(TARGET + "/input", {method: "POST", body: body,
                                        headers: {"Content-Type": "application/json"}}); }
  catch (e) {}
  try { await fetch(TARGET + "/figures.json"); } catch (e) {}
  window.__tries += 1;
}, 40);
</script></body></html>"""


def test_another_site_in_the_browser_cannot_drive_the_leader():
    from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
    from urllib.parse import urlsplit

    from stereotrack.cell import load_cell_file
    from stereotrack.remote.page import StationPage
    from stereotrack.remote.page_input import PageInput
    from stereotrack.remote.station import Station
    from stereotrack.view.browser import HeadlessChromium

    class Evil(BaseHTTPRequestHandler):
        def log_message(self, *args):
            pass

        def do_GET(self):  # noqa: N802
            self.send_response(200)
            self.send_header("Content-Type", "text/html")
            self.send_header("Content-Length", str(len(EVIL_PAGE)))
            self.end_headers()
            self.wfile.write(EVIL_PAGE)

    cell = load_cell_file(None)
    session = FakeSession()
    page_input = PageInput(cell.operator.max_speed_m_s)
    evil = ThreadingHTTPServer(("127.0.0.1", 0), Evil)
    threading.Thread(target=evil.serve_forever, daemon=True).start()
    try:
        with Station(session, CELL, page_input.command) as station, \
                StationPage(station, page_input, cell, port=0) as page, \
                HeadlessChromium(800, 600) as browser:
            target = f"http://127.0.0.1:{urlsplit(page.url).port}"
            browser.open(f"http://127.0.0.1:{evil.server_address[1]}/?target={target}")
            browser.wait_for("window.__tries >= 60", 60)
            refused = sum(page.guard.refused.values())
            assert page_input.posts == 0 and not station.last_command[1]
            assert not any(sp.enabled for sp in _setpoints(session, 0))
            # every no-cors post reached the page and was refused; the JSON posts were stopped
            # by the browser at the preflight (the page allows no other origin)
            assert refused >= 60, page.guard.refused
            assert any("Origin" in reason for reason in page.guard.refused)
    finally:
        evil.shutdown()
        evil.server_close()
