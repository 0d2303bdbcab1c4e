"""The camera's keys in the cell file: the stereo rig, the video's frame rate; a mono file as
before; mistakes with their key and line."""

from __future__ import annotations

import pytest

from stereotrack.cell.cell_file import CellFileError, default_cell_file, parse_cell_file

BASE = ('[follower]\nrobot_ip = "10.0.0.2"\n[leader]\nrobot_ip = "10.0.0.3"\nport = 49153\n'
        'base_xyz_m = [3.8, 0.0, 2.6]\nbase_rpy_deg = [180.0, 0.0, 180.0]\n')
CAMERA = ('[follower.camera]\nframe = "tool0"\nfps = 25.0\n[follower.camera.intrinsics]\n'
          'width_px = 640\nheight_px = 480\nfx_px = 500.0\nfy_px = 500.0\ncx_px = 319.5\n'
          'cy_px = 239.5\n')


def problems(text):
    with pytest.raises(CellFileError) as info:
        parse_cell_file(text, "t.toml")
    return {(p.key, p.line): p.message for p in info.value.problems}


def test_a_mono_file_stays_mono():
    cell = parse_cell_file(BASE)
    assert cell.stereo is None and cell.camera.fps == 30.0
    cell = parse_cell_file(BASE + CAMERA)
    assert cell.stereo is None and cell.camera.fps == 25.0
    assert (cell.intrinsics.width_px, cell.intrinsics.height_px) == (640, 480)


def test_the_shipped_file_is_a_stereo_rig():
    cell = default_cell_file()
    assert cell.stereo is not None and cell.stereo.baseline_m == 0.12
    assert cell.stereo.right == cell.intrinsics


def test_a_stereo_rig_with_its_own_right_eye():
    text = BASE + CAMERA + ('[follower.camera.stereo]\nbaseline_m = 0.065\n'
                            '[follower.camera.stereo.right]\nfx_px = 502.0\ncx_px = 321.0\n'
                            'distortion = [0.01, 0.0, 0.0, 0.0, 0.0]\n')
    cell = parse_cell_file(text)
    s = cell.stereo
    assert s.baseline_m == 0.065
    assert (s.right.fx_px, s.right.fy_px, s.right.cx_px, s.right.cy_px) == (502.0, 500.0, 321.0,
                                                                           239.5)
    assert s.right.distortion[0] == 0.01 and s.right.width_px == 640
    assert s.right.roll_deg == cell.intrinsics.roll_deg


def test_mistakes_are_reported_with_key_and_line():
    text = BASE + CAMERA.replace("fps = 25.0", "fps = 0") + (
        '[follower.camera.stereo]\nbaseline_m = 120\n'
        '[follower.camera.stereo.right]\nfx_px = -3.0\nwidth_px = 320\n')
    lines = text.splitlines()

    def line_of(s):
        return next(i for i, t in enumerate(lines, 1) if t.startswith(s))

    found = problems(text)
    assert "expected a number in (0, 240]" in found[("follower.camera.fps", line_of("fps ="))]
    msg = found[("follower.camera.stereo.baseline_m", line_of("baseline_m"))]
    assert "millimetres" in msg and "120" in msg
    assert "(0, 100000]" in found[("follower.camera.stereo.right.fx_px", line_of("fx_px = -3"))]
    assert "unknown key" in found[("follower.camera.stereo.right.width_px",
                                   line_of("width_px = 320"))]


def test_a_stereo_table_without_baseline_is_refused():
    found = problems(BASE + CAMERA + '[follower.camera.stereo]\n')
    ((key, line), msg), = found.items()
    assert key == "follower.camera.stereo.baseline_m" and "got none" in msg
    assert line == (BASE + CAMERA).count("\n") + 1
    found = problems(BASE + CAMERA + '[follower.camera.stereo]\nbaseline_m = "wide"\n')
    assert "finite number" in found[("follower.camera.stereo.baseline_m",
                                     (BASE + CAMERA).count("\n") + 2)]
