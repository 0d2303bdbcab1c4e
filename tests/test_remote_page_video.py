"""The station page's live picture in a real headless Chromium (stereotrack.remote.page,
station_picture.js): each display mode draws the eyes it should (read back from the canvas),
a mono stream its one picture in every mode, the choice kept over a reload; the target and
the view centre drawn at each eye's projected pixel; the STALE mark on the picture and the
figures when news stops, gone when it returns (the video's and the JPEG's).

The video is the harness's test pattern (tests/station_page_harness.py) standing in for
station_video.js; the rig a stand-in (tests/rig_stand_in.py). Skipped without Chromium or the
remote extra.
"""

from __future__ import annotations

import importlib.util
import io

import numpy as np
import pytest
from rig_stand_in import stand_in_rig
from station_page_harness import canvas_pixels, picture_state, served_page, wait_frames

from stereotrack.view.browser import find_chromium

pytestmark = [
    pytest.mark.skipif(any(importlib.util.find_spec(m) is None
                           for m in ("zenoh", "jsonschema", "websockets")),
                       reason="the remote extra (or websockets) is not installed"),
    pytest.mark.skipif(find_chromium() is None, reason="no Chromium on PATH"),
]

W, H = 640, 480
WHITE, BLACK, RED, CYAN = (255, 255, 255), (0, 0, 0), (255, 0, 0), (0, 255, 255)
# the pattern's quadrants (top-left, top-right, bottom-left, bottom-right) in each mode:
# the left eye white on top, the right eye white on the left
EXPECTED = {
    "left": (WHITE, WHITE, BLACK, BLACK),
    "right": (WHITE, BLACK, WHITE, BLACK),
    "anaglyph": (WHITE, RED, CYAN, BLACK),  # red: the left eye's; green and blue: the right's
}


