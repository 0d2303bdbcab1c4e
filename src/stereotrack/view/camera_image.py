"""The follower camera's picture: what the onshore operator sees.

The scene seen by the camera is the leader robot (its meshes at its joints), the target point
(a small red sphere at p), the leader's gantry and the floor, drawn by the rasterizer of
:mod:`stereotrack.view.raster` through the pinhole of :mod:`stereotrack.view.pinhole` at the
follower camera's pose x(q), R(q). The follower's own arm is not drawn (it stays behind a
forward-looking flange camera). A thin cross-hair marks the view axis (the image centre):
the target on the cross-hair is the task's zero.

Without the ``rtb-data`` meshes the leader is drawn as boxes along its links.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from stereotrack.robot import Robot
from stereotrack.sim.cell import Cell
from stereotrack.view.cell_props import floor_parts, gantry_parts
from stereotrack.view.collada import MeshPart
from stereotrack.view.link_poses import LinkPoser
from stereotrack.view.pinhole import PinholeCamera
from stereotrack.view.primitives import icosphere
from stereotrack.view.raster import rasterize
from stereotrack.view.robot_meshes import LinkMeshes, display_rgb

__all__ = ["TARGET_RGB", "CameraImageRenderer", "draw_crosshair"]

TARGET_RGB = (0.90, 0.08, 0.08)
_SKY_TOP = np.array([150.0, 180.0, 215.0])
_SKY_HORIZON = np.array([232.0, 238.0, 244.0])


def _stack(parts: list[MeshPart]) -> tuple[np.ndarray, np.ndarray]:
    """(F, 3, 3) triangle corners and (F, 3) 0-255 colours of parts."""
    if not parts:
        return np.empty((0, 3, 3)), np.empty((0, 3))
    tris = np.concatenate([p.vertices_m[p.faces] for p in parts])
    cols = np.concatenate([np.tile(np.asarray(display_rgb(p), float), (p.faces.shape[0], 1))
                           for p in parts])
    return tris, cols


def draw_crosshair(image: np.ndarray, centre_px: tuple[float, float], half_px: int = 12,
                   gap_px: int = 4, rgb: tuple[int, int, int] = (20, 200, 60)) -> None:
    """A '+' with an open centre at (u, v) (in place)."""
    H, W = image.shape[:2]
    cu, cv = (int(round(c)) for c in centre_px)
    for d in range(gap_px, half_px + 1):
        for i, j in ((cv, cu - d), (cv, cu + d), (cv - d, cu), (cv + d, cu)):
            if 0 <= i < H and 0 <= j < W:
                image[i, j] = rgb


class CameraImageRenderer:
    """Renders the follower camera's view of the cell.

    Args:
        cell: the two robots (the follower carries the camera, the leader is drawn).
        camera: the pinhole.
        leader_meshes: the leader's link meshes (None: boxes along the links).
        target_radius_m: radius of the sphere drawn at the target.
        crosshair: mark the image centre.
    """

    def __init__(self, cell: Cell, camera: PinholeCamera, leader_meshes: LinkMeshes | None,
                 target_radius_m: float = 0.04, crosshair: bool = True) -> None:
        self.camera = camera
        self.crosshair = crosshair
        # own Pinocchio data: rendering may run beside a controller using the robots
        self._follower: Robot = cell.follower.placed(cell.follower.T_world_base)
        self._leader_poser = LinkPoser(cell.leader)
        self._link_tris: list[tuple[str, np.ndarray, np.ndarray]] = []
        if leader_meshes is not None:
            for link, parts in leader_meshes.items():
                tris, cols = _stack(list(parts))
                self._link_tris.append((link, tris, cols))
        else:
            self._link_tris = _stick_links(self._leader_poser)
        base = cell.leader.T_world_base[:3, 3]
        self._static_tris, self._static_cols = _stack(
            [*floor_parts((0.5 * float(base[0]), 0.0)), *gantry_parts(base)])
        self._target_tris, self._target_cols = _stack([icosphere(target_radius_m, TARGET_RGB)])
        parts = [self._static_tris, *(t for _, t, _ in self._link_tris), self._target_tris]
        self._flat = [np.ascontiguousarray(t.reshape(-1, 3)) for t in parts]
        """Each part's corners, (3 F, 3): the static scene, each link, the target."""
        self._buffer = np.empty((sum(t.shape[0] for t in parts), 3, 3))
        """The frame's triangles in image coordinates (written in place each frame)."""
        self._colours = np.concatenate([self._static_cols, *(c for _, _, c in self._link_tris),
                                        self._target_cols])
        H, W = camera.height_px, camera.width_px
        rows = np.linspace(0.0, 1.0, H)[:, None, None]
        self._background = np.broadcast_to(
            (_SKY_TOP * (1 - rows) + _SKY_HORIZON * rows).astype(np.uint8), (H, W, 3)).copy()

    def camera_pose(self, q_follower_rad: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """x_world_m (3,) and R_world_camera (3, 3) of the follower's camera."""
        return self._follower.camera_pose(np.asarray(q_follower_rad, dtype=float))

    def render(self, q_follower_rad: np.ndarray, q_leader_rad: np.ndarray | None,
               p_target_world_m: np.ndarray | None,
               overlay: Callable[[np.ndarray, np.ndarray, np.ndarray, np.ndarray], None] | None
               = None) -> np.ndarray:
        """The picture (H, W, 3) uint8 at these joints and target (no leader if None).

        ``overlay(image, inv_depth, x_world_m, R_world_image)``, if given, draws into the
        rasterized picture (in place) before the cross-hair: e.g. the calibration marker
        (:mod:`stereotrack.calibration.render`).
        """
        x, R_wc = self.camera_pose(q_follower_rad)
        R_wi = self.camera.R_world_image(R_wc)
        # each part straight to image coordinates, one product per part into one buffer:
        # p_image = (R_world_part p_part + t_world_part - x) R_wi
        #         = p_part (R_world_part^T R_wi) + (t_world_part - x) R_wi
        moves: list[tuple[np.ndarray, np.ndarray] | None] = [(np.eye(3), np.zeros(3))]
        if q_leader_rad is not None:
            poses = self._leader_poser.poses(np.asarray(q_leader_rad, dtype=float))
            moves += [(poses[link].R_world_link, poses[link].p_world_m)
                      for link, _, _ in self._link_tris]
        else:
            moves += [None] * len(self._link_tris)
        moves.append(None if p_target_world_m is None
                     else (np.eye(3), np.asarray(p_target_world_m, dtype=float)))
        out = self._buffer.reshape(-1, 3)
        n = 0
        keep = []
        for flat, move in zip(self._flat, moves, strict=True):
            k = flat.shape[0]
            if move is not None:
                R, t = move
                np.matmul(flat, R.T @ R_wi, out=out[n:n + k])
                out[n:n + k] += (t - x) @ R_wi
                keep.append((n // 3, (n + k) // 3))
            n += k
        if len(keep) == len(self._flat):
            tris_image, colours = self._buffer, self._colours
        else:
            tris_image = np.concatenate([self._buffer[a:b] for a, b in keep])
            colours = np.concatenate([self._colours[a:b] for a, b in keep])
        image = self._background.copy()
        inv_depth = np.zeros(image.shape[:2])
        cam = self.camera
        rasterize(image, inv_depth, tris_image, colours, cam.focal_px,
                  cam.centre_px, cam.near_m, R_wi[2])
        if overlay is not None:
            overlay(image, inv_depth, x, R_wi)
        if self.crosshair:
            draw_crosshair(image, cam.centre_px)
        return image


def _stick_links(poser: LinkPoser) -> list[tuple[str, np.ndarray, np.ndarray]]:
    """Boxes from each link's origin to the next one's, at the zero configuration."""
    from stereotrack.view.primitives import box

    q0 = np.zeros(poser.robot.n_joints)
    poses = poser.poses(q0)
    names = [n for n in poser.links if n.startswith("link_") or n == "base_link"]
    out = []
    for a, b in zip(names, [*names[1:], "flange"], strict=True):
        if b not in poses:
            continue
        Ra, pa = poses[a]
        d_link = Ra.T @ (poses[b].p_world_m - pa)
        length = float(np.linalg.norm(d_link))
        if length < 1e-6:
            continue
        centre = 0.5 * d_link
        size = np.maximum(np.abs(d_link), 0.12)
        part = box(tuple(size), tuple(centre), (0.96, 0.47, 0.16))
        tris, cols = _stack([part])
        out.append((a, tris, cols))
    return out
