"""The simulated follower camera: pinhole projection, rasterizer, rendered image, recording."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from stereotrack.errors import InvalidInputError
from stereotrack.sim import SimConfig, align, make_controller, paper_cell
from stereotrack.sim.cell import LEADER_HOME_DEG
from stereotrack.view.camera_image import TARGET_RGB, CameraImageRenderer
from stereotrack.view.pinhole import PinholeCamera
from stereotrack.view.raster import rasterize
from stereotrack.view.recording import CameraRecorder, save_png

Q_FOLLOWER_HOME = np.radians([0.0, -90.0, 90.0, 0.0, 0.0, 0.0])


@pytest.fixture(scope="module")
def cell():
    return paper_cell()


def _aligned(cell, p):
    return align(make_controller(cell.follower, SimConfig()), Q_FOLLOWER_HOME, p)


def _target_pixels(image: np.ndarray) -> np.ndarray:
    """(N, 2) (u, v) of the target sphere's red pixels."""
    r, g, b = (image[..., i].astype(int) for i in range(3))
    i, j = np.nonzero((r > 90) & (g < 0.35 * r) & (b < 0.35 * r))
    return np.column_stack([j, i]).astype(float)


# -- pinhole ---------------------------------------------------------------------------------
@pytest.mark.parametrize("size", [(640, 480), (641, 361), (320, 240)])
@pytest.mark.parametrize("roll_deg", [-90.0, 0.0, 33.0])
def test_aligned_target_projects_to_the_image_centre(cell, size, roll_deg):
    p = np.array([2.0, 0.5, 1.0])
    q = _aligned(cell, p)
    cam = PinholeCamera(*size, fov_deg=50.0, roll_deg=roll_deg)
    x, R = cell.follower.camera_pose(q)
    u, v = cam.project(R, x, p)
    cu, cv = cam.centre_px
    assert abs(u - cu) < 1e-3 and abs(v - cv) < 1e-3


def test_rendered_target_is_centred_on_an_aligned_pose(cell):
    """The drawn sphere's centroid is within one pixel of the image centre."""
    p = np.array([2.2, -0.6, 1.4])
    q = _aligned(cell, p)
    for cam in (PinholeCamera(640, 480, fov_deg=40.0), PinholeCamera(321, 200, fov_deg=70.0)):
        image = CameraImageRenderer(cell, cam, None, crosshair=False).render(q, None, p)
        px = _target_pixels(image)
        assert px.shape[0] > 20
        cu, cv = cam.centre_px
        assert np.linalg.norm(px.mean(axis=0) - (cu, cv)) < 1.0


def test_an_off_axis_target_lands_where_the_pinhole_says(cell):
    """A target at angle a to the right of the axis (sensor x) is at u = c_u + f tan(a)."""
    p0 = np.array([2.0, 0.3, 1.2])
    q = _aligned(cell, p0)
    cam = PinholeCamera(640, 480, fov_deg=60.0)
    x, R = cell.follower.camera_pose(q)
    R_wi = cam.R_world_image(R)
    d = float(np.linalg.norm(p0 - x))
    a = math.radians(12.0)
    p = x + d * (math.cos(a) * R_wi[:, 2] + math.sin(a) * R_wi[:, 0])
    image = CameraImageRenderer(cell, cam, None, target_radius_m=0.03,
                                crosshair=False).render(q, None, p)
    centroid = _target_pixels(image).mean(axis=0)
    cu, cv = cam.centre_px
    assert centroid == pytest.approx((cu + cam.focal_px * math.tan(a), cv), abs=1.0)


@settings(max_examples=50, deadline=None)
@given(st.floats(-80, 80), st.floats(-0.5, 0.5), st.floats(-0.5, 0.5), st.floats(0.2, 5.0))
def test_roll_turns_the_image_about_its_centre(roll_deg, X, Y, Z):
    """Rolling the sensor by r turns each image point by -r about (c_u, c_v)."""
    p_camera = np.array([X, Y, Z])
    base = PinholeCamera(400, 300, fov_deg=60.0, roll_deg=0.0)
    rolled = PinholeCamera(400, 300, fov_deg=60.0, roll_deg=roll_deg)
    R, x = np.eye(3), np.zeros(3)
    c = np.array(base.centre_px)
    d0 = base.project(R, x, p_camera) - c
    d1 = rolled.project(R, x, p_camera) - c
    r = math.radians(roll_deg)
    turn = np.array([[math.cos(r), math.sin(r)], [-math.sin(r), math.cos(r)]])
    assert d1 == pytest.approx(turn @ d0, abs=1e-6)
    assert d0 == pytest.approx(base.focal_px * np.array([X, Y]) / Z, rel=1e-9, abs=1e-9)


