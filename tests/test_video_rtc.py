"""The video chain: the synthetic source, the cell's WebRTC sender, its signalling over Zenoh,
the media through the link emulator, a receiver standing for the browser. Frames arrive in
order; the latency the cell makes of the presented frames' RTP timestamps agrees with the one
read from the pixels; after a loss burst, a 2 s cut and a bandwidth drop the picture comes
back and the sender adapts; a tampered DTLS fingerprint (answer or offer) carries no media; a
camera that stops is said. Every wait is for frames or states, with generous timeouts."""

from __future__ import annotations

import contextlib
import dataclasses
import importlib.util
import socket
import time

import numpy as np
import pytest

pytestmark = pytest.mark.skipif(
    any(importlib.util.find_spec(m) is None for m in ("zenoh", "jsonschema", "aiortc", "av",
                                                      "cv2")),
    reason="the remote and video extras are not installed")

CELL = "paper-lab"


def _free_udp_port():
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _wait(pred, what, timeout_s=60.0):
    t0 = time.perf_counter()
    while not pred():
        assert time.perf_counter() - t0 < timeout_s, what() if callable(what) else what
        time.sleep(0.05)


class _Tamper:
    """The demo's relay, then one hex digit of the answer's (or offer's) fingerprint changed."""

    def __init__(self, relay, where):
        self.relay, self.where = relay, where

    @staticmethod
    def _flip(sdp):
        out = []
        for ln in sdp.splitlines():
            if ln.startswith("a=fingerprint:"):
                c = ln[-1]
                ln = ln[:-1] + ("0" if c != "0" else "1")
            out.append(ln)
        return "\r\n".join(out) + "\r\n"

    def offer(self, sdp):
        sdp = self.relay.offer(sdp)
        return self._flip(sdp) if self.where == "offer" else sdp

    def answer(self, sdp, vid):
        sdp = self.relay.answer(sdp, vid)
        return self._flip(sdp) if self.where == "answer" else sdp


@contextlib.contextmanager
def _chain(settings=None, tamper=None, size=(320, 240)):
    from stereotrack.remote.cell_video import CellVideo
    from stereotrack.remote.keys import link_keys
    from stereotrack.remote.media_relay import MediaRelay
    from stereotrack.remote.relay import LinkSettings
    from stereotrack.remote.session import open_session
    from stereotrack.remote.station_video import StationVideo
    from stereotrack.video.rtc_sender import VideoSender
    from stereotrack.video.rtc_viewer import RtcViewer
    from stereotrack.video.synthetic_source import SyntheticSource

    keys = link_keys(CELL)
    endpoint = f"udp/127.0.0.1:{_free_udp_port()}"
    cell_session = open_session(listen=(endpoint,))
    station_session = open_session(connect=(endpoint,))
    media = MediaRelay(settings or LinkSettings())
    media.arm(time.monotonic())
    source = SyntheticSource(size, eyes=2, fps=30.0)
    sender = VideoSender(source, loopback=True, start_bps=1.5e6, max_bps=2e6).start()
    signal = CellVideo(cell_session, keys, CELL, sender)
    sv = StationVideo(station_session, keys, CELL, lambda: 0.0,
                      sdp_filter=media if tamper is None else _Tamper(media, tamper))
    sv.attempt_s, sv.attempts = 1.0, 20  # the cell's subscription may reach us late
    vids = []

    def offer(sdp, kind):
        answer, atype, vid = sv.offer(sdp, kind)
        vids.append(vid)
        return answer, atype

    viewer = RtcViewer(offer, eyes=2, on_presented=lambda b: sv.presented(vids[-1], b)).start()
    try:
        yield viewer, sender, media, source
    finally:
        viewer.close()
        sv.close()
        signal.close()
        sender.close()
        media.close()
        station_session.close()
        cell_session.close()


def _good(viewer, after_s=-1e9):
    return [a for a in list(viewer.arrivals) if a.seq is not None and a.t_presented_s > after_s]


def _emu(media):
    return next(iter(media.emulators.values()))


