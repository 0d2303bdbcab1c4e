"""One viewer's video track: hands aiortc the H.264 packets the cell's encoder made (encoded
once for every viewer), as ``av.Packet`` with ``pts`` in 90 kHz, which aiortc packs into RTP
without encoding again.

The capture thread ``put`` s each frame (thread-safe, through the track's
event loop). A viewer whose sender falls behind by more than ``backlog`` frames has its queue
emptied and waits for the next key frame (a P frame without its reference would only smear the
picture), for which it asks (``key_requests``). On each :meth:`recv` the track learns the
sender's RTP timestamp origin (:func:`~stereotrack.video.rtc_setup.sender_rtp_timestamp` of the
frame it handed before): ``rtp_origin``, ``rtp = rtp_origin + pts (mod 2**32)``.
"""

from __future__ import annotations

import asyncio
import logging
from typing import Any

from stereotrack.video.encoder import TIME_BASE, EncodedFrame
from stereotrack.video.rtc_setup import aiortc_module, sender_rtp_timestamp

__all__ = ["make_track"]

log = logging.getLogger(__name__)


def make_track(loop: asyncio.AbstractEventLoop, backlog: int = 8) -> Any:
    """A :class:`PreEncodedTrack` (a subclass of aiortc's MediaStreamTrack, made here so that
    importing this module needs no aiortc)."""
    aiortc = aiortc_module()

    class PreEncodedTrack(aiortc.MediaStreamTrack):
        kind = "video"

        def __init__(self) -> None:
            super().__init__()
            self.loop = loop
            self.backlog = int(backlog)
            self.sender: Any = None
            self.rtp_origin: int | None = None
            self.frames_sent = 0
            self.frames_dropped = 0
            self.key_requests = 0
            self._queue: asyncio.Queue[EncodedFrame] = asyncio.Queue()
            self._want_key = True
            self._last_pts: int | None = None

        def put(self, frame: EncodedFrame) -> None:
            """From any thread."""
            self.loop.call_soon_threadsafe(self._put, frame)

        def _put(self, frame: EncodedFrame) -> None:
            if self.readyState != "live":
                return
            if self._queue.qsize() >= self.backlog:
                self.frames_dropped += self._queue.qsize()
                while not self._queue.empty():
                    self._queue.get_nowait()
                self._want_key = True
                self.key_requests += 1
            if self._want_key and not frame.key:
                self.frames_dropped += 1
                return
            self._want_key = False
            self._queue.put_nowait(frame)

        @property
        def wants_key(self) -> bool:
            return self._want_key

        async def recv(self) -> Any:
            import av

            frame = await self._queue.get()
            self._learn_origin()
            packet = av.Packet(frame.data)
            packet.pts = packet.dts = frame.pts
            packet.time_base = TIME_BASE
            self._last_pts = frame.pts
            self.frames_sent += 1
            return packet

        def _learn_origin(self) -> None:
            if self.sender is None or self._last_pts is None:
                return
            rtp = sender_rtp_timestamp(self.sender)
            if rtp is None:
                return
            origin = (rtp - self._last_pts) % 2**32
            if origin != self.rtp_origin:
                if self.rtp_origin is not None:
                    log.info("video: the RTP timestamp origin moved (%d -> %d)",
                             self.rtp_origin, origin)
                self.rtp_origin = origin

    return PreEncodedTrack()
