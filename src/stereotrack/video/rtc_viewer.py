"""A viewer that stands for the operator's browser: an aiortc receiver that offers to receive
the cell's video, decodes every frame and reads its pixel stamp, so the chain is measured from
the pixels shown (the demo's figures, the tests).

``signal(sdp, type) -> (sdp, type)`` carries its offer to the cell and brings the answer (the
station's :meth:`~stereotrack.remote.station_video.StationVideo.offer`, over the link); it is
called in a worker thread. Each decoded frame is an :class:`Arrival`; ``on_presented(frames)``
is called with ``[(rtp_timestamp, t_presented_s)]`` about every ``report_s`` (what the page's
script reports: the station forwards it to the cell). ``t_presented_s`` is when the frame was
decoded here (``time.perf_counter``); a browser adds its display path on top. A missing
packet is given up once ``patience_s`` of newer video is held (as a browser decodes on from the
next key frame: :func:`~stereotrack.video.rtc_setup.receiver_patience`).
"""

from __future__ import annotations

import asyncio
import logging
import threading
import time
from collections import deque
from typing import Any, NamedTuple

import numpy as np

from stereotrack.video.pixel_stamp import GRID, read_stamp
from stereotrack.video.rtc_setup import (
    aiortc_module,
    allow_loopback,
    receiver_patience,
    receiver_rtp_origin,
    rtc_configuration,
)

__all__ = ["Arrival", "RtcViewer"]

log = logging.getLogger(__name__)


class Arrival(NamedTuple):
    t_presented_s: float
    seq: int | None
    """From the pixel stamp (None: unreadable, a damaged or unstamped picture)."""
    t_capture_s: float | None
    """From the pixel stamp, the cell's clock."""
    rtp: int | None
    size_px: tuple[int, int]
    """The decoded picture's (width, height), all eyes."""


def _stamp_of(frame: Any, eyes: int) -> tuple[int, float] | None:
    plane = frame.planes[0]
    w, h = frame.width, frame.height
    rows = min(h, int(4 * (w / eyes) / GRID) + 2)
    luma = np.frombuffer(bytes(plane), np.uint8).reshape(-1, plane.line_size)[:rows, :w]
    try:
        return read_stamp(luma, eyes=eyes)
    except ValueError:
        return None


class RtcViewer:
    """Module docstring. Args: signal: offer -> answer; eyes: the picture's eyes (where the
    stamp is); loopback: 127.0.0.1 among its ICE candidates."""

    def __init__(self, signal: Any, *, eyes: int = 2, on_presented: Any = None,
                 report_s: float = 0.25, loopback: bool = True, keep: int = 100_000,
                 patience_s: float = 0.5) -> None:
        aiortc_module()
        if loopback:
            allow_loopback()
        receiver_patience(patience_s)
        self.signal = signal
        self.eyes = int(eyes)
        self.on_presented = on_presented
        self.report_s = float(report_s)
        self.arrivals: deque[Arrival] = deque(maxlen=keep)
        self.bytes_received: deque[tuple[float, int]] = deque(maxlen=keep)
        """(time, RTP bytes received so far), sampled every ``report_s``."""
        self.state = "new"
        self.error: str | None = None
        self._pending: list[tuple[int, float]] = []
        self._loop = asyncio.new_event_loop()
        self._thread: threading.Thread | None = None
        self._pc: Any = None
        self._done = threading.Event()

    def start(self) -> RtcViewer:
        self._thread = threading.Thread(target=self._run, name="video-viewer", daemon=True)
        self._thread.start()
        return self

    def _run(self) -> None:
        asyncio.set_event_loop(self._loop)
        try:
            self._loop.run_until_complete(self._main())
        except Exception as exc:  # noqa: BLE001 (said in .error and the log)
            self.error = f"{type(exc).__name__}: {exc}"
            self.state = "failed"
            log.warning("video viewer: %s", self.error)
        finally:
            self._loop.run_until_complete(self._close_pc())
            self._loop.close()

    async def _close_pc(self) -> None:
        if self._pc is not None:
            await self._pc.close()

    async def _main(self) -> None:
        from aiortc import RTCPeerConnection, RTCSessionDescription

        pc = self._pc = RTCPeerConnection(rtc_configuration())
        pc.addTransceiver("video", direction="recvonly")
        got_track: asyncio.Future = self._loop.create_future()

        @pc.on("track")
        def _track(track: Any) -> None:
            if not got_track.done():
                got_track.set_result(track)

        @pc.on("connectionstatechange")
        def _state() -> None:
            self.state = pc.connectionState

        await pc.setLocalDescription(await pc.createOffer())
        sdp, kind = await self._loop.run_in_executor(
            None, self.signal, pc.localDescription.sdp, pc.localDescription.type)
        await pc.setRemoteDescription(RTCSessionDescription(sdp=sdp, type=kind))
        track = await got_track
        receiver = next(t.receiver for t in pc.getTransceivers() if t.receiver.track is track)
        reporter = asyncio.ensure_future(self._report_loop(receiver))
        try:
            while not self._done.is_set():
                try:
                    frame = await asyncio.wait_for(track.recv(), timeout=0.5)
                except TimeoutError:
                    continue
                t = time.perf_counter()
                origin = receiver_rtp_origin(receiver)
                rtp = None if origin is None or frame.pts is None \
                    else (int(frame.pts) + origin) % 2**32
                st = _stamp_of(frame, self.eyes)
                self.arrivals.append(Arrival(t, None if st is None else st[0],
                                             None if st is None else st[1], rtp,
                                             (frame.width, frame.height)))
                if rtp is not None:
                    self._pending.append((rtp, t))
        finally:
            reporter.cancel()

    async def _report_loop(self, receiver: Any) -> None:
        while True:
            await asyncio.sleep(self.report_s)
            for st in (await receiver.getStats()).values():
                if getattr(st, "type", "") == "inbound-rtp":
                    self.bytes_received.append((time.perf_counter(), int(st.bytesReceived)))
            batch, self._pending = self._pending, []
            if batch and self.on_presented is not None:
                try:
                    await self._loop.run_in_executor(None, self.on_presented, batch)
                except Exception as exc:  # noqa: BLE001 (a report lost, never the viewer)
                    log.warning("video viewer: presented frames not reported: %s", exc)

    def close(self) -> None:
        self._done.set()
        if self._thread is not None:
            self._thread.join(timeout=10.0)

    def __enter__(self) -> RtcViewer:
        return self.start()

    def __exit__(self, *exc: object) -> None:
        self.close()
