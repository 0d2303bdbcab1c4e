"""Encode and decode the link's messages (pure: bytes in, typed messages out; no sockets).

:func:`decode` validates against the kind's JSON Schema (:mod:`stereotrack.remote.schemas`,
with ``jsonschema``) and raises :class:`MessageDroppedError` with ``kind``:

* ``"malformed"``: not UTF-8 JSON, NaN or Infinity in it, a schema violation, a bad image
  header or JPEG bytes that do not start with the JPEG marker;
* ``"foreign"``: well-formed but not for us: another message kind or version (``schema``),
  or another cell (``cell``).

The receivers count each kind and go on (a bad message never reaches the control loop).

Set-points also come in a compact binary form (:func:`encode_compact`, about 80 bytes against
about 250 of JSON), the one the station sends: on a secure link QUIC's congestion control
holds the station's sending to a window of a few packets' bytes per round trip after losses,
and 50 JSON set-points a second over a 300 ms round trip with 3 % loss do not fit in it (they
queue, come late, and the dead-man stops the leader); the compact ones do. Its layout, big
endian: the magic ``b"\xb5SP"`` (never the start of UTF-8 JSON) and version byte 1, the cell
name (a length byte, ASCII), ``seq`` (u64), ``t_send_s`` (f64), ``v_world_m_s`` (3 f64), a
flags byte (1: enabled, 2: a status transit minimum, 4: an image age), then ``link``'s
``status_transit_min_s``, ``image_fps``, ``image_loss``, ``image_age_ms`` (f64 each; an absent
one 0). Decoded to the same :class:`SetPoint`, judged by the same rules as the schema's
(finite numbers, seq >= 1, the cell's name, image_fps >= 0, 0 <= image_loss <= 1); any other
length or content is ``malformed``, another version or cell ``foreign``.
"""

from __future__ import annotations

import json
import math
import struct
from dataclasses import asdict, dataclass, field
from functools import cache
from typing import Any

from stereotrack.errors import StereotrackError
from stereotrack.json_figures import finite
from stereotrack.remote.schemas import SCHEMAS

__all__ = ["CellState", "CellStatus", "ImageFrame", "LinkQuality", "MessageDroppedError",
           "SetPoint", "StationView", "VideoStatus", "decode", "encode", "encode_compact"]

DROP_KINDS = ("malformed", "foreign", "stale", "out_of_sequence")
_JPEG_SOI = b"\xff\xd8"
_MAX_HEADER = 4096
_COMPACT_MAGIC = b"\xb5SP"
_COMPACT_VERSION = 1
_COMPACT_BODY = struct.Struct(">Qd3dB4d")
_ENABLED, _HAS_TRANSIT, _HAS_AGE = 1, 2, 4


class MessageDroppedError(StereotrackError):
    """A message refused by the codec; ``kind`` is ``"malformed"`` or ``"foreign"``."""

    def __init__(self, kind: str, detail: str) -> None:
        super().__init__(f"{kind} message dropped: {detail}")
        self.kind = kind
        self.detail = detail


@dataclass(frozen=True)
class StationView:
    """What the station sees of the cell's messages (sent back in each set-point)."""

    status_transit_min_s: float | None = None
    image_fps: float = 0.0
    image_loss: float = 0.0
    image_age_ms: float | None = None


@dataclass(frozen=True)
class SetPoint:
    cell: str
    seq: int
    t_send_s: float
    v_world_m_s: tuple[float, float, float]
    enabled: bool
    link: StationView = field(default_factory=StationView)


@dataclass(frozen=True)
class LinkQuality:
    setpoint_transit_min_s: float | None = None
    clock_offset_s: float | None = None
    one_way_delay_s: float | None = None
    setpoint_age_ms: float | None = None
    setpoint_loss: float = 0.0
    dropped: dict[str, int] = field(default_factory=lambda: dict.fromkeys(DROP_KINDS, 0))


@dataclass(frozen=True)
class ImageSettings:
    fps: float = 0.0
    width_px: int = 0
    height_px: int = 0
    quality: int = 0


