"""The simulated stereo camera: both eyes rendered from the cell at the rig's baseline (the
target's parallax is fx b / Z), frames delivered at the joints given, a clean stop."""

from __future__ import annotations

import numpy as np
import pytest

from stereotrack.cell.cell_file import default_cell_file, parse_cell_file
from stereotrack.video.simulated_source import SimulatedSource, simulated_rig
from stereotrack.video.source import CameraSource
from stereotrack.video.source_errors import CameraSourceError

TIMEOUT_S = 180.0  # the first frame waits for the eyes' processes (import, compile)


def target_centroid(eye_rgb):
    r, g, b = (eye_rgb[..., k].astype(float) for k in range(3))
    # the target's red (0.90, 0.08, 0.08) under any shading, not the robot's orange
    rows, cols = np.nonzero((r > 60) & (g < 0.25 * r) & (b < 0.25 * r))
    assert rows.size > 20, "the target is not in the picture"
    return cols.mean(), rows.mean()


def expected_disparity_px(cell, rig, q_f, q_l):
    x, R = cell.follower_robot().camera_pose(q_f)
    xl, Rl = cell.leader_robot().camera_pose(q_l)
    p = xl + Rl @ np.asarray(cell.target_point_m)
    z = float((p - x) @ R[:, 2])
    return rig.eyes[0].fx_px * rig.baseline_m / z


def next_frame(src):
    f = src.read(TIMEOUT_S)
    assert f is not None, "no frame from the simulated camera"
    return f


@pytest.fixture(scope="module")
def cell():
    return default_cell_file()


def test_both_eyes_see_the_target_with_the_baselines_parallax(cell):
    q = (np.radians(cell.follower.start_deg), np.radians(cell.leader.start_deg))
    calls = []

    def joints():
        calls.append(1)
        return q

    with SimulatedSource(cell, joints, size_px=(640, 480)) as src:
        assert isinstance(src, CameraSource)
        assert (src.eyes, src.size_px, src.fps) == (2, (640, 480), 30.0)
        frames = [next_frame(src) for _ in range(3)]
        proc = [w[0] for w in src._workers]
    assert calls and not any(p.is_alive() for p in proc)  # stopped cleanly
    assert [f.seq for f in frames] == sorted({f.seq for f in frames})
    assert frames[0].t_capture_s < frames[1].t_capture_s < frames[2].t_capture_s
    left, right = frames[-1].eyes
    (ul, vl), (ur, vr) = target_centroid(left), target_centroid(right)
    want = expected_disparity_px(cell, src.rig, *q)
    assert want > 3.0
    assert ul - ur == pytest.approx(want, abs=1.5)
    assert vl == pytest.approx(vr, abs=1.0)
    # the eyes' overlay model agrees with the picture: the target's projection in each eye
    x, R = cell.follower_robot().camera_pose(q[0])
    xl, Rl = cell.leader_robot().camera_pose(q[1])
    p_camera = R.T @ (xl + Rl @ np.asarray(cell.target_point_m) - x)
    for eye, (u, v) in zip(src.rig.eyes, ((ul, vl), (ur, vr)), strict=True):
        u_model, v_model = eye.project(p_camera)
        assert u_model == pytest.approx(u, abs=1.5)
        assert v_model == pytest.approx(v, abs=6.0)  # the sphere's lower half behind the tool


def test_one_process_renders_the_same_pictures_and_follows_the_joints(cell):
    q_f = np.radians(cell.follower.start_deg)
    q_l = np.radians(cell.leader.start_deg)
    state = {"q_l": q_l}
    with SimulatedSource(cell, lambda: (q_f, state["q_l"]), size_px=(320, 240),
                         processes=False, meshes=False, stamp=False) as src:
        a = next_frame(src)
        state["q_l"] = q_l + np.radians([20.0, 0, 0, 0, 0, 0])
        while True:  # frames rendered before the change, then the new picture
            b = next_frame(src)
            if not np.array_equal(b.eyes[0], a.eyes[0]):
                break
    assert b.seq > a.seq
    with SimulatedSource(cell, lambda: (q_f, q_l), size_px=(320, 240), meshes=False,
                         stamp=False) as src:
        c = next_frame(src)
    for e0, e1 in zip(a.eyes, c.eyes, strict=True):
        assert np.array_equal(e0, e1)


def test_a_failing_joints_callable_is_counted_and_the_camera_goes_on(cell):
    q = (np.radians(cell.follower.start_deg), np.radians(cell.leader.start_deg))
    n = {"k": 0}

    def joints():
        n["k"] += 1
        if n["k"] % 2 == 0:
            raise RuntimeError("no state yet")
        return q

    with SimulatedSource(cell, joints, size_px=(160, 120), eyes=1, processes=False,
                         meshes=False) as src:
        frames = [next_frame(src) for _ in range(3)]
        assert src.stats.errors >= 2
    assert len(frames[0].eyes) == 1
    assert src.read(0.1) is None


def test_the_rig_it_renders():
    cell = default_cell_file()
    rig = simulated_rig(cell)
    assert rig.size_px == (640, 480) and rig.baseline_m == 0.12
    mono = simulated_rig(cell, eyes=1)
    assert len(mono.eyes) == 1 and mono.eyes[0].offset_x_m == 0.0
    text = cell_text_without_stereo()
    with pytest.raises(CameraSourceError, match="mono"):
        simulated_rig(parse_cell_file(text), eyes=2)


def cell_text_without_stereo():
    from importlib import resources

    text = (resources.files("stereotrack.cell") / "cells" / "paper_lab.toml").read_text()
    return text.replace("[follower.camera.stereo]", "[follower.camera.unused]").replace(
        "baseline_m = 0.12", "").replace("[follower.camera.unused]", "")


def test_closed_before_its_first_frame_it_stops_at_once(cell):
    src = SimulatedSource(cell, size_px=(160, 120))
    procs = [w[0] for w in src._workers]
    src.close()
    assert not any(p.is_alive() for p in procs)
    assert src.read(0.1) is None and src.stats.ended


def test_each_frame_carries_its_number_and_capture_time_in_the_left_eye():
    from stereotrack.cell import default_cell_file
    from stereotrack.video import read_stamp
    from stereotrack.video.simulated_source import SimulatedSource

    with SimulatedSource(default_cell_file(), size_px=(320, 240), eyes=2, fps=30.0,
                         processes=False, meshes=False) as src:
        frames = [f for f in (src.read(60.0) for _ in range(3)) if f is not None]
    assert len(frames) == 3
    for f in frames:
        seq, t = read_stamp(f.eyes[0])
        assert seq == f.seq and abs(t - f.t_capture_s) < 1e-6
    with SimulatedSource(default_cell_file(), size_px=(320, 240), eyes=2, fps=30.0,
                         processes=False, meshes=False, stamp=False) as src:
        f = src.read(60.0)
    assert f is not None and read_stamp(f.eyes[0]) is None
