"""Reading a recording back: every message decoded (JSON), the metadata, and whether the file
is complete.

The file is read front to back with the ``mcap`` library's stream reader, so that a file whose
writer was killed mid-run (no summary section, the last chunk cut) is read up to its last
complete chunk: :attr:`Recording.complete` is False then and :attr:`Recording.cut_reason` says
where reading stopped. A file that is not a recording is an error
(:class:`~stereotrack.errors.InvalidInputError`, one line): shorter than MCAP's 8-byte magic or
not beginning with it ("not an MCAP file"), or the magic (and the header record) followed by
bytes that are no record ("MCAP header then garbage at byte N").

A folder of pieces (:mod:`stereotrack.recording.pieces`) reads as one recording: the pieces'
messages one after the other, by index (:attr:`Recording.pieces` holds each piece as read);
complete when every piece is and no index is missing.
"""

from __future__ import annotations

import json
import math
import struct
import zlib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from stereotrack.errors import InvalidInputError
from stereotrack.recording.pieces import list_pieces

__all__ = ["MCAP_MAGIC", "Recording", "RobotTrace", "read_recording"]

MCAP_MAGIC = b"\x89MCAP0\r\n"


@dataclass(frozen=True)
class RobotTrace:
    """One robot's ``/R/cycle`` and ``/R/rsi`` messages as arrays (NaN: null)."""

    role: str
    t_s: np.ndarray
    ipoc: np.ndarray
    q_measured_rad: np.ndarray
    q_command_rad: np.ndarray
    pointing_error_deg: np.ndarray
    clamps: tuple[tuple[str, ...], ...]
    watchdog: tuple[str | None, ...]
    reply_latency_us: np.ndarray
    """Per /R/rsi message (NaN: not answered); empty for a simulator run."""
    robot_delay: np.ndarray
    lost_total: np.ndarray
    cycles: list[dict[str, Any]] = field(repr=False, default_factory=list)
    """The cycle messages themselves (for fields the arrays do not carry)."""
    image_pointing_error_deg: np.ndarray = field(default_factory=lambda: np.zeros(0))
    """Per /R/cycle message, the pointing error the picture shows (NaN: none at that cycle)."""


@dataclass(frozen=True)
class Recording:
    path: Path
    messages: dict[str, list[tuple[int, dict[str, Any]]]]
    """Topic -> (log time [ns], message) in file order."""
    schemas: dict[str, tuple[str, str]]
    """Topic -> (schema name, schema encoding)."""
    metadata: dict[str, dict[str, str]]
    complete: bool
    """The file ended with its footer (else it was cut off: read up to the last chunk)."""
    cut_reason: str | None = None
    pieces: tuple[Recording, ...] = field(default=(), repr=False)
    """A folder of pieces: each piece as read (empty: one file)."""
    size_bytes: int = 0
    """The file's size (a folder: its pieces' sum)."""

    def counts(self) -> dict[str, int]:
        return {t: len(m) for t, m in sorted(self.messages.items())}

    def roles(self) -> list[str]:
        return [t[1:-len("/cycle")] for t in sorted(self.messages) if t.endswith("/cycle")]

    def json_metadata(self, name: str) -> Any:
        """The JSON of a metadata record's ``json`` value (None: absent)."""
        text = self.metadata.get(name, {}).get("json")
        return None if text is None else json.loads(text)

    def trace(self, role: str) -> RobotTrace:
        cycles = [m for _, m in self.messages.get(f"/{role}/cycle", [])]
        rsi = [m for _, m in self.messages.get(f"/{role}/rsi", [])]
        n = next((len(m["q_measured_rad"]) for m in cycles if m.get("q_measured_rad")), 0)
        return RobotTrace(
            role, _array([m["t_s"] for m in cycles]), _array([m["ipoc"] for m in cycles]),
            _matrix([m.get("q_measured_rad") for m in cycles], n),
            _matrix([m.get("q_command_rad") for m in cycles], n),
            _array([m.get("pointing_error_deg") for m in cycles]),
            tuple(tuple(m.get("clamps") or ()) for m in cycles),
            tuple(m.get("watchdog") for m in cycles),
            _array([m.get("reply_latency_us") for m in rsi]),
            _array([m.get("robot_delay") for m in rsi]),
            _array([m.get("lost_total") for m in rsi]), cycles,
            _array([m.get("image_pointing_error_deg") for m in cycles]))


def _array(values: list[Any]) -> np.ndarray:
    return np.array([math.nan if v is None else float(v) for v in values], dtype=float)


def _matrix(rows: list[Any], n: int) -> np.ndarray:
    out = np.full((len(rows), n), math.nan)
    for k, r in enumerate(rows):
        if r:
            out[k] = [math.nan if v is None else v for v in r]
    return out


def read_recording(path: str | Path, topics: set[str] | None = None) -> Recording:
    """Every message (of ``topics``; None: all) of a file or a folder of pieces, decoded
    (module docstring)."""
    path = Path(path)
    if path.is_dir():
        return _read_pieces(path, topics)
    if not path.is_file():
        raise InvalidInputError("recording", "an MCAP file or a folder of pieces",
                                f"{path} (no such file)")
    return _read_file(path, topics)