@dataclass(frozen=True)
class VideoStatus:
    """The live video's sender (:meth:`stereotrack.video.rtc_sender.VideoSender.figures`)."""

    viewers: int
    fps: float
    bitrate_bps: float
    size_px: tuple[int, int]
    """One eye's, as sent."""
    eyes: int
    latency_ms: dict[str, float] | None
    """Glass to glass (p50, p99) of what the viewers presented over 5 s."""
    camera_age_s: float | None
    """Since the camera's last frame (None: none yet)."""
    target_bitrate_bps: float = 0.0
    frames_encoded: int = 0
    key_frames: int = 0
    encode_cpu_ms: float = 0.0


@dataclass(frozen=True)
class CellStatus:
    cell: str
    seq: int
    t_send_s: float
    mode: str
    stop_reason: str | None
    pointing_error_deg: float | None
    clamps: int
    faults: tuple[str, ...]
    applied_seq: int | None
    t_applied_s: float | None
    stops: int
    link: LinkQuality = field(default_factory=LinkQuality)
    image: ImageSettings = field(default_factory=ImageSettings)
    video: VideoStatus | None = None


@dataclass(frozen=True)
class CellState:
    cell: str
    seq: int
    t_send_s: float
    q_follower_rad: tuple[float, ...]
    q_leader_rad: tuple[float, ...]
    p_target_world_m: tuple[float, float, float] | None


@dataclass(frozen=True)
class ImageFrame:
    cell: str
    seq: int
    t_send_s: float
    t_capture_s: float
    width_px: int
    height_px: int
    jpeg: bytes = b""


_KIND_OF = {SetPoint: "setpoint", CellStatus: "status", CellState: "state", ImageFrame: "image"}


def encode(message: SetPoint | CellStatus | CellState | ImageFrame) -> bytes:
    """The message's payload (JSON; for an image the header then the JPEG)."""
    kind = _KIND_OF[type(message)]
    body = asdict(message)
    jpeg = body.pop("jpeg", None)
    doc = {"schema": f"stereotrack.remote.{kind}/1", **finite(body)}
    if kind == "image":
        doc["encoding"] = "jpeg"
    text = json.dumps(doc, separators=(",", ":"), allow_nan=False).encode()
    if kind != "image":
        return text
    return struct.pack(">I", len(text)) + text + (jpeg or b"")


def encode_compact(sp: SetPoint) -> bytes:
    """The set-point's compact binary form (module docstring)."""
    name = sp.cell.encode("ascii")
    lk = sp.link
    flags = ((_ENABLED if sp.enabled else 0)
             | (0 if lk.status_transit_min_s is None else _HAS_TRANSIT)
             | (0 if lk.image_age_ms is None else _HAS_AGE))
    body = _COMPACT_BODY.pack(sp.seq, sp.t_send_s, *sp.v_world_m_s, flags,
                              lk.status_transit_min_s or 0.0, lk.image_fps, lk.image_loss,
                              lk.image_age_ms or 0.0)
    return _COMPACT_MAGIC + bytes([_COMPACT_VERSION, len(name)]) + name + body


def _decode_compact(payload: bytes, cell: str) -> SetPoint:
    if len(payload) < 5:
        raise MessageDroppedError("malformed", "compact set-point shorter than its header")
    if payload[3] != _COMPACT_VERSION:
        raise MessageDroppedError("foreign", f"compact set-point version {payload[3]}, "
                                  f"expected {_COMPACT_VERSION}")
    n = payload[4]
    if len(payload) != 5 + n + _COMPACT_BODY.size:
        raise MessageDroppedError("malformed", f"compact set-point of {len(payload)} bytes, "
                                  f"expected {5 + n + _COMPACT_BODY.size}")
    name = payload[5:5 + n].decode("ascii", errors="replace")
    if name != cell:
        raise MessageDroppedError("foreign", f"cell {name!r}, expected {cell!r}")
    seq, t, vx, vy, vz, flags, transit, fps, loss, age = _COMPACT_BODY.unpack(payload[5 + n:])
    numbers = (t, vx, vy, vz, transit, fps, loss, age)
    if not all(math.isfinite(x) for x in numbers):
        raise MessageDroppedError("malformed", "compact set-point: a number not finite")
    if seq < 1 or fps < 0 or not 0 <= loss <= 1 or flags & ~(_ENABLED | _HAS_TRANSIT | _HAS_AGE):
        raise MessageDroppedError("malformed", f"compact set-point: seq {seq}, image_fps "
                                  f"{fps}, image_loss {loss}, flags {flags:#x}")
    view = StationView(transit if flags & _HAS_TRANSIT else None, fps, loss,
                       age if flags & _HAS_AGE else None)
    return SetPoint(name, seq, t, (vx, vy, vz), bool(flags & _ENABLED), view)