def test_points_behind_the_camera_have_no_projection():
    cam = PinholeCamera()
    uv = cam.project(np.eye(3), np.zeros(3), np.array([[0.0, 0.0, -1.0], [0.1, 0.0, 0.0]]))
    assert np.all(np.isnan(uv))


@pytest.mark.parametrize("kwargs", [{"width_px": 4}, {"height_px": 1.5}, {"fov_deg": 0.0},
                                    {"fov_deg": 179.0}, {"near_m": 0.0},
                                    {"roll_deg": math.nan}])
def test_bad_camera_settings_are_refused(kwargs):
    with pytest.raises(InvalidInputError):
        PinholeCamera(**kwargs)


# -- rasterizer ------------------------------------------------------------------------------
def _canvas(w=200, h=100):
    return np.zeros((h, w, 3), np.uint8), np.zeros((h, w))


def test_a_square_facing_the_camera_has_its_projected_size():
    """A 0.2 m square at 2 m with f = 100 px covers 10 x 10 pixels about the centre."""
    image, inv_depth = _canvas()
    s, Z, f = 0.1, 2.0, 100.0
    a, b, c, d = ([-s, -s, Z], [s, -s, Z], [s, s, Z], [-s, s, Z])
    tris = np.array([[a, b, c], [a, c, d]], float)
    rasterize(image, inv_depth, tris, np.full((2, 3), 200.0), f, (99.5, 49.5), 0.05,
              np.array([0.0, -1.0, 0.0]))
    covered = np.argwhere(inv_depth > 0)
    assert covered.shape[0] == 100
    assert covered.min(axis=0).tolist() == [45, 95] and covered.max(axis=0).tolist() == [54, 104]
    assert np.allclose(inv_depth[inv_depth > 0], 1 / Z)


@pytest.mark.parametrize("order", [(0, 1), (1, 0)])
def test_the_nearer_triangle_wins_whatever_the_order(order):
    image, inv_depth = _canvas()
    far = [[-1, -1, 4.0], [1, -1, 4.0], [0, 1, 4.0]]
    near = [[-1, -1, 3.0], [1, -1, 3.0], [0, 1, 3.0]]
    tris = np.array([far, near], float)[list(order)]
    colours = np.array([[255.0, 0, 0], [0, 0, 255.0]])[list(order)]
    rasterize(image, inv_depth, tris, colours, 50.0, (99.5, 49.5), 0.05,
              np.array([0.0, -1.0, 0.0]))
    assert image[49, 99, 2] > 0 and image[49, 99, 0] == 0


def test_a_triangle_through_the_near_plane_is_clipped_not_dropped():
    image, inv_depth = _canvas()
    # a floor-like triangle from behind the camera to 5 m ahead, below the axis
    tri = np.array([[[-3.0, 1.0, -2.0], [3.0, 1.0, -2.0], [0.0, 1.0, 5.0]]])
    rasterize(image, inv_depth, tri, np.array([[100.0, 100.0, 100.0]]), 50.0, (99.5, 49.5),
              0.1, np.array([0.0, -1.0, 0.0]))
    drawn = inv_depth > 0
    assert drawn.sum() > 500
    assert np.all(inv_depth[drawn] <= 1 / 0.1 + 1e-9)
    assert not drawn[:50].any()  # Y > 0 is below the centre: only the lower half


