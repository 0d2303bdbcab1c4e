"""Screenshots of the station page in each display mode (PNG), in headless Chromium:

    PYTHONPATH=src:tests python tests/station_screens.py OUT_DIR

The cell simulated for a few seconds of the scripted operator's motion (the follower pointing
at the target), both eyes rendered from it (the project's renderer, 640x480 each, the eyes
the stand-in rig's baseline apart), played to the page as its video
(tests/station_page_harness.py); the overlays from the stand-in rig. Writes sbs.png,
anaglyph.png, left.png, right.png, stale.png (the link gone), mono.png, and prints what the
page drew (frames presented per second in each mode, on this machine as loaded).
"""

from __future__ import annotations

import base64
import io
import logging
import sys
import time
from pathlib import Path

import numpy as np
from PIL import Image
from rig_stand_in import stand_in_rig
from station_page_harness import picture_state, served_page, wait_frames

BASELINE_M = 0.12


def _state(cell, duration_s=4.0):
    """(q_follower_rad, q_leader_rad, p_target_world_m) after the scripted motion's start."""
    from stereotrack.remote.cell_link import snapshot_of
    from stereotrack.remote.demo import scripted_command
    from stereotrack.remote.sim_cell import SimulatedCell

    script, _ = scripted_command(cell, 60.0, 0)
    sim = SimulatedCell(cell, script)
    sim.run_simulated(duration_s)
    snap = snapshot_of(sim.sessions)
    x, R = cell.leader_robot().camera_pose(np.asarray(snap.q_leader_rad))
    return (np.asarray(snap.q_follower_rad), np.asarray(snap.q_leader_rad),
            x + R @ np.asarray(cell.target_point_m))


def _eyes(cell, q_f, q_l, p_target, rig):
    """Each eye's picture as a PNG data: URL (the renderer's camera moved to the eye)."""
    from stereotrack.sim import Cell
    from stereotrack.view.camera_image import CameraImageRenderer
    from stereotrack.view.pinhole import PinholeCamera
    from stereotrack.view.robot_meshes import robot_meshes

    renderer = CameraImageRenderer(Cell(cell.follower_robot(), cell.leader_robot()),
                                   PinholeCamera(640, 480), robot_meshes(cell.leader.model))
    renderer.crosshair = False
    pose = renderer.camera_pose
    urls = []
    for eye in rig.eyes:
        t = eye.T_camera_eye[:3, 3]
        renderer.camera_pose = lambda q, t=t: (pose(q)[0] + pose(q)[1] @ t, pose(q)[1])
        buf = io.BytesIO()
        Image.fromarray(renderer.render(q_f, q_l, p_target)).save(buf, format="PNG")
        urls.append("data:image/png;base64," + base64.b64encode(buf.getvalue()).decode())
    return urls


def _shoot(browser, path: Path) -> None:
    Image.fromarray(browser.screenshot()).save(path)


def _fps(browser, seconds=4.0) -> float:
    a, t0 = picture_state(browser)["presented"], time.monotonic()
    time.sleep(seconds)
    return (picture_state(browser)["presented"] - a) / (time.monotonic() - t0)


def main(out: Path) -> None:
    from stereotrack.cell import load_cell_file

    logging.basicConfig(level=logging.WARNING)
    out.mkdir(parents=True, exist_ok=True)
    cell = load_cell_file(None)
    q_f, q_l, p_target = _state(cell)
    rig = stand_in_rig(baseline_m=BASELINE_M)
    images = _eyes(cell, q_f, q_l, p_target, rig)
    with served_page(rig=rig, images=images, viewport=(1600, 900)) as (page, news, browser):
        news.q_follower_rad, news.p_target_world_m = q_f, tuple(p_target)
        for mode in ("sbs", "anaglyph", "left", "right"):
            browser.evaluate(f"window.stationPicture.setMode('{mode}')")
            wait_frames(browser, 10)
            print(f"{mode}: {_fps(browser):.1f} frames presented per second")
            _shoot(browser, out / f"{mode}.png")
        browser.evaluate("window.stationPicture.setMode('sbs')")
        news.on.clear()
        browser.evaluate("window.__pattern.running = false")
        browser.wait_for("document.getElementById('stale_why').textContent.includes('cell')", 20)
        time.sleep(1.5)
        _shoot(browser, out / "stale.png")
    mono = stand_in_rig(n_eyes=1)
    with served_page(rig=mono, eyes=1, images=_eyes(cell, q_f, q_l, p_target, mono)[:1],
                     viewport=(1600, 900), mode="anaglyph") as (page, news, browser):
        news.q_follower_rad, news.p_target_world_m = q_f, tuple(p_target)
        wait_frames(browser, 10)
        _shoot(browser, out / "mono.png")
    print("screenshots in", out)


if __name__ == "__main__":
    main(Path(sys.argv[1] if len(sys.argv) > 1 else "station-screens"))