def test_frames_in_order_latency_agrees_and_the_picture_recovers_and_adapts():
    from stereotrack.remote.relay import LinkSettings

    link = LinkSettings(delay_s=0.05, jitter_s=0.005, loss=0.01, seed=3)
    with _chain(link) as (viewer, sender, media, _):
        _wait(lambda: len(_good(viewer)) >= 60, "60 frames at the viewer")
        good = _good(viewer)
        seqs = [a.seq for a in good]
        assert seqs == sorted(seqs) and len(set(seqs)) == len(seqs)
        assert all(a.size_px[0] == 2 * a.size_px[1] * 4 // 3 for a in good)  # both eyes
        # the cell's latency, from the RTP timestamps the viewer reported, is the pixels'
        _wait(lambda: sender.figures()["latency_ms"] is not None, "latency at the cell")
        t_now = time.perf_counter()
        pix = [1e3 * (a.t_presented_s - a.t_capture_s) for a in _good(viewer, t_now - 4.0)]
        cell = sender.figures()["latency_ms"]["p50"]
        assert 50.0 <= np.median(pix) and abs(cell - np.median(pix)) < 25.0, (cell, pix)

        emu = _emu(media)
        for name, change in (("loss burst", {"loss_windows": ((0.0, 1e9, 0.3),)}),
                             ("2 s cut", {"cuts": ((0.0, 1e9),)})):
            t_change = time.monotonic()
            emu.set_settings(dataclasses.replace(link, **{
                k: tuple((t_change - emu.t0_s + w[0], 2.0, *w[2:]) for w in v)
                for k, v in change.items()}))
            t_back = time.perf_counter() + 2.0
            _wait(lambda: time.perf_counter() > t_back, "the window's end")  # noqa: B023
            # the picture comes back: frames taken after the link's return are shown
            _wait(lambda: any(a.t_capture_s > t_back for a in _good(viewer, t_back)),  # noqa: B023
                  f"frames after the {name}")
            emu.set_settings(link)

        # a bandwidth drop to 500 kbit/s: the sender goes under it, the frames keep coming.
        # Under it: the control's bitrate, or what was sent over the last 2 s while frames
        # kept being shown (a busy PC's encoder may send less than the link carries: no
        # queue, nothing to adapt to)
        emu.set_settings(dataclasses.replace(link, rate_kbit=500.0))

        def under():
            sent = sender.figures()["bitrate_bps"]
            shown = len(_good(viewer, time.perf_counter() - 2.0))
            return sender.control.bitrate_bps < 500e3 or (sent < 500e3 and shown >= 20)

        _wait(under, lambda: f"the bitrate under the new rate: {sender.figures()}", 120.0)
        t_low = time.perf_counter()
        _wait(lambda: len(_good(viewer, t_low)) >= 30, "frames at the lower bitrate")
        assert sender.figures()["key_frames"] >= 2


@pytest.mark.parametrize("where", ["answer", "offer"])
def test_a_tampered_fingerprint_carries_no_media(where):
    """The fingerprint that came over the authenticated link is the only certificate aiortc
    accepts: one digit changed (in the cell's answer, or in the viewer's offer) and the DTLS
    handshake fails, no frame is shown."""
    with _chain(tamper=where) as (viewer, sender, _, _source):
        if where == "answer":  # the viewer refuses the cell's certificate
            _wait(lambda: viewer.state == "failed", "the viewer's DTLS failure")
        else:  # the cell refuses the viewer's
            _wait(lambda: any(v.pc.connectionState in ("failed", "closed")
                              for v in sender._every_viewer), "the cell's DTLS failure")
        n = sender.frames_in
        _wait(lambda: sender.frames_in >= n + 30, "30 more frames from the camera")
        assert not viewer.arrivals


def test_a_camera_that_stops_is_said():
    from stereotrack.remote.codec import CellStatus, VideoStatus, encode
    from stereotrack.remote.station import Station

    with _chain() as (viewer, sender, _, source):
        _wait(lambda: len(_good(viewer)) >= 5, "frames")
        source.hold()
        _wait(lambda: (sender.figures()["camera_age_s"] or 0) > 1.5, "the camera's silence")
        assert sender.figures()["fps"] < 30.0

    class _Session:  # the station's receiving side alone
        def declare_publisher(self, *a, **k):
            return _Nothing()

        def declare_subscriber(self, *a, **k):
            return _Nothing()

    class _Nothing:
        def put(self, *_):
            pass

        def undeclare(self):
            pass

    import stereotrack.remote.station as station_module

    real = station_module.best_effort_publisher
    station_module.best_effort_publisher = lambda s, k, **kw: _Nothing()
    try:
        st = Station(_Session(), CELL, lambda t: ((0.0, 0.0, 0.0), False))
    finally:
        station_module.best_effort_publisher = real
    video = VideoStatus(1, 0.0, 0.0, (320, 240), 2, None, 3.5)
    st.receive("status", encode(CellStatus(CELL, 1, time.perf_counter(), "following", None,
                                           0.01, 0, (), None, None, 0, video=video)))
    assert "camera has sent no picture for 3.5 s" in st.alert()
    assert st.video_figures()["stale"] is True


def test_the_access_control_lets_the_signalling_through_in_its_direction_only():
    """The offer and the presented frames are the station's to publish, the answer the
    cell's (link_security's rules, by key expression)."""
    import zenoh

    from stereotrack.remote.keys import link_keys
    from stereotrack.remote.link_security import LinkSecurity

    keys = link_keys(CELL)

    def allowed(role, flow, key):
        sec = LinkSecurity(role, CELL, None, ("peer",))
        return any(flow in r["flows"] and "put" in r["messages"]
                   and zenoh.KeyExpr(r["key_exprs"][0]).includes(zenoh.KeyExpr(key))
                   for r in sec.access_control()["rules"])

    for key in (keys.video_offer, keys.video_presented):
        assert allowed("station", "egress", key) and allowed("cell", "ingress", key)
        assert not allowed("cell", "egress", key) and not allowed("station", "ingress", key)
    assert allowed("cell", "egress", keys.video_answer)
    assert allowed("station", "ingress", keys.video_answer)
    assert not allowed("station", "egress", keys.video_answer)
    assert not allowed("cell", "ingress", keys.video_answer)