# -- the picture of the cell -----------------------------------------------------------------
def test_the_leader_is_in_the_picture_when_tracking(cell):
    pytest.importorskip("rtbdata")
    from stereotrack.view.robot_meshes import DISPLAY_RGB, robot_meshes

    q_leader = np.radians(LEADER_HOME_DEG)
    p = cell.leader.camera_pose(q_leader)[0]
    q = _aligned(cell, p)
    cam = PinholeCamera(320, 240)
    renderer = CameraImageRenderer(cell, cam, robot_meshes("kr16_2"), crosshair=False)
    with_leader = renderer.render(q, q_leader, p)
    without = renderer.render(q, None, p)
    orange = np.array(DISPLAY_RGB["RAL2003"], float)
    direction = orange / np.linalg.norm(orange)
    rgb = with_leader.reshape(-1, 3).astype(float)
    cosine = rgb @ direction / np.maximum(np.linalg.norm(rgb, axis=1), 1e-9)
    assert (cosine > 0.995).mean() > 0.05  # KUKA orange (shaded) fills a good part
    assert (np.abs(with_leader.astype(int) - without).sum(axis=2) > 0).mean() > 0.05
    # the target sits on the flange at the centre: red pixels around the centre
    px = _target_pixels(with_leader)
    assert px.shape[0] > 10
    assert np.linalg.norm(px.mean(axis=0) - cam.centre_px) < 0.1 * cam.width_px
    assert with_leader.shape == (240, 320, 3) and with_leader.dtype == np.uint8


def test_target_colour_is_red():
    assert TARGET_RGB[0] > 3 * max(TARGET_RGB[1:])


# -- recording -------------------------------------------------------------------------------
def test_recorder_writes_frames_at_its_rate_and_a_gif(tmp_path):
    from PIL import Image

    rec = CameraRecorder(tmp_path / "rec", fps=10.0)
    image = np.zeros((24, 32, 3), np.uint8)
    written = [rec.add(0.012 * k, image + k % 200) for k in range(250)]  # 3 s at 12 ms
    paths = [p for p in written if p is not None]
    assert len(paths) == 30  # t = 0, 0.1, ..., 2.9 (as the 12 ms samples reach them)
    assert paths[0].name == "frame_00000.png"
    gif = rec.close()
    assert gif is not None and gif.name == "run.gif"
    with Image.open(gif) as im:
        assert im.n_frames == 30 and im.size == (32, 24)
    out = save_png(image, tmp_path / "one" / "x.png")
    assert np.array_equal(np.asarray(Image.open(out)), image)


def test_the_picture_is_the_one_of_the_plain_transforms():
    """The renderer moves each part straight to image coordinates (one product per part): the
    picture is the one of moving every triangle to the world, then to the image, but for a few
    edge pixels where the rounding differs (coplanar faces, edges)."""
    from stereotrack.cell import default_cell_file
    from stereotrack.sim.cell import Cell
    from stereotrack.view.robot_meshes import robot_meshes

    cfile = default_cell_file()
    cell = Cell(cfile.follower_robot(), cfile.leader_robot())
    cam = PinholeCamera(320, 240, 60.0, 0.0)
    r = CameraImageRenderer(cell, cam, robot_meshes(cfile.leader.model), crosshair=False)
    rng = np.random.default_rng(0)
    for k in range(6):
        qf = np.radians(cfile.follower.start_deg) + rng.normal(0, 0.05, 6)
        ql = np.radians(cfile.leader.start_deg) + rng.normal(0, 0.2, 6)
        p = rng.normal([2.0, 0.0, 1.0], 0.3)
        got = r.render(qf, ql if k % 3 else None, p if k % 2 else None)
        x, R_wc = r.camera_pose(qf)
        R_wi = cam.R_world_image(R_wc)
        world, cols = [r._static_tris], [r._static_cols]
        if k % 3:
            poses = r._leader_poser.poses(ql)
            for link, tris, c in r._link_tris:
                world.append(tris @ poses[link].R_world_link.T + poses[link].p_world_m)
                cols.append(c)
        if k % 2:
            world.append(r._target_tris + p)
            cols.append(r._target_cols)
        want = r._background.copy()
        rasterize(want, np.zeros(want.shape[:2]), (np.concatenate(world) - x) @ R_wi,
                  np.concatenate(cols), cam.focal_px, cam.centre_px, cam.near_m, R_wi[2])
        assert np.mean(np.any(got != want, axis=2)) < 0.01, k
        assert not np.array_equal(got, r._background) or not k % 3  # something was drawn
