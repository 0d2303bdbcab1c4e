"""Headless Chromium plays the cell's video on the station's real page: until the cell's
status has a video the page shows the JPEG and offers nothing; then the page's script
(``/station_video.js``) offers through the station (``POST /video/offer``, over the link to
the cell), the media comes through the link emulator, the frame numbers read back from a
canvas drawn from the video element go up, and the presented frames' latency comes back from
the cell (``POST /video/presented``). Skipped without Chromium or the extras."""

from __future__ import annotations

import importlib.util
import json
import socket
import threading
import time

import pytest

from stereotrack.view.browser import find_chromium

pytestmark = [
    pytest.mark.skipif(any(importlib.util.find_spec(m) is None for m in (
        "zenoh", "jsonschema", "websockets", "aiortc", "av", "cv2")),
        reason="the remote and video extras (or websockets) are not installed"),
    pytest.mark.skipif(find_chromium() is None, reason="no Chromium on PATH"),
]

CELL = "paper-lab"
READ = ("(window.stereotrackVideo ? JSON.stringify(window.stereotrackVideo.readStamp("
        "document.getElementById('video'), 2)) : 'null')")
STATS = "(window.stationPicture && window.stationPicture.state.stats)"


def _free_udp_port():
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _feed(station, sender, done):
    from stereotrack.remote.codec import CellStatus, VideoStatus, encode

    seq = 0
    while not done.wait(0.2):
        seq += 1
        f = sender.figures()
        video = VideoStatus(f["viewers"], f["fps"], f["bitrate_bps"], tuple(f["size_px"]),
                            f["eyes"], f["latency_ms"], f["camera_age_s"])
        station.receive("status", encode(CellStatus(CELL, seq, time.perf_counter(),
                                                    "following", None, 0.01, 0, (), None,
                                                    None, 0, video=video)))


def test_chromium_plays_the_stream_on_the_station_page(monkeypatch):
    import stereotrack.view.browser as browser_module
    from stereotrack.cell import load_cell_file
    from stereotrack.remote.cell_video import CellVideo
    from stereotrack.remote.keys import link_keys
    from stereotrack.remote.media_relay import MediaRelay
    from stereotrack.remote.page import StationPage
    from stereotrack.remote.page_input import PageInput
    from stereotrack.remote.relay import LinkSettings
    from stereotrack.remote.session import open_session
    from stereotrack.remote.station import Station
    from stereotrack.video.rtc_sender import VideoSender
    from stereotrack.video.synthetic_source import SyntheticSource

    monkeypatch.setattr(browser_module, "CHROMIUM_FLAGS", (
        *browser_module.CHROMIUM_FLAGS, "--allow-loopback-in-peer-connection",
        "--disable-features=WebRtcHideLocalIpsWithMdns",
        "--autoplay-policy=no-user-gesture-required"))
    cell = load_cell_file(None)
    endpoint = f"udp/127.0.0.1:{_free_udp_port()}"
    cell_session = open_session(listen=(endpoint,))
    station_session = open_session(connect=(endpoint,))
    media = MediaRelay(LinkSettings(delay_s=0.03, jitter_s=0.005, loss=0.01, seed=2))
    media.arm(time.monotonic())
    sender = VideoSender(SyntheticSource((320, 240), eyes=2, fps=30.0), loopback=True,
                         start_bps=1.5e6, max_bps=2e6).start()
    signal = CellVideo(cell_session, link_keys(CELL), CELL, sender)
    page_input = PageInput(cell.operator.max_speed_m_s)
    try:
        with Station(station_session, CELL, page_input.command, sdp_filter=media) as station, \
                StationPage(station, page_input, cell, port=0) as page, \
                browser_module.HeadlessChromium(1000, 700) as browser:
            station.video.attempt_s, station.video.attempts = 1.0, 20
            browser.open(page.url)  # the page's own scripts start the video
            # no video in the cell's status yet: the page keeps to the JPEG, makes no offer
            browser.wait_for(f"{STATS} && {STATS}.available === false && "
                             "window.stationPicture.state.source === 'jpeg'", 60)
            assert station.video.offers == 0
            # the cell's status with its video (the cell link's part, played here)
            feeding = threading.Event()
            feeder = threading.Thread(target=_feed, args=(station, sender, feeding), daemon=True)
            feeder.start()
            browser.wait_for(f"{READ} !== 'null'", 60)
            first = json.loads(browser.evaluate(READ))
            browser.wait_for(f"JSON.parse({READ} || 'null') && JSON.parse({READ}).seq >= "
                             f"{first['seq'] + 30}", 60)
            # the presented frames went to the cell (RTP timestamps: their capture times), and
            # their latency came back to the page in the cell's status
            t0 = time.monotonic()
            while sender.figures()["latency_ms"] is None:
                assert time.monotonic() - t0 < 60, "no presented frame reached the cell"
                time.sleep(0.1)
            browser.wait_for(f"{STATS} && {STATS}.latency_ms !== null", 60)
            stats = json.loads(browser.evaluate(f"JSON.stringify({STATS})"))
            assert stats["eyes"] == 2 and stats["size_px"][1] > 0 and stats["fps"] > 0
            assert 0 < stats["latency_ms"] < 5000 and stats["stale"] is False
            assert sender.figures()["latency_ms"] is not None
            assert not any("token" in r and "video" in r for r in page.guard.refused)
            assert browser.evaluate("window.stationPicture.state.source") == "video"
            feeding.set()
    finally:
        signal.close()
        sender.close()
        media.close()
        station_session.close()
        cell_session.close()
