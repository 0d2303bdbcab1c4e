"""The 3D scene of the cell in a viser server: both robots, the target, the camera's frustum.

Scene tree (world frame = the follower's base, z up):

* ``/floor`` grid, ``/gantry`` (the leader's support);
* ``/follower/<link>`` and ``/leader/<link>``: one frame per link at T_world_link(q), carrying
  that link's meshes (link frame, from :mod:`stereotrack.view.robot_meshes`);
* ``/target``: the true target p (red); ``/target_seen``: the target as the controller knew it
  (yellow, when it differs: delay, noise, estimate);
* ``/camera``: the follower camera's frustum in the sensor frame of
  :class:`~stereotrack.view.pinhole.PinholeCamera` (viser's frustum: OpenCV convention, +Z
  forward, +Y down, the same), showing the camera image;
* ``/line_of_sight`` from the camera centre x to p (green) and ``/view_axis``, the ray x + s e3
  of the same length (blue): the angle between them is the angle error.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from stereotrack.sim.cell import Cell
from stereotrack.view.cell_props import FLOOR_HALF_SIZE_M, gantry_parts
from stereotrack.view.frame import ViewFrame
from stereotrack.view.link_poses import LinkPoser, wxyz_from_matrix
from stereotrack.view.pinhole import PinholeCamera
from stereotrack.view.robot_meshes import LinkMeshes, display_rgb

if TYPE_CHECKING:
    import viser

__all__ = ["CellScene"]

_LOS_RGB = (40, 170, 60)
_AXIS_RGB = (40, 90, 220)
_FRUSTUM_RGB = (40, 170, 60)


class CellScene:
    """Builds the scene once, then moves it to each frame (:meth:`update`)."""

    def __init__(self, server: viser.ViserServer, cell: Cell, follower_meshes: LinkMeshes,
                 leader_meshes: LinkMeshes, camera: PinholeCamera,
                 target_radius_m: float = 0.04) -> None:
        self.server = server
        self.camera = camera
        scene = server.scene
        scene.set_up_direction("+z")
        base = cell.leader.T_world_base[:3, 3]
        centre = (0.5 * float(base[0]), 0.0, 0.0)
        self.centre_world_m = np.array([centre[0], 0.0, 1.0])
        scene.add_grid("/floor", 2 * FLOOR_HALF_SIZE_M, 2 * FLOOR_HALF_SIZE_M, cell_size=0.5,
                       section_size=1.0, position=centre)
        for i, part in enumerate(gantry_parts(base)):
            scene.add_mesh_simple(f"/gantry/part{i}", part.vertices_m.astype(np.float32),
                                  part.faces, color=display_rgb(part), flat_shading=True)
        self._robots: list[tuple[LinkPoser, dict[str, Any]]] = []
        for name, robot, meshes in (("follower", cell.follower, follower_meshes),
                                    ("leader", cell.leader, leader_meshes)):
            poser = LinkPoser(robot, tuple(meshes))
            frames = {}
            for link, parts in meshes.items():
                frames[link] = scene.add_frame(f"/{name}/{link}", show_axes=False)
                for i, part in enumerate(parts):
                    scene.add_mesh_simple(f"/{name}/{link}/mesh{i}",
                                          part.vertices_m.astype(np.float32), part.faces,
                                          color=display_rgb(part))
            self._robots.append((poser, frames))
            label_at = robot.T_world_base[:3, 3] + np.array([0.0, 0.0, 0.3 if name == "follower"
                                                             else 0.45])
            scene.add_label(f"/labels/{name}", name, position=tuple(label_at))
        self._follower_cam = cell.follower.placed(cell.follower.T_world_base)
        self._target = scene.add_icosphere("/target", target_radius_m, (230, 30, 30))
        self._seen = scene.add_icosphere("/target_seen", 0.6 * target_radius_m, (240, 200, 20),
                                         visible=False)
        self._frustum = scene.add_camera_frustum(
            "/camera", fov=np.radians(camera.vertical_fov_deg), aspect=camera.aspect,
            scale=0.3, color=_FRUSTUM_RGB, thickness=0.008)
        zeros = np.zeros((1, 2, 3), dtype=np.float32)
        self._los = scene.add_line_segments("/line_of_sight", zeros, _LOS_RGB, thickness=0.012)
        self._axis = scene.add_line_segments("/view_axis", zeros, _AXIS_RGB, thickness=0.012)
        server.initial_camera.position = (centre[0] - 0.6, -4.8, 2.7)
        server.initial_camera.look_at = (centre[0] + 0.1, 0.0, 1.15)

    def set_robots_visible(self, visible: bool) -> None:
        """Show or hide both robots' meshes (for tests and screenshots)."""
        for _, frames in self._robots:
            for handle in frames.values():
                handle.visible = visible

    def update(self, frame: ViewFrame, image: np.ndarray | None = None) -> None:
        """Move everything to the frame; put ``image`` on the frustum if given."""
        x, R_wc = self._follower_cam.camera_pose(frame.q_follower_rad)
        R_wi = self.camera.R_world_image(R_wc)
        p = frame.p_target_world_m
        with self.server.atomic():
            for (poser, frames), q in zip(self._robots, (frame.q_follower_rad,
                                                         frame.q_leader_rad), strict=True):
                if q is None:
                    continue
                for link, pose in poser.poses(q).items():
                    handle = frames[link]
                    handle.wxyz = wxyz_from_matrix(pose.R_world_link)
                    handle.position = pose.p_world_m
            self._target.position = p
            seen = frame.p_seen_world_m
            show_seen = seen is not None and float(np.linalg.norm(seen - p)) > 1e-3
            self._seen.visible = show_seen
            if show_seen:
                self._seen.position = seen
            self._frustum.wxyz = wxyz_from_matrix(R_wi)
            self._frustum.position = x
            if image is not None:
                self._frustum.image = image
            d = float(np.linalg.norm(p - x))
            self._los.points = np.array([[x, p]], dtype=np.float32)
            self._axis.points = np.array([[x, x + d * R_wc[:, 2]]], dtype=np.float32)
