"""The synthetic source: a CameraSource; each frame's stamp reads back (also through H.264); the
picture moves and compresses like a camera's (far smaller than noise, far larger than flat);
a held source returns None; bad settings refused."""

from __future__ import annotations

import numpy as np
import pytest

from stereotrack.errors import InvalidInputError
from stereotrack.video import CameraSource, read_stamp

pytest.importorskip("cv2")


def test_frames_are_stamped_moving_and_in_order():
    from stereotrack.video.synthetic_source import SyntheticSource

    with SyntheticSource((320, 240), eyes=2, fps=60.0) as src:
        assert isinstance(src, CameraSource)
        frames = [src.read(5.0) for _ in range(12)]
    assert all(f is not None for f in frames)
    seqs = [f.seq for f in frames]
    assert seqs == sorted(seqs) and len(set(seqs)) == 12
    for f in frames:
        assert f.size_px == (320, 240) and len(f.eyes) == 2
        assert read_stamp(f.side_by_side(), eyes=2) == (f.seq, pytest.approx(f.t_capture_s,
                                                                            abs=1e-6))
    ts = [f.t_capture_s for f in frames]
    assert all(b > a for a, b in zip(ts, ts[1:], strict=False))
    # the picture moves (below the stamp band) and the eyes differ
    a, b = frames[0].eyes[0][60:], frames[-1].eyes[0][60:]
    assert np.abs(a.astype(int) - b.astype(int)).mean() > 1.0
    assert not np.array_equal(frames[0].eyes[0][60:], frames[0].eyes[1][60:])


def test_it_compresses_like_a_picture():
    import cv2

    from stereotrack.video.synthetic_source import SyntheticSource

    f = SyntheticSource((640, 480), eyes=1).read(5.0)
    img = f.eyes[0]
    noise = np.random.default_rng(0).integers(0, 256, img.shape, dtype=np.uint8)
    flat = np.full_like(img, 128)
    size = [len(cv2.imencode(".jpg", x, [cv2.IMWRITE_JPEG_QUALITY, 80])[1])
            for x in (img, noise, flat)]
    assert 3 * size[2] < size[0] < size[1] / 3, size


def test_a_held_source_delivers_nothing_then_resumes():
    from stereotrack.video.synthetic_source import SyntheticSource

    src = SyntheticSource((160, 120), eyes=1, fps=30.0)
    first = src.read(5.0)
    src.hold()
    assert src.read(0.2) is None
    src.hold(False)
    again = src.read(5.0)
    assert again is not None and again.seq > first.seq
    src.close()
    assert src.read(1.0) is None


def test_bad_settings_are_refused():
    from stereotrack.video.synthetic_source import SyntheticSource

    for kw in ({"size_px": (100, 80)}, {"size_px": (321, 240)}, {"eyes": 3}, {"fps": 0.0}):
        with pytest.raises(InvalidInputError):
            SyntheticSource(**kw)
