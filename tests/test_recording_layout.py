"""The shipped Foxglove layout: what ``foxglove.layouts`` builds, and every topic and field it
plots exists in the recording's schemas."""

from __future__ import annotations

import re

import pytest

from stereotrack.recording.layout import layout, shipped_layout
from stereotrack.recording.schemas import SCHEMAS, TOPIC_SCHEMAS


def _strings(obj):
    if isinstance(obj, dict):
        for v in obj.values():
            yield from _strings(v)
    elif isinstance(obj, list):
        for v in obj:
            yield from _strings(v)
    elif isinstance(obj, str):
        yield obj


def test_the_shipped_file_is_the_built_layout():
    pytest.importorskip("foxglove.layouts")
    assert shipped_layout() == layout()


def test_every_plotted_topic_and_field_is_recorded():
    seen = 0
    for text in _strings(shipped_layout()):
        m = re.fullmatch(r"(/[a-z_/]+)(?:\.([a-z_]+)(?:\[\d+\])?)?", text)
        if m is None or text.count("/") < 1 or text in ("world",):
            continue
        topic, fieldname = m.groups()
        assert topic in TOPIC_SCHEMAS, text
        if fieldname is not None:
            assert fieldname in SCHEMAS[TOPIC_SCHEMAS[topic]]["properties"], text
        seen += 1
    assert seen >= 10
