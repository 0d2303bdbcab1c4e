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


def test_calibrate_live_takes_any_camera_the_video_takes(tmp_path):
    """``cell calibrate --live --camera``: a video file (as a device would be) at the cell
    file's camera size (the shipped rig is stereo: one side-by-side picture), its left eye;
    another size is one clear line; a MODULE:FACTORY giving a camera source is wrapped too."""
    pytest.importorskip("cv2")
    import sys
    import types

    from test_video_opencv_source import write_video

    from stereotrack.calibration.image_source import CameraImages
    from stereotrack.cell.cell_file import default_cell_file
    from stereotrack.cli.cell_calibrate_live import _camera
    from stereotrack.errors import InvalidInputError
    from stereotrack.video.synthetic_source import SyntheticSource

    cell = default_cell_file()
    w, h = cell.intrinsics.width_px, cell.intrinsics.height_px
    good = write_video(tmp_path / "cam.avi", (2 * w, h), n=3)
    images = _camera(str(good), cell)
    try:
        assert isinstance(images, CameraImages) and images.source.size_px == (w, h)
        assert images.eye == 0
    finally:
        images.close()
    small = write_video(tmp_path / "small.avi", (320, 240), n=2)
    with pytest.raises(InvalidInputError, match=r"--camera.*gives 320x240"):
        _camera(str(small), cell)
    with pytest.raises(InvalidInputError, match="--camera"):
        _camera(str(tmp_path / "missing.avi"), cell)
    plugin = types.ModuleType("calib_cam_plugin")
    plugin.make = lambda cell: SyntheticSource(size_px=(320, 240), eyes=1, fps=30.0)
    sys.modules["calib_cam_plugin"] = plugin
    try:
        images = _camera("calib_cam_plugin:make", cell)
        assert isinstance(images, CameraImages)
        images.close()
    finally:
        del sys.modules["calib_cam_plugin"]
