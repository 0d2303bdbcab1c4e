"""The station's page in headless Chromium, as the operator sees it: ``stereotrack station
--demo --video SOURCE`` through the bad link, the page opened in Chromium, the frames it
presents per second (requestVideoFrameCallback, the page's own figure) sampled every second,
and a screenshot in each display mode (side by side, anaglyph, left, right):

    python benchmarks/station_chromium.py [--video simulated] [--seconds 120] [--shots DIR]
        [-- station options, e.g. --rate-mbit-s 8]

Prints the page's fps (median, min over the run after its first 10 s), the latency the page
shows (p50, p99 from the cell), the size and the station's own JSON video figures; the load
average before and after (a shared machine: read the figures with it).
"""

from __future__ import annotations

import argparse
import json
import os
import re
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np

from stereotrack.view.browser import HeadlessChromium

STATS = "JSON.stringify(window.stationPicture && window.stationPicture.state.stats)"
DRAW_MS = "JSON.stringify(window.stationPicture && window.stationPicture.state.lastDrawMs)"


def _chromium_cpu_s() -> float:
    """CPU seconds (user + system) of every process whose name starts with "chrom"."""
    total = 0.0
    for d in Path("/proc").iterdir():
        if not d.name.isdigit():
            continue
        try:
            stat = (d / "stat").read_text()
        except OSError:
            continue
        name = stat[stat.index("(") + 1:stat.rindex(")")]
        if name.startswith("chrom"):
            fields = stat[stat.rindex(")") + 2:].split()
            total += (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")
    return total
MODES = ("sbs", "anaglyph", "left", "right")


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--video", default="simulated")
    p.add_argument("--seconds", type=float, default=120.0)
    p.add_argument("--shots", type=Path, default=None, help="folder for the screenshots")
    args, station_args = p.parse_known_args()
    station_args = [a for a in station_args if a != "--"]
    load0 = os.getloadavg()
    cmd = [sys.executable, "-m", "stereotrack.cli.main", "station", "--demo", "--video",
           args.video, "--duration-s", str(args.seconds + 30), "--no-browser", "--json",
           *station_args]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    url = None
    for line in proc.stderr:
        m = re.search(r"the station's page at (\S+)", line)
        if m:
            url = m.group(1)
            break
    if url is None:
        print("no page address from the station", file=sys.stderr)
        return 1
    err_lines: list[str] = []  # drained: a full pipe would stop the station
    threading.Thread(target=lambda: err_lines.extend(proc.stderr), daemon=True).start()
    samples = []
    with HeadlessChromium(1600, 900) as browser:
        browser.open(url)
        browser.wait_for("window.stationPicture && window.stationPicture.state.stats && "
                         "window.stationPicture.state.stats.fps > 0", 90)
        t0, cpu0 = time.monotonic(), _chromium_cpu_s()
        draw_ms: list[float] = []
        while time.monotonic() - t0 < args.seconds:
            time.sleep(1.0)
            s = json.loads(browser.evaluate(STATS) or "null")
            if s:
                samples.append((time.monotonic() - t0, s))
            draw_ms.extend(json.loads(browser.evaluate(DRAW_MS) or "[]")[-30:])
        chromium_share = (_chromium_cpu_s() - cpu0) / (time.monotonic() - t0)
        if args.shots is not None:
            args.shots.mkdir(parents=True, exist_ok=True)
            import imageio.v3 as iio

            for mode in MODES:
                browser.evaluate(f"document.querySelector('#modes button[data-mode={mode}]')"
                                 ".click()")
                browser.wait_for(f"window.stationPicture.state.mode === '{mode}'", 10)
                time.sleep(1.5)
                iio.imwrite(args.shots / f"station_{mode}.png", browser.screenshot()[..., :3])
    out = proc.stdout.read()
    proc.wait(timeout=300)
    err = "".join(err_lines)
    after = [s for t, s in samples if t >= 10.0]
    fps = np.array([s["fps"] for s in after]) if after else np.array([np.nan])
    lat = [s.get("latency_ms") for s in after if s.get("latency_ms") is not None]
    p99 = [s.get("latency_p99_ms") for s in after if s.get("latency_p99_ms") is not None]
    print(f"page fps: median {np.median(fps):.1f}, min {np.min(fps):.1f} over {len(after)} "
          f"samples (after the first 10 s); latency shown p50 median "
          f"{np.median(lat) if lat else float('nan'):.0f} ms, p99 median "
          f"{np.median(p99) if p99 else float('nan'):.0f} ms; size "
          f"{after[-1].get('size_px') if after else None}")
    print(f"page draw per frame (canvas): median {np.median(draw_ms) if draw_ms else np.nan:.2f}"
          f" ms, p99 {np.percentile(draw_ms, 99) if draw_ms else np.nan:.2f} ms; Chromium's "
          f"processes used {chromium_share:.2f} of a core")
    try:
        video = json.loads(out).get("video")
        keys = ("fps", "latency_ms", "frames", "lost_frames", "bitrate_mbit_s", "size_px")
        print("station JSON video:", json.dumps({k: video.get(k) for k in keys}))
        print("cell video CPU per frame:", json.dumps(video.get("cell", {}).get(
            "cpu_ms_per_frame")), "encode", video.get("cell", {}).get("encode_cpu_ms"))
    except (ValueError, AttributeError):
        print("station JSON: none", err[-2000:], file=sys.stderr)
    print(f"load average before {load0[0]:.2f}, after {os.getloadavg()[0]:.2f}; exit "
          f"{proc.returncode}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
