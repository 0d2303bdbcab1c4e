"""The viewer's page in a real headless Chromium: robots drawn, figures live.

Skipped (with the reason) without Chromium or the ``view`` extra; CI installs both (.ci/run).
"""

from __future__ import annotations

import importlib.util
import json
import threading
import time

import numpy as np
import pytest

from stereotrack.view.browser import find_chromium

_MISSING = [m for m in ("viser", "rtbdata", "websockets") if importlib.util.find_spec(m) is None]
pytestmark = [
    pytest.mark.skipif(bool(_MISSING), reason=f"the view extra is not installed ({_MISSING})"),
    pytest.mark.skipif(find_chromium() is None, reason="no Chromium on PATH (apt install "
                       "chromium)"),
]

READOUT = "document.getElementById('stereotrack-readout')"
WIDTH, HEIGHT = 1280, 800


def _robot_pixels(image: np.ndarray) -> np.ndarray:
    """Mask of pixels with the robots' colours: KUKA orange (any shade) or the black parts.

    The page's background is white with light grey grid lines and shadows."""
    rgb = image.astype(int)
    r, g, b = rgb[..., 0], rgb[..., 1], rgb[..., 2]
    orange = (r > 120) & (r - b > 70) & (g < 0.75 * r) & (g > 0.25 * r)
    dark = rgb.max(axis=2) < 90
    return orange | dark


def _project(camera, p_world: np.ndarray) -> np.ndarray:
    """Pixel (u, v) of world points in the client's view (OpenCV convention, vertical fov)."""
    w, x, y, z = camera.wxyz
    R = np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
        [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
        [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
    ])
    P = (np.atleast_2d(p_world) - camera.position) @ R
    H, W = camera.image_height, camera.image_width
    f = 0.5 * H / np.tan(0.5 * camera.fov)
    return np.column_stack([W / 2 + f * P[:, 0] / P[:, 2], H / 2 + f * P[:, 1] / P[:, 2]])


def _window(mask: np.ndarray, uv: np.ndarray, half: int = 30) -> np.ndarray:
    u, v = (int(round(c)) for c in uv)
    return mask[max(v - half, 0):v + half, max(u - half, 0):u + half]


def test_the_page_draws_the_robots_and_updates_the_figures():
    from stereotrack.sim import SimConfig, paper_cell
    from stereotrack.view import CellViewer, LiveRun, ViewerSession
    from stereotrack.view.browser import HeadlessChromium
    from stereotrack.view.link_poses import LinkPoser

    cell = paper_cell()
    viewer = CellViewer(cell, port=0)
    assert viewer.url.startswith("http://127.0.0.1:")
    stop = threading.Event()
    session = ViewerSession(viewer, LiveRun(cell, SimConfig(scenario="tracking",
                                                            duration_s=600.0)))
    runner = threading.Thread(target=session.run, args=(stop,), daemon=True)
    runner.start()
    try:
        with HeadlessChromium(WIDTH, HEIGHT) as browser:
            browser.open(viewer.url)
            browser.wait_for(f"{READOUT} && Number({READOUT}.dataset.frames) > 0", 60)
            # where each robot stands (bases and first links, which barely move), the
            # picture is not blank (the scene fades in: wait for it); with the robots hidden
            # it is
            (client,) = viewer.server.get_clients().values()
            camera = client.camera
            wanted = viewer.server.initial_camera.position
            deadline = time.monotonic() + 30
            while (not np.allclose(camera.position, wanted, atol=1e-3)
                   and time.monotonic() < deadline):
                time.sleep(0.1)  # the page reports its camera once the initial one is applied
            assert camera.position == pytest.approx(wanted, abs=1e-3)
            assert (camera.image_width, camera.image_height) == (WIDTH, HEIGHT)
            frame = viewer.latest_frame
            spots = []
            for robot, q in ((cell.follower, frame.q_follower_rad),
                             (cell.leader, frame.q_leader_rad)):
                poses = LinkPoser(robot).poses(q)
                spots.append(0.5 * (poses["link_1"].p_world_m + poses["link_2"].p_world_m))
            uv = _project(camera, np.array(spots))
            assert np.all((uv >= 0) & (uv < [WIDTH, HEIGHT])), uv
            deadline = time.monotonic() + 60
            while True:
                mask = _robot_pixels(browser.screenshot())
                drawn = [float(_window(mask, p).mean()) for p in uv]
                if min(drawn) > 0.15 or time.monotonic() > deadline:
                    break
                time.sleep(0.5)
            assert min(drawn) > 0.15, f"robots not drawn at {uv.tolist()}: {drawn}"
            viewer.scene.set_robots_visible(False)
            time.sleep(1.0)
            hidden = _robot_pixels(browser.screenshot())
            viewer.scene.set_robots_visible(True)
            assert all(_window(hidden, p).mean() < 0.02 for p in uv)

            # the live figures change while the simulation runs
            rect = json.loads(browser.evaluate(
                "JSON.stringify(document.querySelector('.uplot canvas')"
                ".getBoundingClientRect())"))
            x0, y0 = int(rect["x"]), int(rect["y"])
            x1, y1 = x0 + int(rect["width"]), min(y0 + int(rect["height"]), HEIGHT)
            assert x1 - x0 > 100 and y1 - y0 > 50
            t1 = float(browser.evaluate(f"{READOUT}.dataset.tS"))
            plot1 = browser.screenshot()[y0:y1, x0:x1]
            time.sleep(1.5)
            t2 = float(browser.evaluate(f"{READOUT}.dataset.tS"))
            plot2 = browser.screenshot()[y0:y1, x0:x1]
            assert t2 > t1 + 0.5
            changed = (np.abs(plot1.astype(int) - plot2).sum(axis=2) > 60).mean()
            assert changed > 0.002, "the angle-error plot did not change"
    finally:
        stop.set()
        runner.join(timeout=10)
        viewer.close()
    assert session.stats.steps > 100
