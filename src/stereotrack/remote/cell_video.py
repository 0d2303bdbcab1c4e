"""The cell's end of the video signalling on the link: a viewer's offer (it came over the
authenticated link: its DTLS fingerprint is the one the cell's WebRTC accepts) to the video
sender, the answer back; the frames the viewers presented to the sender's latency figures.

Each message is decoded by :mod:`stereotrack.remote.video_codec`; a bad one is counted in
``dropped`` (by kind) and goes no further. An offer the sender refuses is answered with its
``error``. Answers go out on a reliable publisher (an answer lost is a viewer without video
until its next attempt).
"""

from __future__ import annotations

import logging
import time
from collections import Counter
from typing import Any

from stereotrack.remote.codec import MessageDroppedError
from stereotrack.remote.keys import LinkKeys
from stereotrack.remote.video_codec import VideoAnswer, decode_video, encode_video
from stereotrack.video.video_spec import VideoSpec

__all__ = ["CellVideo", "open_video_sender"]

log = logging.getLogger(__name__)


def open_video_sender(spec: VideoSpec, cell: Any = None, joints: Any = None) -> Any:
    """The video sender of ``spec`` in a process of its own
    (:class:`~stereotrack.video.sender_process.VideoSenderProcess`: off the control loop's
    process), not started."""
    from stereotrack.video.rtc_setup import aiortc_module
    from stereotrack.video.sender_process import VideoSenderProcess

    aiortc_module()  # the extra's absence said here, not in the child
    return VideoSenderProcess(spec, cell, joints)


class CellVideo:
    """Args: session: the cell's Zenoh session; keys: the cell's key expressions; cell_name;
    sender: the :class:`~stereotrack.video.rtc_sender.VideoSender` (started by the caller);
    answer_timeout_s: an offer not answered by then is refused."""

    def __init__(self, session: Any, keys: LinkKeys, cell_name: str, sender: Any, *,
                 answer_timeout_s: float = 10.0, clock: Any = time.perf_counter) -> None:
        self.session = session
        self.keys = keys
        self.cell_name = cell_name
        self.sender = sender
        self.answer_timeout_s = float(answer_timeout_s)
        self.clock = clock
        self.dropped: Counter[str] = Counter()
        self.offers = 0
        self.refused = 0
        self._seq = 0
        self._pub = session.declare_publisher(keys.video_answer)
        self._subs = [
            session.declare_subscriber(keys.video_offer,
                                       lambda s: self._offer(s.payload.to_bytes())),
            session.declare_subscriber(keys.video_presented,
                                       lambda s: self._presented(s.payload.to_bytes())),
        ]

    def _decode(self, kind: str, payload: bytes) -> Any:
        try:
            return decode_video(kind, payload, self.cell_name)
        except MessageDroppedError as exc:
            self.dropped[exc.kind] += 1
            if self.dropped[exc.kind] == 1:
                log.warning("video: %s", exc)
            return None

    def _offer(self, payload: bytes) -> None:
        msg = self._decode("video_offer", payload)
        if msg is None:
            return
        self.offers += 1
        fut = self.sender.answer(msg.vid, msg.sdp, msg.type)
        fut.add_done_callback(lambda f, m=msg: self._answered(m, f))

    def _answered(self, offer: Any, fut: Any) -> None:
        try:
            sdp, kind = fut.result()
            error = None
        except Exception as exc:  # noqa: BLE001 (the offer refused: said to the station)
            sdp, kind, error = None, None, f"{type(exc).__name__}: {exc}"[:500]
            self.refused += 1
            log.warning("video: viewer %s refused: %s", offer.vid, error)
        self._seq += 1
        try:
            self._pub.put(encode_video(VideoAnswer(self.cell_name, self._seq, self.clock(),
                                                   offer.vid, offer.attempt, sdp, kind, error)))
        except Exception as exc:  # noqa: BLE001 (zenoh's ZError on a closed session)
            log.warning("video: answer to %s not sent: %s", offer.vid, exc)

    def _presented(self, payload: bytes) -> None:
        msg = self._decode("video_presented", payload)
        if msg is not None:
            self.sender.presented(msg.vid, list(msg.frames))

    def close(self) -> None:
        for x in (self._pub, *self._subs):
            try:
                x.undeclare()
            except Exception as exc:  # noqa: BLE001 (zenoh's ZError on a closed session)
                log.debug("undeclare: %s", exc)
