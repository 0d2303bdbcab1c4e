"""Fast little-endian XCDR1 (plain CDR) encoders for the messages the bridge writes every cycle.

Cyclone's Python serializer walks the IDL type field by field (about 30 us for a JointState
here); these write the same bytes with a few ``struct`` calls (the byte-for-byte tests against
rosbags in tests/test_ros2_messages.py run through them). The encoding
(OMG DDS-XTypes 1.3, 7.4.1 "XCDR version 1"): the 4-byte encapsulation header ``00 01 00 00``
(CDR, little-endian), then the fields in order, each primitive aligned to its size (an 8-byte
double to 8) counted from the end of the header; a string is its uint32 length including the
terminating NUL, its UTF-8 bytes and the NUL; a sequence its uint32 count, then its elements.

Each encoder takes the message object (:mod:`stereotrack.ros2.messages`) and returns its bytes.
"""

from __future__ import annotations

import struct
from typing import Any

__all__ = ["float64_bytes", "joint_state_bytes", "point_stamped_bytes", "tf_message_bytes"]

_HEADER = b"\x00\x01\x00\x00"
_U32 = struct.Struct("<I")
_TIME = struct.Struct("<iI")
_D1 = struct.Struct("<d")
_D3 = struct.Struct("<3d")
_D7 = struct.Struct("<7d")
_ZEROS = bytes(8)


class _Out:
    """The body being written: its parts and its length (the alignment's origin)."""

    __slots__ = ("n", "parts")

    def __init__(self) -> None:
        self.parts: list[bytes] = [_HEADER]
        self.n = 0

    def align(self, a: int) -> None:
        r = -self.n % a
        if r:
            self.parts.append(_ZEROS[:r])
            self.n += r

    def u32(self, v: int) -> None:
        self.align(4)
        self.parts.append(_U32.pack(v))
        self.n += 4

    def string(self, s: str) -> None:
        b = s.encode("utf-8")
        self.u32(len(b) + 1)
        self.parts.append(b + b"\x00")
        self.n += len(b) + 1

    def header(self, h: Any) -> None:
        self.align(4)
        self.parts.append(_TIME.pack(h.stamp.sec, h.stamp.nanosec))
        self.n += 8
        self.string(h.frame_id)

    def doubles(self, packer: struct.Struct, *values: float) -> None:
        self.align(8)
        self.parts.append(packer.pack(*values))
        self.n += packer.size

    def double_seq(self, values: Any) -> None:
        k = len(values)
        self.u32(k)
        if k:
            self.align(8)
            self.parts.append(struct.pack(f"<{k}d", *values))
            self.n += 8 * k

    def bytes(self) -> bytes:
        return b"".join(self.parts)


def joint_state_bytes(msg: Any) -> bytes:
    out = _Out()
    out.header(msg.header)
    out.u32(len(msg.name))
    for name in msg.name:
        out.string(name)
    out.double_seq(msg.position)
    out.double_seq(msg.velocity)
    out.double_seq(msg.effort)
    return out.bytes()


def point_stamped_bytes(msg: Any) -> bytes:
    out = _Out()
    out.header(msg.header)
    p = msg.point
    out.doubles(_D3, p.x, p.y, p.z)
    return out.bytes()


def float64_bytes(msg: Any) -> bytes:
    return _HEADER + _D1.pack(msg.data)


def tf_message_bytes(msg: Any) -> bytes:
    out = _Out()
    out.u32(len(msg.transforms))
    for t in msg.transforms:
        out.header(t.header)
        out.string(t.child_frame_id)
        v, q = t.transform.translation, t.transform.rotation
        out.doubles(_D7, v.x, v.y, v.z, q.x, q.y, q.z, q.w)
    return out.bytes()
