"""mink's collision avoidance on the same capsules: the peer of :class:`SafePointingController`.

:func:`mink_safe_cycle` builds a MuJoCo model of the follower (the package's URDF, as
:func:`stereotrack.fast.peers.mjcf_from_urdf`) with the follower's capsules of a
:class:`~stereotrack.collision.model.CollisionModel` as geoms on its links (the same segments
and radii; a zero-length capsule as a sphere), the leader's capsules on mocap bodies placed
each cycle from the leader's joints (Pinocchio forward kinematics of the collision model), and
the cell's objects as static geoms (floor and walls as planes, boxes as boxes). One cycle is
mink's own recipe: ``solve_ik`` with a LookAtTask on the camera body (gain Kp T), a PostureTask
(cost 1e-2) toward the start pose, ConfigurationLimit, VelocityLimit (the controller's speed
limits) and CollisionAvoidanceLimit over exactly the collision model's pairs (minimum distance
d_s, detection distance d_inf: the safe controller's AvoidanceSettings), daqp.

mink's limit treats every obstacle as still (a mocap body has no joints): unlike the safe
controller's velocity damper it has no term for the leader's own speed. Needs the ``bench``
extra (mink, mujoco, qpsolvers, daqp); :func:`mink_safe_cycle` returns None without it.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from importlib import resources
from typing import NamedTuple

import numpy as np
import pinocchio as pin

from stereotrack.collision.model import CollisionModel, capsule_placement
from stereotrack.collision.repulsion import AvoidanceSettings
from stereotrack.collision.robot_capsules import KR16_2_CAPSULES, STEREO_CAMERA_CAPSULE
from stereotrack.controller import PointingController
from stereotrack.fast.peers import missing, mjcf_from_urdf
from stereotrack.robot import KNOWN_ROBOTS

__all__ = ["MINK_MODULES", "MinkSafeCycle", "MinkSafeRun", "mink_safe_cycle", "run_mink_safe"]

MINK_MODULES = ("mink", "mujoco", "qpsolvers", "daqp")


class MinkSafeCycle(NamedTuple):
    step: Callable[[np.ndarray, np.ndarray, np.ndarray], np.ndarray]
    """step(q_follower, q_leader, p_world_m) -> q_dot (rad/s)."""
    n_pairs: int
    """Geom pairs mink checks."""
    model: object = None
    """The MuJoCo model (mujoco.MjModel)."""
    data: object = None
    """mink's configuration data (mujoco.MjData) after the last step."""


def _quat_wxyz(R: np.ndarray) -> np.ndarray:
    q = pin.Quaternion(np.ascontiguousarray(R))
    return np.array([q.w, q.x, q.y, q.z])


def mink_safe_cycle(
    collision: CollisionModel, pointing: PointingController, q0_rad: np.ndarray,
    settings: AvoidanceSettings | None = None, robot_name: str = "kr16_2",
) -> MinkSafeCycle | None:
    """mink's collision-avoiding cycle for ``collision``'s cell (module docstring), or None."""
    if missing(*MINK_MODULES) or robot_name not in KNOWN_ROBOTS:
        return None
    import mink
    import mujoco

    s = settings or AvoidanceSettings()
    urdf = (resources.files("stereotrack") / "robots" / KNOWN_ROBOTS[robot_name]).read_text()
    spec = mujoco.MjSpec.from_string(mjcf_from_urdf(urdf))
    find = spec.body if hasattr(spec, "body") else spec.find_body
    for c in (*KR16_2_CAPSULES, STEREO_CAMERA_CAPSULE):
        body = find(c.link)
        placement, length = capsule_placement(c)
        _add_capsule(body, f"follower/{c.label}", placement, length, c.radius_m)
    leader_geoms = [i for i, g in enumerate(collision.geometries) if g.owner == "leader"]
    mocap = []
    for i in leader_geoms:
        obj = collision.geometry_model.geometryObjects[i]
        body = spec.worldbody.add_body(name=f"mocap/{collision.geometries[i].name}", mocap=True)
        _add_capsule(body, collision.geometries[i].name, pin.SE3.Identity(),
                     2.0 * obj.geometry.halfLength, obj.geometry.radius)
        mocap.append((i, body.name))
    _add_cell(spec, collision)
    model = spec.compile()
    configuration = mink.Configuration(model)
    mocap_ids = [(i, int(model.body(name).mocapid[0])) for i, name in mocap]
    pairs = [([a], [b]) for a, b in collision.pair_names]
    limit = mink.CollisionAvoidanceLimit(model, pairs, minimum_distance_from_collisions=s.safety_m,
                                         collision_detection_distance=s.influence_m)
    joints = [model.joint(j).name for j in range(model.njnt)]
    velocity = mink.VelocityLimit(model, dict(zip(joints, pointing.speed_limit_rad_s,
                                                  strict=True)))
    limits = [mink.ConfigurationLimit(model), velocity, limit]
    T = pointing.period_s
    look_at = mink.LookAtTask("tool0", "body", axis=(0.0, 0.0, 1.0), cost=1.0,
                              gain=pointing.gain_per_s * T, lm_damping=1e-3)
    posture = mink.PostureTask(model, cost=1e-2)
    posture.set_target(np.array(q0_rad, dtype=float))
    tasks = [look_at, posture]
    pm, pd, gm, gd = (collision.model, collision.data, collision.geometry_model,
                      collision.geometry_data)
    data = configuration.data
    n = collision.n_follower

    def step(q: np.ndarray, q_leader: np.ndarray, p: np.ndarray) -> np.ndarray:
        q_all = np.concatenate([q, q_leader])
        pin.forwardKinematics(pm, pd, q_all)
        pin.updateGeometryPlacements(pm, pd, gm, gd)
        for i, mid in mocap_ids:
            M = gd.oMg[i]
            data.mocap_pos[mid] = M.translation
            data.mocap_quat[mid] = _quat_wxyz(M.rotation)
        configuration.update(np.asarray(q[:n], dtype=float))
        look_at.set_target(p)
        return mink.solve_ik(configuration, tasks, T, "daqp", damping=1e-3, limits=limits)

    return MinkSafeCycle(step, len(limit.geom_id_pairs), model, data)


