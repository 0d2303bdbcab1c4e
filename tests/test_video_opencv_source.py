"""The OpenCV camera source, fed from video files written here: frames in order, capture times
increasing, a side-by-side picture split into eyes, two files as a stereo pair; bad input: a
missing device, another resolution than asked, GStreamer without it, a file that ends."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from stereotrack.video.opencv_source import OpenCVSource, has_gstreamer
from stereotrack.video.source import CameraSource
from stereotrack.video.source_errors import CameraSourceError

N = 12
TIMEOUT_S = 20.0


def write_video(path, size_px, n=N, colour=lambda k, x: (20 * k, 20 * k, 20 * k)):
    """Frame k: its left half colour(k, 0), its right half colour(k, 1) (RGB)."""
    w, h = size_px
    out = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"MJPG"), 30.0, (w, h))
    assert out.isOpened()
    for k in range(n):
        img = np.zeros((h, w, 3), np.uint8)
        img[:, : w // 2] = colour(k, 0)
        img[:, w // 2:] = colour(k, 1)
        out.write(cv2.cvtColor(img, cv2.COLOR_RGB2BGR))
    out.release()
    return path


def read_all(src, n):
    frames = []
    while len(frames) < n:
        f = src.read(TIMEOUT_S)
        assert f is not None, f"frame {len(frames) + 1} of {n} never came"
        frames.append(f)
    return frames


def test_a_file_delivers_every_frame_in_order(tmp_path):
    path = write_video(tmp_path / "mono.avi", (320, 240))
    with OpenCVSource([str(path)], realtime=False) as src:
        assert isinstance(src, CameraSource)
        assert (src.eyes, src.size_px, src.fps) == (1, (320, 240), 30.0)
        frames = read_all(src, N)
        assert src.read(0.5) is None  # the end of the file: no frame, no error
        assert src.stats.ended and src.stats.frames == N
    assert [f.seq for f in frames] == list(range(1, N + 1))
    grey = [float(f.eyes[0].mean()) for f in frames]
    assert np.allclose(grey, [20 * k for k in range(N)], atol=3.0)
    t = [f.t_capture_s for f in frames]
    assert all(b > a for a, b in zip(t, t[1:], strict=False))


def test_a_side_by_side_picture_is_split_into_eyes(tmp_path):
    path = write_video(tmp_path / "sbs.avi", (640, 240),
                       colour=lambda k, x: (200, 30, 30) if x == 0 else (30, 30, 200))
    with OpenCVSource([str(path)], eyes=2, size_px=(320, 240), realtime=False) as src:
        assert (src.eyes, src.size_px) == (2, (320, 240))
        (f,) = read_all(src, 1)
    left, right = f.eyes
    assert left.shape == right.shape == (240, 320, 3)
    assert np.allclose(left[:, 8:-8].reshape(-1, 3).mean(axis=0), (200, 30, 30), atol=6)
    assert np.allclose(right[:, 8:-8].reshape(-1, 3).mean(axis=0), (30, 30, 200), atol=6)


def test_two_files_are_a_stereo_pair_grabbed_together(tmp_path):
    a = write_video(tmp_path / "l.avi", (320, 240))
    b = write_video(tmp_path / "r.avi", (320, 240), colour=lambda k, x: (255 - 20 * k,) * 3)
    with OpenCVSource([str(a), str(b)], realtime=False) as src:
        frames = read_all(src, N)
    for k, f in enumerate(frames):
        assert f.eyes[0].mean() == pytest.approx(20 * k, abs=3)
        assert f.eyes[1].mean() == pytest.approx(255 - 20 * k, abs=3)


def test_played_in_real_time_and_looped(tmp_path):
    path = write_video(tmp_path / "loop.avi", (320, 240), n=4)
    with OpenCVSource([str(path)], loop=True, fps=60.0) as src:
        frames = read_all(src, 10)  # more than the file holds: it starts over
    assert [f.seq for f in frames] == list(range(1, 11))
    assert frames[4].eyes[0].mean() == pytest.approx(0.0, abs=3)


def test_another_resolution_than_the_cell_files_is_refused(tmp_path):
    path = write_video(tmp_path / "vga.avi", (640, 480), n=2)
    with pytest.raises(CameraSourceError, match=r"gives 640x480.*is 1920x1440.*width_px") as e:
        OpenCVSource([str(path)], size_px=(1920, 1440))
    assert str(path) in str(e.value)


def test_a_missing_device_is_named():
    with pytest.raises(CameraSourceError, match="/dev/video57"):
        OpenCVSource([57])
    with pytest.raises(CameraSourceError, match="no such device or file"):
        OpenCVSource(["/nonexistent/camera.mp4"])


def test_a_file_opencv_cannot_decode_is_refused(tmp_path):
    bad = tmp_path / "noise.avi"
    bad.write_bytes(b"not a video" * 100)
    with pytest.raises(CameraSourceError, match="cannot open"):
        OpenCVSource([str(bad)])


@pytest.mark.skipif(has_gstreamer(), reason="this OpenCV has GStreamer")
def test_gstreamer_without_gstreamer_says_so():
    with pytest.raises(CameraSourceError, match="no GStreamer"):
        OpenCVSource(["gst:videotestsrc ! appsink"])


def test_bad_shapes_of_the_request_are_refused(tmp_path):
    path = write_video(tmp_path / "odd.avi", (320, 240), n=2)
    with pytest.raises(CameraSourceError, match="one device or two"):
        OpenCVSource([str(path)] * 3)
    with pytest.raises(CameraSourceError, match="eyes"):
        OpenCVSource([str(path), str(path)], eyes=1)