def _read_pieces(folder: Path, topics: set[str] | None) -> Recording:
    found = list_pieces(folder)
    if not found:
        raise InvalidInputError("recording", f"a folder of pieces ({folder.name}_0.mcap, ...)",
                                f"{folder}/ (no pieces in it)")
    pieces = tuple(_read_file(p, topics) for _, p in found)
    messages: dict[str, list[tuple[int, dict[str, Any]]]] = {}
    schemas: dict[str, tuple[str, str]] = {}
    metadata: dict[str, dict[str, str]] = {}
    for piece in pieces:
        for topic, msgs in piece.messages.items():
            messages.setdefault(topic, []).extend(msgs)
        schemas.update(piece.schemas)
        metadata.update({k: v for k, v in piece.metadata.items() if k != "piece"})
    indexes = [k for k, _ in found]
    missing = sorted(set(range(indexes[-1] + 1)) - set(indexes))
    cut = next((f"{p.path.name}: {p.cut_reason}" for p in pieces if p.cut_reason), None)
    if missing:
        cut = f"piece(s) {', '.join(map(str, missing))} missing" + (f"; {cut}" if cut else "")
    return Recording(folder, messages, schemas, metadata,
                     all(p.complete for p in pieces) and not missing, cut, pieces,
                     sum(p.size_bytes for p in pieces))


def _not_mcap(path: Path) -> None:
    """Raise unless ``path`` begins with MCAP's magic."""
    with open(path, "rb") as f:
        head = f.read(len(MCAP_MAGIC))
    if head == MCAP_MAGIC:
        return
    what = (f"{len(head)} bytes: not an MCAP file (shorter than MCAP's 8-byte magic)"
            if len(head) < 8 else "a file whose first 8 bytes are not MCAP's magic: not an "
            "MCAP file")
    raise InvalidInputError(str(path), "an MCAP recording", what)


def _read_file(path: Path, topics: set[str] | None) -> Recording:
    from mcap.exceptions import McapError
    from mcap.records import Channel, Footer, Header, Message, Metadata, Schema
    from mcap.stream_reader import StreamReader

    _not_mcap(path)
    size = path.stat().st_size
    schemas: dict[int, tuple[str, str]] = {}
    channels: dict[int, tuple[str, int, str]] = {}
    messages: dict[str, list[tuple[int, dict[str, Any]]]] = {}
    metadata: dict[str, dict[str, str]] = {}
    complete, cut = False, None
    records, header, good_end = 0, False, len(MCAP_MAGIC)
    """Records read besides the header; whether it was read; the byte after it."""
    with open(path, "rb") as f:
        reader = StreamReader(f, record_size_limit=1 << 30)
        try:
            for record in reader.records:
                if isinstance(record, Header):
                    header, good_end = True, f.tell()
                    continue
                records += 1
                if isinstance(record, Message):
                    topic, _, encoding = channels[record.channel_id]
                    if topics is not None and topic not in topics:
                        continue
                    messages.setdefault(topic, []).append(
                        (record.log_time, _decode(encoding, record.data, topic)))
                elif isinstance(record, Channel):
                    channels[record.id] = (record.topic, record.schema_id,
                                           record.message_encoding)
                elif isinstance(record, Schema):
                    schemas[record.id] = (record.name, record.encoding)
                elif isinstance(record, Metadata):
                    metadata[record.name] = dict(record.metadata)
                elif isinstance(record, Footer):
                    complete = True
        except McapError as exc:
            cut = f"{type(exc).__name__}: {exc}"
        except (struct.error, EOFError, ValueError, zlib.error, KeyError) as exc:
            cut = f"{type(exc).__name__}: {exc}"
        except Exception as exc:  # noqa: BLE001 - zstd's and lz4's own errors on a cut chunk
            if type(exc).__module__.split(".")[0] not in ("zstandard", "lz4", "_lz4"):
                raise
            cut = f"{type(exc).__name__}: {exc}"
    if cut is not None and records == 0:
        first = "MCAP header" if header else "MCAP magic"
        what = (f"{first}, then the file ends at byte {good_end} (cut off before its first "
                "record)" if good_end >= size else f"{first} then garbage at byte {good_end}")
        raise InvalidInputError(str(path), "an MCAP recording",
                                f"{what} ({cut.split(':')[0]})")
    topic_schemas = {topic: schemas.get(sid, ("", "")) for topic, sid, _ in channels.values()}
    return Recording(path, messages, topic_schemas, metadata, complete and cut is None, cut,
                     size_bytes=size)


def _decode(encoding: str, data: bytes, topic: str) -> dict[str, Any]:
    if encoding != "json":
        raise InvalidInputError(f"recording topic {topic}", "JSON-encoded messages",
                                repr(encoding))
    return json.loads(data)
