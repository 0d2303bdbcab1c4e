"""The link's payloads: round trips, the schema as the contract, malformed and foreign ones
refused with their kind."""

from __future__ import annotations

import json
import math
import struct

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

pytest.importorskip("jsonschema")

from stereotrack.remote.codec import (  # noqa: E402
    CellState,
    CellStatus,
    ImageFrame,
    LinkQuality,
    MessageDroppedError,
    SetPoint,
    StationView,
    decode,
    encode,
    encode_compact,
)
from stereotrack.remote.keys import link_keys  # noqa: E402
from stereotrack.remote.schemas import SCHEMAS  # noqa: E402

CELL = "paper-lab"
finite = st.floats(-1e6, 1e6, allow_nan=False, allow_infinity=False)
JPEG = b"\xff\xd8\xff\xe0" + bytes(100)


def setpoint(seq=1, v=(0.1, 0.0, -0.2), enabled=True, t=12.5, b=0.15):
    return SetPoint(CELL, seq, t, v, enabled, StationView(b, 5.0, 0.02, 180.0))


def status(seq=3):
    return CellStatus(CELL, seq, 100.0, "stopped", "stale", 0.12, 4, ("follower: late",), 17,
                      99.5, 2, LinkQuality(0.2, -3.0, 0.15, 12.0, 0.03,
                                           {"malformed": 1, "foreign": 0, "stale": 2,
                                            "out_of_sequence": 5}))


@settings(max_examples=60, deadline=None)
@given(seq=st.integers(1, 2**40), v=st.tuples(finite, finite, finite), enabled=st.booleans(),
       t=finite, b=st.one_of(st.none(), finite))
def test_setpoint_round_trip(seq, v, enabled, t, b):
    sp = setpoint(seq, v, enabled, t, b)
    assert decode("setpoint", encode(sp), CELL) == sp


@settings(max_examples=30, deadline=None)
@given(q=st.lists(finite, min_size=6, max_size=6), p=st.one_of(
    st.none(), st.tuples(finite, finite, finite)))
def test_state_round_trip(q, p):
    s = CellState(CELL, 7, 1.0, tuple(q), tuple(reversed(q)), p)
    assert decode("state", encode(s), CELL) == s


def test_status_and_image_round_trip_and_validate_against_their_schemas():
    from jsonschema import Draft202012Validator

    st_ = status()
    assert decode("status", encode(st_), CELL) == st_
    img = ImageFrame(CELL, 9, 5.0, 4.9, 320, 240, JPEG)
    payload = encode(img)
    assert decode("image", payload, CELL) == img
    (n,) = struct.unpack(">I", payload[:4])
    for kind, doc in (("status", json.loads(encode(st_))), ("setpoint", json.loads(
            encode(setpoint()))), ("image", json.loads(payload[4:4 + n]))):
        Draft202012Validator.check_schema(SCHEMAS[kind])
        Draft202012Validator(SCHEMAS[kind]).validate(doc)


def test_a_nan_is_sent_as_null_where_allowed_and_refused_where_not():
    st_ = CellStatus(**{**status().__dict__, "pointing_error_deg": math.nan})
    assert decode("status", encode(st_), CELL).pointing_error_deg is None
    with pytest.raises(MessageDroppedError) as e:
        decode("setpoint", encode(setpoint(v=(math.nan, 0.0, 0.0))), CELL)
    assert e.value.kind == "malformed"


def _doc(**change):
    d = json.loads(encode(setpoint()))
    d.update(change)
    return json.dumps(d).encode()


@pytest.mark.parametrize("payload", [
    b"", b"\xff\xfe", b"not json", b"[1, 2, 3]", b'{"schema": "stereotrack.remote.setpoint/1"',
    b'{"schema": "stereotrack.remote.setpoint/1", "cell": "paper-lab", "seq": NaN}',
    _doc(seq=0), _doc(seq=1.5), _doc(seq="1"), _doc(v_world_m_s=[0, 0]),
    _doc(v_world_m_s=[0, 0, "x"]), _doc(enabled=1), _doc(t_send_s=None), _doc(link={}),
    _doc(t_send_s=float("inf")),
])
def test_malformed_setpoints_are_refused_as_malformed(payload):
    with pytest.raises(MessageDroppedError) as e:
        decode("setpoint", payload, CELL)
    assert e.value.kind == "malformed"


