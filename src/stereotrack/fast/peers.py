"""Peer controllers for the benchmark: one pink and one mink cycle on the same robot.

Both are optional (``pip install 'stereotrack[bench]'``: pin-pink, mink, daqp, qpsolvers);
without them the constructors return None and say why.

* pink (Pinocchio): ``solve_ik`` with a FrameTask on the camera frame (position and
  orientation: pink has no pointing task, so its target is the look-at pose, computed outside
  the timed cycle) and a PostureTask, solved by daqp. One cycle: ``configuration.update(q)``,
  ``set_target``, ``solve_ik``.
* mink (MuJoCo): ``solve_ik`` with a LookAtTask on the camera body, a PostureTask of cost 1e-2
  toward the start pose and the joint limits, daqp, lm_damping 1e-3 and the task gain
  Kp * T: mink's own wrist-camera example. The MJCF is built from the package's URDF in code
  (:func:`mjcf_from_urdf`): MuJoCo reads URDF once every link has an inertia and fixed joints
  are kept as bodies (``fusestatic="false"``), so the camera frame tool0 exists.
"""

from __future__ import annotations

import importlib.util
import re
from collections.abc import Callable
from importlib import resources
from typing import Any

import numpy as np

from stereotrack.robot import KNOWN_ROBOTS, Robot

__all__ = ["PeerCycle", "look_at_rotation", "mink_cycle", "missing", "mjcf_from_urdf", "pink_cycle"]

PeerCycle = Callable[[np.ndarray, np.ndarray, np.ndarray, Any], np.ndarray]
"""cycle(q, p_world_m, p_dot_world_m_s, look_at_pose) -> joint velocities (neither peer has an
input for the target's velocity: p_dot is ignored)."""

_INERTIAL = ('<inertial><origin xyz="0 0 0" rpy="0 0 0"/><mass value="1.0"/>'
             '<inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>')


def missing(*modules: str) -> list[str]:
    """The modules of ``modules`` that are not installed."""
    return [m for m in modules if importlib.util.find_spec(m) is None]


def look_at_rotation(R_world_camera: np.ndarray, u_world: np.ndarray) -> np.ndarray:
    """The camera rotation turned by the smallest rotation that brings e3 onto u (unit)."""
    e3 = R_world_camera[:, 2]
    axis = np.cross(e3, u_world)
    s = float(np.linalg.norm(axis))
    c = float(e3 @ u_world)
    if s < 1e-12:
        return R_world_camera.copy()
    k = axis / s
    K = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
    R = np.eye(3) + s * K + (1.0 - c) * (K @ K)
    return R @ R_world_camera


def pink_cycle(robot: Robot, q0_rad: np.ndarray, period_s: float) -> PeerCycle | None:
    """A pink solve_ik cycle (FrameTask + PostureTask, daqp), or None without pink."""
    if missing("pink", "qpsolvers", "daqp"):
        return None
    import pink
    import pink.tasks

    frame = str(robot.model.frames[robot._frame_id].name)
    data = robot.model.createData()
    configuration = pink.Configuration(robot.model, data, np.array(q0_rad, dtype=float))
    frame_task = pink.tasks.FrameTask(frame, position_cost=1.0, orientation_cost=1.0)
    posture = pink.tasks.PostureTask(cost=1e-2)
    posture.set_target(np.array(q0_rad, dtype=float))
    tasks = [frame_task, posture]

    def cycle(q: np.ndarray, p: np.ndarray, p_dot: np.ndarray, pose: Any) -> np.ndarray:
        configuration.update(q)
        frame_task.set_target(pose)
        return pink.solve_ik(configuration, tasks, period_s, solver="daqp")

    return cycle


def mjcf_from_urdf(urdf: str) -> str:
    """The URDF text with what MuJoCo needs: inertias, kept fixed joints, no visuals."""
    xml = re.sub(r"<\?xml[^>]*\?>", "", urdf)
    xml = re.sub(r'<link name="([^"]+)"\s*/>',
                 lambda m: f'<link name="{m.group(1)}">{_INERTIAL}</link>', xml)
    compiler = ('<mujoco><compiler discardvisual="true" fusestatic="false" '
                'balanceinertia="true"/></mujoco>')
    return re.sub(r"(<robot[^>]*>)", lambda m: m.group(1) + compiler, xml, count=1)


def mink_cycle(
    robot_name: str, q0_rad: np.ndarray, period_s: float, gain_per_s: float,
    camera_body: str = "tool0",
) -> PeerCycle | None:
    """A mink solve_ik cycle (LookAtTask + PostureTask + limits, daqp), or None without mink."""
    if missing("mink", "mujoco", "qpsolvers", "daqp") or robot_name not in KNOWN_ROBOTS:
        return None
    import mink
    import mujoco

    urdf = (resources.files("stereotrack") / "robots" / KNOWN_ROBOTS[robot_name]).read_text()
    model = mujoco.MjModel.from_xml_string(mjcf_from_urdf(urdf))
    configuration = mink.Configuration(model)
    look_at = mink.LookAtTask(camera_body, "body", axis=(0.0, 0.0, 1.0), cost=1.0,
                              gain=gain_per_s * period_s, lm_damping=1e-3)
    posture = mink.PostureTask(model, cost=1e-2)
    posture.set_target(np.array(q0_rad, dtype=float))
    tasks = [look_at, posture]
    limits = [mink.ConfigurationLimit(model)]

    def cycle(q: np.ndarray, p: np.ndarray, p_dot: np.ndarray, pose: Any) -> np.ndarray:
        configuration.update(q)
        look_at.set_target(p)
        return mink.solve_ik(configuration, tasks, period_s, "daqp", damping=1e-3, limits=limits)

    return cycle