def _quadrants(px: np.ndarray, x0: int = 0, w: int = W) -> list[tuple[int, ...]]:
    return [tuple(int(c) for c in px[y, x0 + x, :3])
            for y, x in ((H // 4, w // 4), (H // 4, 3 * w // 4), (3 * H // 4, w // 4),
                         (3 * H // 4, 3 * w // 4))]


def _press(browser, key: str) -> None:
    browser.evaluate(f"window.dispatchEvent(new KeyboardEvent('keydown', {{key: '{key}'}}))")


def _close(got, want, tol=40):
    return all(abs(int(a) - int(b)) <= tol for a, b in zip(got, want, strict=True))


def test_each_display_mode_draws_its_eyes_and_the_choice_is_kept():
    with served_page(rig=stand_in_rig()) as (page, news, browser):  # a fresh profile: sbs
        px = canvas_pixels(browser, "picture")
        assert px.shape == (H, 2 * W, 4)  # both eyes side by side, the left on the left
        assert all(_close(g, w) for g, w in zip(_quadrants(px), EXPECTED["left"], strict=True))
        assert all(_close(g, w) for g, w in zip(_quadrants(px, W), EXPECTED["right"],
                                                strict=True))
        for key, mode in (("2", "anaglyph"), ("3", "left"), ("4", "right")):
            _press(browser, key)
            browser.wait_for(f"window.stationPicture.state.mode === '{mode}'", 10)
            wait_frames(browser)
            px = canvas_pixels(browser, "picture")
            assert px.shape == (H, W, 4), mode
            got = _quadrants(px)
            assert all(_close(g, w) for g, w in zip(got, EXPECTED[mode], strict=True)), (
                mode, got)
            pressed = browser.evaluate("document.querySelector('#modes button.on')"
                                       ".dataset.mode")
            assert pressed == mode
        # the buttons too; and the choice survives a reload
        browser.evaluate("document.querySelector('#modes button[data-mode=anaglyph]').click()")
        browser.wait_for("window.stationPicture.state.mode === 'anaglyph'", 10)
        browser.evaluate("window.__before_reload = true")
        browser.open(page.url)
        browser.wait_for("!window.__before_reload && window.stationPicture && "
                         "window.stationPicture.state.drawn > 2", 60)
        assert picture_state(browser)["mode"] == "anaglyph"
        # stereo once the stream's stats say two eyes (a loaded machine: a while after drawing)
        browser.wait_for("getComputedStyle(document.getElementById('mono')).display === 'none'",
                         30)
        # the picture is the page's main element: wider than everything else on it
        width = browser.evaluate("document.getElementById('picture').getBoundingClientRect()"
                                 ".width")
        assert width > 0.55 * 1400


def test_a_mono_stream_shows_its_one_picture_in_every_mode():
    with served_page(rig=stand_in_rig(n_eyes=1), eyes=1) as (page, news, browser):
        for key in "1234":
            _press(browser, key)
            wait_frames(browser)
            px = canvas_pixels(browser, "picture")
            assert px.shape == (H, W, 4)
            assert all(_close(g, w) for g, w in zip(_quadrants(px), EXPECTED["left"],
                                                    strict=True)), key
        assert picture_state(browser)["eyes"] == 1
        assert browser.evaluate("getComputedStyle(document.getElementById('mono')).display"
                                " !== 'none'")


def _target_ahead(cell, side_m: float, up_m: float):
    follower = cell.follower_robot()
    q = np.radians(cell.follower.start_deg)
    x, R = follower.camera_pose(q)
    return tuple(float(v) for v in x + 2.0 * R[:, 2] + side_m * R[:, 0] + up_m * R[:, 1])


def _mark_at(marks: np.ndarray, x: float, y: float, r: float, colour, tol=60) -> float:
    """The share of points on a circle of radius r about (x, y) that carry the colour."""
    hits = 0
    angles = np.linspace(0, 2 * np.pi, 48, endpoint=False)
    for a in angles:
        u, v = int(round(x + r * np.cos(a))), int(round(y + r * np.sin(a)))
        hits += any(marks[v + dv, u + du, 3] > 128 and _close(marks[v + dv, u + du, :3],
                                                               colour, tol)
                    for dv in (-1, 0, 1) for du in (-1, 0, 1))
    return hits / len(angles)


def test_the_target_and_the_view_centres_are_drawn_at_each_eyes_pixel():
    from stereotrack.cell import load_cell_file
    from stereotrack.remote.target_overlay import TargetOverlay

    cell = load_cell_file(None)
    rig = stand_in_rig(baseline_m=0.3)
    with served_page(rig=rig, mode="sbs") as (page, news, browser):
        news.p_target_world_m = _target_ahead(cell, 0.25, -0.15)
        eyes = TargetOverlay(cell.follower_robot(), rig).overlays(news.q_follower_rad,
                                                                  news.p_target_world_m)
        browser.wait_for("(() => { const f = window.stationPicture.state.figures; return f && "
                         f"f.overlay && f.overlay.eyes[0].target_px[0] === "
                         f"{eyes[0].target_px[0]}; }})()", 10)
        wait_frames(browser)
        marks = canvas_pixels(browser, "marks")
        k = marks.shape[1] / (2 * W)  # display pixels per picture pixel
        for i, e in enumerate(eyes):
            x0 = i * W * k
            tx, ty = x0 + k * (e.target_px[0] + 0.5), k * (e.target_px[1] + 0.5)
            assert _mark_at(marks, tx, ty, 11, (255, 48, 48)) > 0.7, i
            assert _mark_at(marks, tx + 40, ty, 11, (255, 48, 48)) < 0.1  # not elsewhere
            cx, cy = x0 + k * (e.centre_px[0] + 0.5), k * (e.centre_px[1] + 0.5)
            assert _close(marks[int(cy), int(cx + 12), :3], (64, 255, 64)), i
        # stereo: the target sits apart in the two eyes by the disparity
        assert eyes[0].target_px[0] - eyes[1].target_px[0] > 20
        # in the anaglyph both marks in one picture: the left eye's red, the right eye's cyan
        browser.evaluate("window.stationPicture.setMode('anaglyph')")
        wait_frames(browser)
        marks = canvas_pixels(browser, "marks")
        k = marks.shape[1] / W
        for e, colour in zip(eyes, ((255, 32, 32), CYAN), strict=True):
            tx, ty = k * (e.target_px[0] + 0.5), k * (e.target_px[1] + 0.5)
            assert _mark_at(marks, tx, ty, 11, colour) > 0.5, colour
        hud = browser.evaluate("document.getElementById('hud').textContent")
        assert "30.0 fps" in hud and "latency 42 ms" in hud and "pointing error 0.021" in hud


def _stale(browser) -> dict:
    return browser.evaluate("""(() => ({
        mark: document.getElementById("stage").dataset.stale,
        banner: getComputedStyle(document.getElementById("stale")).display,
        dimmed: getComputedStyle(document.getElementById("picture")).filter,
        why: document.getElementById("stale_why").textContent,
        figures: document.getElementById("figures").className,
        age: document.getElementById("news_age").textContent}))()""")


def test_the_picture_and_the_figures_go_stale_at_once_and_come_back():
    with served_page(rig=stand_in_rig()) as (page, news, browser):
        browser.wait_for("document.getElementById('stage').dataset.stale === '0'", 20)
        fresh = _stale(browser)
        assert fresh["banner"] == "none" and fresh["dimmed"] == "none"
        assert "stale" not in fresh["figures"]
        # the link goes: no status, no state, no frame
        news.on.clear()
        browser.evaluate("window.__pattern.running = false")
        # both reasons (the news and the picture age apart: whichever passes its limit first)
        browser.wait_for("document.getElementById('stage').dataset.stale === '1' && "
                         "document.getElementById('stale_why').textContent.includes('cell') && "
                         "document.getElementById('stale_why').textContent"
                         ".includes('no new picture')", 20)
        gone = _stale(browser)
        assert gone["banner"] == "block" and "brightness" in gone["dimmed"]
        assert "stale" in gone["figures"]
        assert "no news from the cell for" in gone["why"] and "no new picture" in gone["why"]
        assert float(gone["age"].split()[0]) >= 1.0
        shot = browser.screenshot()
        rect = browser.evaluate("JSON.parse(JSON.stringify(document.getElementById('stale')"
                                ".querySelector('b').getBoundingClientRect()))")
        banner = shot[int(rect["y"]) + 4, int(rect["x"]) + 4].astype(int)
        assert banner[0] > 150 and banner[2] < 120, banner  # the orange banner, on screen
        # news again: the mark goes
        news.on.set()
        browser.evaluate("window.__pattern.running = true")
        browser.wait_for("document.getElementById('stage').dataset.stale === '0'", 20)
        back = _stale(browser)
        assert back["banner"] == "none" and "stale" not in back["figures"]


def test_the_cells_jpeg_goes_stale_too():
    from PIL import Image

    buf = io.BytesIO()
    Image.fromarray(np.full((120, 160, 3), (200, 30, 30), dtype=np.uint8)).save(buf, "JPEG")
    with served_page(eyes=0, jpeg=buf.getvalue()) as (page, news, browser):
        browser.wait_for("document.getElementById('stage').dataset.stale === '0'", 20)
        assert picture_state(browser)["source"] == "jpeg"
        px = canvas_pixels(browser, "picture")
        assert px.shape == (120, 160, 4) and px[60, 80, 0] > 150 and px[60, 80, 1] < 80
        news.on.clear()
        browser.wait_for("document.getElementById('stale_why').textContent.includes("
                         "'no new picture')", 20)
        assert _stale(browser)["mark"] == "1" and _stale(browser)["banner"] == "block"
        news.on.set()
        browser.wait_for("document.getElementById('stage').dataset.stale === '0'", 20)
