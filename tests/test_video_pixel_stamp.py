"""The pixel stamp: written and read back exactly, through H.264 at a low quality, and refused
(None) when damaged; frames of the wrong shape refused."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from stereotrack.errors import InvalidInputError
from stereotrack.video import VideoFrame, read_stamp, stamp


@settings(max_examples=50, deadline=None)
@given(seq=st.integers(0, 2**32 - 1), t_us=st.integers(0, 10**13),
       w=st.sampled_from([160, 320, 640, 1280]))
def test_the_stamp_reads_back_exactly(seq, t_us, w):
    img = np.random.default_rng(seq % 97).integers(0, 256, (w * 3 // 4, w, 3), dtype=np.uint8)
    stamp(img, seq, t_us * 1e-6)
    assert read_stamp(img) == (seq, t_us * 1e-6)


def test_the_stamp_survives_h264_and_a_damaged_one_is_refused():
    av = pytest.importorskip("av")
    enc = av.CodecContext.create("libx264", "w")
    enc.width, enc.height, enc.pix_fmt = 640, 480, "yuv420p"
    enc.options = {"preset": "ultrafast", "tune": "zerolatency", "crf": "40"}
    dec = av.CodecContext.create("h264", "r")
    read = []
    for i in range(20):
        img = np.random.default_rng(i).integers(0, 256, (480, 640, 3), dtype=np.uint8)
        stamp(img, i + 1, 100.0 + 0.04 * i)
        for p in enc.encode(av.VideoFrame.from_ndarray(img, format="rgb24")):
            read += [read_stamp(f.to_ndarray(format="rgb24")) for f in dec.decode(p)]
    for p in enc.encode(None):
        read += [read_stamp(f.to_ndarray(format="rgb24")) for f in dec.decode(p)]
    assert read == [(i + 1, pytest.approx(100.0 + 0.04 * i, abs=1e-6)) for i in range(20)]
    img = np.zeros((480, 640, 3), np.uint8)
    stamp(img, 7, 1.0)
    img[0:10, 0:10] = 255 - img[0:10, 0:10]  # one bit flipped
    assert read_stamp(img) is None
    assert read_stamp(np.zeros((480, 640, 3), np.uint8)) is None
    assert read_stamp(np.full((480, 640, 3), 255, np.uint8)) is None
    # side by side, scaled to half
    cv2 = pytest.importorskip("cv2")
    eyes = [np.random.default_rng(k).integers(0, 256, (480, 640, 3), dtype=np.uint8)
            for k in range(2)]
    stamp(eyes[0], 99, 5.5)
    sbs = cv2.resize(np.concatenate(eyes, axis=1), (640, 240), interpolation=cv2.INTER_AREA)
    assert read_stamp(sbs, eyes=2) == (99, 5.5)


def test_bad_input_is_refused():
    with pytest.raises(InvalidInputError):
        stamp(np.zeros((4, 100, 3), np.uint8), 1, 0.0)
    with pytest.raises(InvalidInputError):
        stamp(np.zeros((480, 640, 3), np.uint8), -1, 0.0)
    with pytest.raises(InvalidInputError):
        VideoFrame(1, 0.0, (np.zeros((4, 4, 3), np.uint8), np.zeros((4, 5, 3), np.uint8)))
    with pytest.raises(InvalidInputError):
        VideoFrame(1, float("nan"), (np.zeros((4, 4, 3), np.uint8),))
    f = VideoFrame(1, 0.0, (np.zeros((4, 6, 3), np.uint8),) * 2)
    assert f.size_px == (6, 4) and f.side_by_side().shape == (4, 12, 3)
