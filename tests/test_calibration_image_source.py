"""Calibration's pictures from a camera source: ``take`` keeps the first frame captured after
it was asked, one eye of it; a camera that stops is a clear error."""

from __future__ import annotations

import time

import cv2
import numpy as np
import pytest

from stereotrack.calibration.image_source import CameraImages, ImageSource
from stereotrack.errors import InvalidInputError
from stereotrack.video.opencv_source import OpenCVSource


def video(path, n):
    out = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"MJPG"), 30.0, (640, 240))
    for k in range(n):
        img = np.zeros((240, 640, 3), np.uint8)
        img[:, :320] = 20 * k
        img[:, 320:] = 255 - 20 * k
        out.write(img)
    out.release()
    return str(path)


def test_take_keeps_a_frame_captured_after_it_was_asked(tmp_path):
    src = OpenCVSource([video(tmp_path / "v.avi", 10)], eyes=2, realtime=False)
    images: ImageSource = CameraImages(src, eye=1)
    q_f, q_l = np.zeros(6), np.ones(6)
    time.sleep(0.2)  # frames queue up meanwhile: they were taken before the call
    t_asked = time.perf_counter()
    images.take("p0", q_f, q_l)
    images.take("p1", q_f + 0.1, q_l)
    frames = images.frames()
    images.close()
    assert [f.name for f in frames] == ["p0", "p1"]
    assert frames[0].image.shape == (240, 320, 3)
    assert np.allclose(frames[1].q_follower_rad, 0.1) and np.allclose(frames[0].q_leader_rad, 1)
    # the right eye: 255 - 20 k, later frames darker; the queued ones were skipped
    k0 = (255 - frames[0].image.mean()) / 20
    k1 = (255 - frames[1].image.mean()) / 20
    assert k1 > k0 >= 1.5
    assert src.stats.t_last_frame_s >= t_asked


def test_a_camera_that_stops_is_a_clear_error(tmp_path):
    src = OpenCVSource([video(tmp_path / "v.avi", 2)], realtime=False)
    images = CameraImages(src, timeout_s=0.5)
    with pytest.raises(InvalidInputError, match="stopped delivering"):
        for k in range(4):
            images.take(f"p{k}", np.zeros(6), np.zeros(6))
    images.close()
    with pytest.raises(InvalidInputError, match="eye"):
        CameraImages(src, eye=1)
