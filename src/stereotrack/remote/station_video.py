"""The station's end of the video signalling: a viewer's offer (the page's browser, or the
demo's receiver) to the cell over the link, the cell's answer back; the frames the viewer
presented forwarded to the cell (glass-to-glass latency, measured all the time).

:meth:`StationVideo.offer` tries ``attempts`` times, ``attempt_s`` apart (a lost offer or
answer on a lossy link), and takes only the answer to its newest attempt. ``sdp_filter``
(the demo's :class:`~stereotrack.remote.media_relay.MediaRelay`): rewrites the offer before
it goes and the answer before the viewer gets it (the demo routes the media through its link
emulator); in the field there is none and the viewer and the cell meet by ICE.

Presented frames come with their presentation time on the station's clock; the cell gets them
on its own (``t - offset``, the station's estimate of station - cell), each in ``REPEAT + 1``
reports running (the reports go best-effort over a lossy link; the cell counts a frame once).
"""

from __future__ import annotations

import logging
import secrets
import threading
import time
from collections import deque
from typing import Any

from stereotrack.errors import StereotrackError
from stereotrack.remote.codec import MessageDroppedError
from stereotrack.remote.keys import LinkKeys
from stereotrack.remote.session import best_effort_publisher
from stereotrack.remote.video_codec import (
    VideoOffer,
    VideoPresented,
    decode_video,
    encode_video,
)

__all__ = ["StationVideo", "VideoSignalError"]

log = logging.getLogger(__name__)

REPEAT = 3
"""Each presented frame goes in this many later reports too (:meth:`StationVideo.presented`): a
frame's report is lost only with all four (3 % loss: about 1e-6)."""


class VideoSignalError(StereotrackError):
    """The cell refused the viewer's offer, or did not answer."""


class StationVideo:
    """Module docstring. Args: offset_s: ``() -> station - cell`` (s; the station's clock
    estimate); clock: the station's clock."""

    def __init__(self, session: Any, keys: LinkKeys, cell_name: str, offset_s: Any, *,
                 clock: Any = time.perf_counter, sdp_filter: Any = None) -> None:
        self.session = session
        self.keys = keys
        self.cell_name = cell_name
        self.offset_s = offset_s
        self.clock = clock
        self.sdp_filter = sdp_filter
        self.dropped = 0
        self.offers = 0
        self.presented_sent = 0
        self._recent: dict[str, deque[tuple[tuple[int, float], ...]]] = {}
        """Per viewer, its last reports' frames (sent again: :meth:`presented`)."""
        self._seq = 0
        self._cv = threading.Condition()
        self._answers: dict[tuple[str, int], Any] = {}
        self._pub_offer = session.declare_publisher(keys.video_offer)
        self._pub_presented = best_effort_publisher(session, keys.video_presented)
        self._sub = session.declare_subscriber(keys.video_answer,
                                               lambda s: self._answer(s.payload.to_bytes()))

    def _next(self) -> int:
        self._seq += 1
        return self._seq

    def _answer(self, payload: bytes) -> None:
        try:
            msg = decode_video("video_answer", payload, self.cell_name)
        except MessageDroppedError as exc:
            self.dropped += 1
            log.debug("video: %s", exc)
            return
        with self._cv:
            self._answers[(msg.vid, msg.attempt)] = msg
            self._cv.notify_all()

    attempts = 4
    attempt_s = 3.0

    def offer(self, sdp: str, sdp_type: str = "offer", *, vid: str | None = None
              ) -> tuple[str, str, str]:
        """The cell's answer ``(sdp, type, vid)`` to this offer, or :class:`VideoSignalError`
        (``attempts`` tries, ``attempt_s`` apart)."""
        attempts, attempt_s = self.attempts, self.attempt_s
        if sdp_type != "offer" or not isinstance(sdp, str) or not sdp:
            raise VideoSignalError(f"expected an SDP offer, got type {sdp_type!r}")
        vid = vid or secrets.token_hex(8)
        if self.sdp_filter is not None:
            sdp = self.sdp_filter.offer(sdp)
        self.offers += 1
        for attempt in range(1, attempts + 1):
            with self._cv:
                seq = self._next()
            self._pub_offer.put(encode_video(VideoOffer(self.cell_name, seq, self.clock(), vid,
                                                        attempt, sdp)))
            t_end = time.perf_counter() + attempt_s
            with self._cv:
                while (vid, attempt) not in self._answers:
                    left = t_end - time.perf_counter()
                    if left <= 0:
                        break
                    self._cv.wait(left)
                msg = self._answers.pop((vid, attempt), None)
            if msg is None:
                log.info("video: no answer to offer %s (attempt %d)", vid, attempt)
                continue
            if msg.error is not None or msg.sdp is None:
                raise VideoSignalError(f"the cell refused the video: {msg.error}")
            answer = msg.sdp
            if self.sdp_filter is not None:
                answer = self.sdp_filter.answer(answer, vid)
            return answer, msg.type or "answer", vid
        raise VideoSignalError(f"no answer from the cell to the video offer in {attempts} "
                               f"attempts of {attempt_s:.0f} s: the link is down?")

    def presented(self, vid: str, frames: list[tuple[int, float]]) -> None:
        """Frames the viewer ``vid`` presented: ``(rtp_timestamp, t_presented_s)``, station
        clock; sent to the cell in batches of at most 512. The link is lossy and the reports
        go best-effort, so each report carries the frames of the ``REPEAT`` reports before it
        too (the cell counts a frame once: a report lost on a 3 % link was a quarter second of
        frames "not presented", a false congestion for the rate control)."""
        off = self.offset_s() or 0.0
        cell_frames = tuple((int(r) % 2**32, float(t) - off) for r, t in frames)
        with self._cv:
            recent = self._recent.setdefault(vid, deque(maxlen=REPEAT + 1))
            recent.append(cell_frames)
            again = tuple(f for batch in recent for f in batch)
        for k in range(0, len(again), 512):
            with self._cv:
                seq = self._next()
            self._pub_presented.put(encode_video(VideoPresented(
                self.cell_name, seq, self.clock(), vid, again[k:k + 512])))
        self.presented_sent += len(cell_frames)

    def close(self) -> None:
        for x in (self._pub_offer, self._pub_presented, self._sub):
            try:
                x.undeclare()
            except Exception as exc:  # noqa: BLE001 (zenoh's ZError on a closed session)
                log.debug("undeclare: %s", exc)
