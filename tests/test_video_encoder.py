"""The H.264 encoder: every frame out at once (zero latency), decodable, its stamp read back;
key frames first, every keyint and on request; a new bitrate or size takes effect with a key
frame; the bitrate is held near its target; bad settings refused."""

from __future__ import annotations

import numpy as np
import pytest

from stereotrack.errors import InvalidInputError
from stereotrack.video import VideoFrame, read_stamp, stamp

av = pytest.importorskip("av")
pytest.importorskip("cv2")


def _frames(n, size=(320, 240), eyes=2):
    w, h = size
    import cv2

    noise = np.random.default_rng(0).integers(0, 256, (h, w + 4 * n, 3), dtype=np.uint8)
    base = cv2.GaussianBlur(noise, (0, 0), 2.0)  # a camera's texture, not white noise
    for i in range(1, n + 1):
        e = tuple(np.ascontiguousarray(base[:, 4 * i:4 * i + w]) for _ in range(eyes))
        stamp(e[0], i, 10.0 + i / 30)
        yield VideoFrame(i, 10.0 + i / 30, e)


def test_frames_in_order_key_frames_where_asked_and_changes_take_effect():
    from stereotrack.video.encoder import H264Encoder

    enc = H264Encoder((640, 240), fps=30, bitrate_bps=1e6, keyint_s=1.0)
    dec = av.CodecContext.create("h264", "r")
    keys, read, sizes = [], [], []
    for f in _frames(90):
        if f.seq == 45:
            enc.request_key_frame()
        if f.seq == 50:
            enc.bitrate_bps = 3e5
        if f.seq == 70:
            enc.output_size_px = (320, 120)
        out = enc.encode(f)
        assert len(out) == 1 and out[0].seq == f.seq and out[0].pts == round(f.t_capture_s * 9e4)
        keys += [f.seq] if out[0].key else []
        sizes.append(len(out[0].data))
        for pic in dec.decode(av.Packet(out[0].data)):
            a = pic.to_ndarray(format="rgb24")
            assert a.shape[1::-1] == out[0].size_px
            read.append(read_stamp(a, eyes=2))
    assert keys == [1, 31, 45, 50, 70]  # first, keyint (1 s), on request, new bitrate, new size
    assert [r and r[0] for r in read] == list(range(1, 91))
    kbit = [8 * sum(sizes[a:b]) / ((b - a) / 30) / 1e3 for a, b in ((5, 45), (52, 70))]
    assert 500 < kbit[0] < 1500 and kbit[1] < 0.6 * kbit[0], kbit
    assert enc.frames == 90 and enc.key_frames == 5


def test_bad_settings_are_refused():
    from stereotrack.video.encoder import H264Encoder

    for kw in ({"output_size_px": (641, 480)}, {"fps": 0.0}, {"bitrate_bps": float("nan")},
               {"bitrate_bps": 1.0}):
        args = {"output_size_px": (640, 480), "fps": 30.0, "bitrate_bps": 1e6, **kw}
        with pytest.raises(InvalidInputError):
            H264Encoder(**args)
