"""The video's signalling messages on the link (pure: bytes in, typed messages out), validated
against their schemas (:mod:`stereotrack.remote.schemas`) like every other message
(:mod:`stereotrack.remote.codec`: :class:`~stereotrack.remote.codec.MessageDroppedError`,
``malformed`` or ``foreign``).

* :class:`VideoOffer` (station -> cell): a viewer's SDP offer; ``vid`` names the viewer (the
  station's choice), ``attempt`` counts its tries (a lost offer or answer is tried again; only
  the answer to the newest attempt is taken).
* :class:`VideoAnswer` (cell -> station): the cell's SDP answer, or ``error``.
* :class:`VideoPresented` (station -> cell): frames the viewer presented, ``(rtp_timestamp,
  t_presented_s)`` with the time on the cell's clock (the station's clock offset taken out).
"""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass

from stereotrack.json_figures import finite
from stereotrack.remote.codec import _known, _parse

__all__ = ["VideoAnswer", "VideoOffer", "VideoPresented", "decode_video", "encode_video"]


@dataclass(frozen=True)
class VideoOffer:
    cell: str
    seq: int
    t_send_s: float
    vid: str
    attempt: int
    sdp: str
    type: str = "offer"


@dataclass(frozen=True)
class VideoAnswer:
    cell: str
    seq: int
    t_send_s: float
    vid: str
    attempt: int
    sdp: str | None
    type: str | None = "answer"
    error: str | None = None


@dataclass(frozen=True)
class VideoPresented:
    cell: str
    seq: int
    t_send_s: float
    vid: str
    frames: tuple[tuple[int, float], ...]


_KIND_OF = {VideoOffer: "video_offer", VideoAnswer: "video_answer",
            VideoPresented: "video_presented"}
_CLASS_OF = {v: k for k, v in _KIND_OF.items()}


def encode_video(message: VideoOffer | VideoAnswer | VideoPresented) -> bytes:
    kind = _KIND_OF[type(message)]
    doc = {"schema": f"stereotrack.remote.{kind}/1", **finite(asdict(message))}
    return json.dumps(doc, separators=(",", ":"), allow_nan=False).encode()


def decode_video(kind: str, payload: bytes, cell: str
                 ) -> VideoOffer | VideoAnswer | VideoPresented:
    """The message of ``kind`` (``video_offer``, ``video_answer``, ``video_presented``) for
    ``cell``, or :class:`~stereotrack.remote.codec.MessageDroppedError`."""
    doc = _parse(kind, bytes(payload), cell)
    cls = _CLASS_OF[kind]
    fields = _known(cls, doc)
    if cls is VideoPresented:
        fields["frames"] = tuple((int(r), float(t)) for r, t in doc["frames"])
    return cls(**fields)
