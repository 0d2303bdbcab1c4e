"""One camera source from one string: each kind of spec, the cell file's camera as the default
size, eyes and rate, and every wrong spec refused with what was given."""

from __future__ import annotations

import textwrap

import cv2
import numpy as np
import pytest

from stereotrack.cell.cell_file import default_cell_file, parse_cell_file
from stereotrack.video.open_source import open_source
from stereotrack.video.opencv_source import OpenCVSource
from stereotrack.video.plugin_source import PluginSource
from stereotrack.video.simulated_source import SimulatedSource
from stereotrack.video.source_errors import CameraSourceError

MONO_VGA = ('[follower]\nrobot_ip = "10.0.0.2"\n[follower.camera]\nfps = 15.0\n'
            '[follower.camera.intrinsics]\nwidth_px = 320\nheight_px = 240\nfx_px = 300.0\n'
            'fy_px = 300.0\ncx_px = 159.5\ncy_px = 119.5\n'
            '[leader]\nrobot_ip = "10.0.0.3"\nport = 49153\n'
            'base_xyz_m = [3.8, 0.0, 2.6]\nbase_rpy_deg = [180.0, 0.0, 180.0]\n')


def video(path, size_px, n=5):
    out = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"MJPG"), 30.0, size_px)
    for k in range(n):
        out.write(np.full((size_px[1], size_px[0], 3), 30 * k, np.uint8))
    out.release()
    return str(path)


def test_a_file_at_the_cell_files_size_plays(tmp_path):
    path = video(tmp_path / "v.avi", (320, 240))
    with open_source(path, cell=parse_cell_file(MONO_VGA)) as src:
        assert isinstance(src, OpenCVSource)
        assert (src.eyes, src.size_px, src.fps) == (1, (320, 240), 15.0)
        assert src.read(20.0) is not None


def test_a_file_of_another_size_than_the_cell_files_is_refused(tmp_path):
    path = video(tmp_path / "v.avi", (640, 480))
    with pytest.raises(CameraSourceError, match="gives 640x480.*320x240"):
        open_source(path, cell=parse_cell_file(MONO_VGA))


def test_a_stereo_cell_reads_one_device_side_by_side(tmp_path):
    path = video(tmp_path / "sbs.avi", (640, 240))
    with open_source(path, size_px=(320, 240), cell=default_cell_file()) as src:
        assert (src.eyes, src.size_px) == (2, (320, 240))
        f = src.read(20.0)
        assert f is not None and len(f.eyes) == 2


def test_a_plugin_spec(tmp_path, monkeypatch):
    (tmp_path / "specplug.py").write_text(textwrap.dedent('''
        import numpy as np
        def cam(size_px=(64, 48)):
            return lambda: np.zeros((size_px[1], size_px[0], 3), np.uint8)
    '''))
    monkeypatch.syspath_prepend(str(tmp_path))
    with open_source("specplug:cam", size_px=(96, 64)) as src:
        assert isinstance(src, PluginSource) and src.size_px == (96, 64)
        assert src.read(20.0).size_px == (96, 64)


def test_simulated_takes_the_cell_files_rig():
    with open_source("simulated", size_px=(160, 120), fps=10.0) as src:
        assert isinstance(src, SimulatedSource)
        assert (src.eyes, src.size_px, src.fps) == (2, (160, 120), 10.0)


def test_synthetic_is_the_test_pattern_or_says_it_is_missing():
    try:
        src = open_source("synthetic", size_px=(320, 240), eyes=1)
    except CameraSourceError as exc:
        assert "synthetic source is not in this installation" in str(exc)
        return
    with src:
        assert (src.eyes, src.size_px) == (1, (320, 240))
        assert src.read(20.0) is not None


@pytest.mark.parametrize(("spec", "match"), [
    ("/dev/video63", "/dev/video63"),
    ("7", "/dev/video7"),
    ("3,4", "/dev/video3"),
    ("no-such-thing.mp4", "no such device or file; expected one of simulated"),
    ("", "expected one of"),
    ("a,b,c", "expected one of"),
    ("nosuchmodule_q:factory", "cannot import"),
])
def test_wrong_specs_are_refused_naming_them(spec, match):
    with pytest.raises(CameraSourceError, match=match):
        open_source(spec)


def test_wrong_sizes_and_eyes_are_refused():
    with pytest.raises(CameraSourceError, match="size"):
        open_source("simulated", size_px=(4, 4))
    with pytest.raises(CameraSourceError, match="eyes"):
        open_source("simulated", eyes=3)