def _add_capsule(body, name: str, placement: pin.SE3, length: float, radius: float) -> None:  # noqa: ANN001
    import mujoco

    geom = body.add_geom(name=name)
    geom.pos = np.asarray(placement.translation, dtype=float)
    geom.quat = _quat_wxyz(placement.rotation)
    if length > 1e-12:
        geom.type = mujoco.mjtGeom.mjGEOM_CAPSULE
        geom.size = [radius, 0.5 * length, 0.0]
    else:
        geom.type = mujoco.mjtGeom.mjGEOM_SPHERE
        geom.size = [radius, 0.0, 0.0]


def _add_cell(spec, collision: CollisionModel) -> None:  # noqa: ANN001
    import coal
    import mujoco

    for i, g in enumerate(collision.geometries):
        if g.owner != "cell":
            continue
        obj = collision.geometry_model.geometryObjects[i]
        shape, M = obj.geometry, obj.placement
        geom = spec.worldbody.add_geom(name=g.name)
        if isinstance(shape, coal.Halfspace):
            n = np.asarray(M.rotation) @ np.asarray(shape.n, dtype=float)
            d = float(shape.d) + float(n @ np.asarray(M.translation))
            geom.type = mujoco.mjtGeom.mjGEOM_PLANE
            geom.size = [0.0, 0.0, 1.0]
            geom.pos = n * d  # a point of the plane; its z axis (MuJoCo's normal) is n
            geom.quat = _quat_wxyz(pin.Quaternion.FromTwoVectors(np.array([0.0, 0.0, 1.0]),
                                                                 n).matrix())
        else:
            geom.type = mujoco.mjtGeom.mjGEOM_BOX
            geom.size = np.asarray(shape.halfSide, dtype=float)
            geom.pos = np.asarray(M.translation, dtype=float)
            geom.quat = _quat_wxyz(M.rotation)


class MinkSafeRun(NamedTuple):
    q_rad: np.ndarray
    """(K+1, n) the follower's joints."""
    step_ns: np.ndarray
    """(K,) the time of each cycle (mocap placement, update, solve_ik)."""
    n_pairs: int


def run_mink_safe(cycle: MinkSafeCycle, robot, q0_rad: np.ndarray, p_world_m: np.ndarray,  # noqa: ANN001
                  q_leader_rad: np.ndarray, period_s: float) -> MinkSafeRun:
    """mink's closed loop: q_{k+1} = clip(q_k + clip(v_k) T) with the robot's own limits."""
    K = p_world_m.shape[0]
    Q = np.empty((K + 1, q0_rad.size))
    Q[0] = q0_rad
    ns = np.empty(K, dtype=np.int64)
    v_max = robot.speed_limit_rad_s
    clock = time.perf_counter_ns
    for k in range(K):
        t0 = clock()
        v = cycle.step(Q[k], q_leader_rad[k], p_world_m[k])
        ns[k] = clock() - t0
        Q[k + 1] = np.clip(Q[k] + np.clip(v, -v_max, v_max) * period_s, robot.lower_rad,
                           robot.upper_rad)
    return MinkSafeRun(Q, ns, cycle.n_pairs)