@cache
def _validator(kind: str) -> Any:
    from jsonschema import Draft202012Validator

    return Draft202012Validator(SCHEMAS[kind])


def _reject_constant(name: str) -> Any:
    raise ValueError(f"{name} is not JSON")


def _parse(kind: str, text: bytes, cell: str) -> dict[str, Any]:
    try:
        doc = json.loads(text.decode("utf-8"), parse_constant=_reject_constant)
    except (UnicodeDecodeError, ValueError) as exc:
        raise MessageDroppedError("malformed", f"not JSON ({exc})") from None
    if not isinstance(doc, dict):
        raise MessageDroppedError("malformed", f"a JSON {type(doc).__name__}, not an object")
    expected = f"stereotrack.remote.{kind}/1"
    if doc.get("schema") != expected:
        raise MessageDroppedError("foreign", f"schema {doc.get('schema')!r}, expected {expected!r}")
    if doc.get("cell") != cell:
        raise MessageDroppedError("foreign", f"cell {doc.get('cell')!r}, expected {cell!r}")
    error = next(iter(_validator(kind).iter_errors(doc)), None)
    if error is not None:
        where = "/".join(str(p) for p in error.absolute_path) or "(top)"
        raise MessageDroppedError("malformed", f"{kind} at {where}: {error.message}")
    doc.pop("schema")
    return doc


def decode(kind: str, payload: bytes, cell: str) -> SetPoint | CellStatus | CellState | ImageFrame:
    """The message of ``kind`` ("setpoint", "status", "state", "image") for ``cell``, or
    :class:`MessageDroppedError` (module docstring)."""
    payload = bytes(payload)
    if kind == "image":
        if len(payload) < 4:
            raise MessageDroppedError("malformed", "image shorter than its header length")
        (n,) = struct.unpack(">I", payload[:4])
        if n > _MAX_HEADER or 4 + n > len(payload):
            raise MessageDroppedError("malformed",
                                      f"image header length {n} of {len(payload)} bytes")
        doc = _parse(kind, payload[4:4 + n], cell)
        jpeg = payload[4 + n:]
        if not jpeg.startswith(_JPEG_SOI):
            raise MessageDroppedError("malformed", "image bytes are not a JPEG")
        return ImageFrame(**_known(ImageFrame, doc), jpeg=jpeg)
    if kind == "setpoint" and payload.startswith(_COMPACT_MAGIC):
        return _decode_compact(payload, cell)
    doc = _parse(kind, payload, cell)
    if kind == "setpoint":
        return SetPoint(**{**_known(SetPoint, doc), "v_world_m_s": tuple(doc["v_world_m_s"]),
                           "link": StationView(**_known(StationView, doc["link"]))})
    if kind == "status":
        link = doc["link"]
        video = doc.get("video")
        if video is not None:
            video = VideoStatus(**{**_known(VideoStatus, video),
                                   "size_px": tuple(video["size_px"])})
        return CellStatus(**{**_known(CellStatus, doc), "faults": tuple(doc["faults"]),
                             "link": LinkQuality(**_known(LinkQuality, link)),
                             "image": ImageSettings(**_known(ImageSettings, doc["image"])),
                             "video": video})
    if kind == "state":
        p = doc["p_target_world_m"]
        return CellState(**{**_known(CellState, doc),
                            "q_follower_rad": tuple(doc["q_follower_rad"]),
                            "q_leader_rad": tuple(doc["q_leader_rad"]),
                            "p_target_world_m": None if p is None else tuple(p)})
    raise MessageDroppedError("foreign", f"unknown message kind {kind!r}")


def _known(cls: type, doc: dict[str, Any]) -> dict[str, Any]:
    """The fields of ``cls`` in ``doc`` (extra properties, allowed by the schema, are left)."""
    names = cls.__dataclass_fields__  # type: ignore[attr-defined]
    out = {k: v for k, v in doc.items() if k in names}
    if "dropped" in out:
        out["dropped"] = {k: int(out["dropped"][k]) for k in DROP_KINDS}
    return out