@pytest.mark.parametrize("payload", [
    _doc(cell="other-cell"), _doc(schema="stereotrack.remote.setpoint/2"),
    _doc(schema="something.else"), json.dumps({"hello": "world"}).encode(),
    encode(status()),
])
def test_foreign_messages_are_refused_as_foreign(payload):
    with pytest.raises(MessageDroppedError) as e:
        decode("setpoint", payload, CELL)
    assert e.value.kind == "foreign"


def test_extra_properties_are_ignored():
    assert decode("setpoint", _doc(extra={"a": 1}), CELL) == setpoint()


@pytest.mark.parametrize("payload", [
    b"", b"\x00\x00\x00", struct.pack(">I", 10**6) + b"{}",
    encode(ImageFrame(CELL, 1, 0.0, 0.0, 8, 8, b"GIF89a")),
    encode(ImageFrame(CELL, 1, 0.0, 0.0, 4, 8, JPEG)),
])
def test_malformed_images_are_refused(payload):
    with pytest.raises(MessageDroppedError) as e:
        decode("image", payload, CELL)
    assert e.value.kind == "malformed"


def test_key_expressions_and_bad_cell_names():
    from stereotrack.errors import InvalidInputError

    keys = link_keys(CELL)
    assert keys.setpoint == "stereotrack/paper-lab/station/setpoint"
    assert keys.image == "stereotrack/paper-lab/cell/image"
    for bad in ("", "a/b", "a*", "x" * 65):
        with pytest.raises(InvalidInputError):
            link_keys(bad)


def test_the_documented_schemas_are_those_of_the_code():
    from pathlib import Path

    docs = Path(__file__).resolve().parents[1] / "docs" / "remote"
    for kind, schema in SCHEMAS.items():
        assert json.loads((docs / f"{kind}.schema.json").read_text()) == schema, (
            f"docs/remote/{kind}.schema.json is out of date: regenerate it from "
            "stereotrack.remote.schemas.SCHEMAS")


@settings(max_examples=60, deadline=None)
@given(seq=st.integers(1, 2**40), v=st.tuples(finite, finite, finite), enabled=st.booleans(),
       t=finite, b=st.one_of(st.none(), finite), age=st.one_of(st.none(), finite))
def test_compact_setpoint_round_trip_and_size(seq, v, enabled, t, b, age):
    sp = SetPoint(CELL, seq, t, v, enabled, StationView(b, 5.0, 0.02, age))
    payload = encode_compact(sp)
    assert decode("setpoint", payload, CELL) == sp
    assert len(payload) < 0.5 * len(encode(sp))


def _compact():
    return encode_compact(setpoint()), len(CELL)


@pytest.mark.parametrize("damage, kind", [
    (lambda p, n: p[:-1], "malformed"),                                  # short
    (lambda p, n: p + b"\x00", "malformed"),                             # long
    (lambda p, n: p[:3], "malformed"),                                   # header only
    (lambda p, n: p[:3] + b"\x02" + p[4:], "foreign"),                   # another version
    (lambda p, n: p[:5] + b"other-lab" + p[5 + n:], "foreign"),          # another cell
    (lambda p, n: p[:5 + n] + bytes(8) + p[5 + n + 8:], "malformed"),   # seq 0
    (lambda p, n: p[:5 + n + 16] + struct.pack(">d", math.nan) + p[5 + n + 24:], "malformed"),
    (lambda p, n: p[:5 + n + 40] + b"\x80" + p[5 + n + 41:], "malformed"),  # unknown flag
    (lambda p, n: p[:5 + n + 57] + struct.pack(">d", 1.5) + p[5 + n + 65:], "malformed"),  # loss
])
def test_compact_setpoint_damaged_is_refused_with_its_kind(damage, kind):
    p, n = _compact()
    with pytest.raises(MessageDroppedError) as e:
        decode("setpoint", damage(p, n), CELL)
    assert e.value.kind == kind
