"""Reading a recording back: every message decoded (JSON), the metadata, and whether the file
is complete.

The file is read front to back with the ``mcap`` library's stream reader, so that a file whose
writer was killed mid-run (no summary section, the last chunk cut) is read up to its last
complete chunk: :attr:`Recording.complete` is False then and :attr:`Recording.cut_reason` says
where reading stopped. A file that is not MCAP at all is an error
(:class:`~stereotrack.errors.InvalidInputError`).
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

__all__ = ["Recording", "RobotTrace", "read_recording"]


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
            _array([m.get("lost_total") for m in rsi]), cycles)


def _array(values: list[Any]) -> np.ndarray:
    return np.array([math.nan if v is None else float(v) for v in values], dtype=float)


def _matrix(rows: list[Any], n: int) -> np.ndarray:
    out = np.full((len(rows), n), math.nan)
    for k, r in enumerate(rows):
        if r:
            out[k] = [math.nan if v is None else v for v in r]
    return out


def read_recording(path: str | Path, topics: set[str] | None = None) -> Recording:
    """Every message (of ``topics``; None: all), decoded (module docstring)."""
    from mcap.exceptions import McapError
    from mcap.records import Channel, Footer, Message, Metadata, Schema
    from mcap.stream_reader import StreamReader

    path = Path(path)
    if not path.is_file():
        raise InvalidInputError("recording", "an MCAP file", f"{path} (no such file)")
    schemas: dict[int, tuple[str, str]] = {}
    channels: dict[int, tuple[str, int, str]] = {}
    messages: dict[str, list[tuple[int, dict[str, Any]]]] = {}
    metadata: dict[str, dict[str, str]] = {}
    complete, cut = False, None
    with open(path, "rb") as f:
        reader = StreamReader(f, record_size_limit=1 << 30)
        try:
            for record in reader.records:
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
            if "magic" in str(exc).lower() and not channels and not schemas:
                raise InvalidInputError("recording", "an MCAP file", f"{path}: {exc}") from None
            cut = f"{type(exc).__name__}: {exc}"
        except (struct.error, EOFError, ValueError, zlib.error, KeyError) as exc:
            cut = f"{type(exc).__name__}: {exc}"
        except Exception as exc:  # noqa: BLE001 - zstd's and lz4's own errors on a cut chunk
            if type(exc).__module__.split(".")[0] not in ("zstandard", "lz4", "_lz4"):
                raise
            cut = f"{type(exc).__name__}: {exc}"
    topic_schemas = {topic: schemas.get(sid, ("", "")) for topic, sid, _ in channels.values()}
    return Recording(path, messages, topic_schemas, metadata, complete and cut is None, cut)


def _decode(encoding: str, data: bytes, topic: str) -> dict[str, Any]:
    if encoding != "json":
        raise InvalidInputError(f"recording topic {topic}", "JSON-encoded messages",
                                repr(encoding))
    return json.loads(data)
