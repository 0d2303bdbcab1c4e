"""The collision model of the cell: both robots' capsules and the cell's objects in one model.

The follower and the leader are joined into one kinematic tree (Pinocchio ``Model``) whose
configuration is ``q = [q_follower (6); q_leader (6)]`` (the follower's joints first), each arm
hung from the world at its ``T_world_base``. A Pinocchio ``GeometryModel`` holds

* each robot's capsules (:mod:`~stereotrack.collision.robot_capsules`), attached to the joint
  that carries their link (coal ``Capsule``: radius, length along its local z);
* the cell's objects (:mod:`~stereotrack.collision.cell_file`), attached to the world (joint 0):
  the floor and the walls as coal ``Halfspace``, the gantry and the other boxes as coal ``Box``,
  the leader's mount (a gantry bridge) as boxes placed by the leader's ``T_world_base``.

The collision pairs are every follower capsule against every leader capsule and every cell
object (the clearance this package keeps), except the pairs in ``excluded_pairs``: by default
the follower's base against the cell (the base is fixed: its distances to the cell are
constants, 0 to the floor it stands on) and link_1 against the floor and against the pedestal
the follower stands on (a box named ``follower_pedestal``, :mod:`stereotrack.study.pedestal`:
A1 turns about the vertical above them, so those distances are constants too, 0.25 m and
0.21 m with the fitted capsules). Pairs inside the
leader or inside the follower are not checked (the leader is someone else's robot; the
follower's own links are kept apart by its joint ranges).

``distance_request``: signed distances (negative: penetration depth), so overlapping geometry
reports how deep it is instead of 0.
"""

from __future__ import annotations

import fnmatch
from collections.abc import Sequence
from typing import NamedTuple

import coal
import numpy as np
import pinocchio as pin

from stereotrack.collision.cell_file import CellDescription
from stereotrack.collision.robot_capsules import (
    KR16_2_CAPSULES,
    STEREO_CAMERA_CAPSULE,
    LinkCapsule,
)
from stereotrack.errors import InvalidInputError, UnknownNameError
from stereotrack.robot import Robot

__all__ = [
    "DEFAULT_EXCLUDED_PAIRS",
    "AVOIDANCE_GROUPS",
    "KUKA_START_POSE_DEG",
    "PAIR_GROUPS",
    "CollisionModel",
    "GeometryInfo",
    "capsule_placement",
    "cell_shapes",
]

KUKA_START_POSE_DEG = (0.0, -90.0, 90.0, 0.0, 90.0, 0.0)
"""KUKA's KRL start pose, the leader's default rest pose."""

PAIR_GROUPS = ("follower-leader", "follower-cell", "leader-cell", "follower-self", "leader-self")
"""The kinds of collision pairs: between the robots, each robot against the cell, each against
itself. The avoidance checks the first two (:data:`AVOIDANCE_GROUPS`); the coverage model of
:mod:`stereotrack.collision.coverage` all of them."""
AVOIDANCE_GROUPS = ("follower-leader", "follower-cell")

DEFAULT_EXCLUDED_PAIRS: tuple[tuple[str, str], ...] = (
    ("follower/base_link", "cell/*"),
    ("follower/link_1", "cell/floor"),
    ("follower/link_1", "cell/follower_pedestal"),
    ("leader/base_link", "cell/*"),
)
"""(follower geometry, obstacle) name patterns (fnmatch) left out of the pairs."""


class GeometryInfo(NamedTuple):
    name: str
    """"follower/<link or label>", "leader/<link>" or "cell/<object>"."""
    owner: str
    """"follower", "leader" or "cell"."""
    joint: int
    """Parent joint in the joint model (0: the world)."""


def _se3(T: np.ndarray) -> pin.SE3:
    return pin.SE3(np.ascontiguousarray(T[:3, :3]), np.ascontiguousarray(T[:3, 3]))


def capsule_placement(c: LinkCapsule) -> tuple[pin.SE3, float]:
    """Pose of a coal capsule (axis z, centred) on the segment p0-p1, and the segment length."""
    p0, p1 = np.asarray(c.p0_m, dtype=float), np.asarray(c.p1_m, dtype=float)
    axis = p1 - p0
    length = float(np.linalg.norm(axis))
    z = axis / length if length > 1e-12 else np.array([0.0, 0.0, 1.0])
    R = pin.Quaternion.FromTwoVectors(np.array([0.0, 0.0, 1.0]), z).matrix()
    return pin.SE3(R, 0.5 * (p0 + p1)), length


def cell_shapes(cell: CellDescription, T_world_leader: np.ndarray | None = None
                ) -> list[tuple[str, pin.SE3, coal.CollisionGeometry]]:
    """The cell's objects as (name, world placement, coal shape): floor and walls as half-spaces
    n . x <= d, boxes (full sides ``size_m``) at ``center_m`` turned by ``rpy_deg``, the leader's
    mount placed by ``T_world_leader`` (left out if None)."""
    out: list[tuple[str, pin.SE3, coal.CollisionGeometry]] = []
    if cell.floor_z_m is not None:
        out.append(("floor", pin.SE3.Identity(),
                    coal.Halfspace(np.array([0.0, 0.0, 1.0]), float(cell.floor_z_m))))
    for wall in cell.walls:
        out.append((wall.name, pin.SE3.Identity(),
                    coal.Halfspace(np.asarray(wall.normal), wall.offset_m)))
    for box in cell.boxes:
        out.append((box.name, pin.SE3(box.rotation(), np.asarray(box.center_m, dtype=float)),
                    coal.Box(*box.size_m)))
    if T_world_leader is not None:
        base = _se3(T_world_leader)
        for box in cell.leader_mount:
            local = pin.SE3(box.rotation(), np.asarray(box.center_m, dtype=float))
            out.append((box.name, base * local, coal.Box(*box.size_m)))
    return out


class CollisionModel:
    """Both robots and the cell as one Pinocchio model and geometry model (see module docstring).

    Args:
        follower: the robot this package steers (its ``T_world_base`` places it).
        leader: the other robot, or None for a cell with the follower alone.
        cell: the static objects (None: none).
        follower_capsules, leader_capsules: the robots' geometry (default: the fitted KR 16-2
            capsules; the follower also gets ``camera_capsule``).
        camera_capsule: the follower's camera body (None: no camera geometry).
        excluded_pairs: (first geometry, second geometry) name patterns not checked.
        pair_groups: which kinds of pairs (:data:`PAIR_GROUPS`) to check; default the
            avoidance's, follower against leader and cell. Self pairs leave out the pairs of
            one link or of adjacent links (a joint between them).
        q_leader_rest_rad: the leader's joints when none are given (default: KUKA's start
            pose A1..A6 = 0, -90, 90, 0, 90, 0 degrees).
    """

    def __init__(
        self,
        follower: Robot,
        leader: Robot | None,
        cell: CellDescription | None,
        *,
        follower_capsules: Sequence[LinkCapsule] = KR16_2_CAPSULES,
        leader_capsules: Sequence[LinkCapsule] = KR16_2_CAPSULES,
        camera_capsule: LinkCapsule | None = STEREO_CAMERA_CAPSULE,
        excluded_pairs: Sequence[tuple[str, str]] = DEFAULT_EXCLUDED_PAIRS,
        q_leader_rest_rad: Sequence[float] | np.ndarray | None = None,
        pair_groups: Sequence[str] = AVOIDANCE_GROUPS,
    ) -> None:
        self.model = pin.Model()
        self.model.name = "cell"
        self.geometry_model = pin.GeometryModel()
        self.geometries: list[GeometryInfo] = []
        self.n_follower = follower.n_joints
        self.n_leader = 0 if leader is None else leader.n_joints
        caps = list(follower_capsules) + ([camera_capsule] if camera_capsule else [])
        self._add_robot("follower", follower, caps)
        if leader is not None:
            self._add_robot("leader", leader, list(leader_capsules))
        if cell is not None:
            self._add_cell(cell, None if leader is None else leader.T_world_base)
        self.cell = cell
        unknown = set(pair_groups) - set(PAIR_GROUPS)
        if unknown:
            raise UnknownNameError("pair group", sorted(unknown)[0], list(PAIR_GROUPS))
        self.pair_groups = tuple(g for g in PAIR_GROUPS if g in pair_groups)
        self._add_pairs(excluded_pairs)
        self.data = self.model.createData()
        self.geometry_data = pin.GeometryData(self.geometry_model)
        for request in self.geometry_data.distanceRequests:
            request.enable_signed_distance = True
        if leader is None:
            self.q_leader_rest_rad = np.zeros(0)
        elif q_leader_rest_rad is None:
            self.q_leader_rest_rad = np.radians(KUKA_START_POSE_DEG)
        else:
            self.q_leader_rest_rad = leader.check_joints(np.asarray(q_leader_rest_rad, float),
                                                         "q_leader_rest_rad")

    # -- construction --------------------------------------------------------------------------
    def _add_geometry(self, name: str, owner: str, joint: int, placement: pin.SE3,
                      shape: coal.CollisionGeometry) -> None:
        obj = pin.GeometryObject(name, joint, placement, shape)
        self.geometry_model.addGeometryObject(obj)
        self.geometries.append(GeometryInfo(name, owner, joint))

    def _add_robot(self, owner: str, robot: Robot, capsules: list[LinkCapsule]) -> None:
        rm = robot.model
        base = _se3(robot.T_world_base)
        joint_map = {0: 0}
        for i in range(1, rm.njoints):
            parent = rm.parents[i]
            placement = rm.jointPlacements[i]
            if parent == 0:
                placement = base * placement
            joint_map[i] = self.model.addJoint(joint_map[parent], rm.joints[i], placement,
                                               f"{owner}/{rm.names[i]}")
        seen: set[str] = set()
        for c in capsules:
            if not rm.existFrame(c.link):
                raise UnknownNameError("link", c.link, [str(f.name) for f in rm.frames])
            if c.radius_m < 0 or not np.isfinite(c.radius_m):
                raise InvalidInputError(f"capsule {c.label}", "a finite radius >= 0",
                                        f"{c.radius_m}")
            if c.label in seen:
                raise InvalidInputError(f"{owner} capsules", "unique labels", f"{c.label} twice")
            seen.add(c.label)
            frame = rm.frames[rm.getFrameId(c.link)]
            local, length = capsule_placement(c)
            placement = frame.placement * local
            if frame.parentJoint == 0:
                placement = base * placement
            self._add_geometry(f"{owner}/{c.label}", owner, joint_map[frame.parentJoint],
                               placement, coal.Capsule(float(c.radius_m), length))

    def _add_cell(self, cell: CellDescription, T_world_leader: np.ndarray | None) -> None:
        for name, placement, shape in cell_shapes(cell, T_world_leader):
            self._add_geometry(f"cell/{name}", "cell", 0, placement, shape)

    def _adjacent(self, a: int, b: int) -> bool:
        """One link, or two links with a joint between them (parent and child)."""
        ja, jb = self.geometries[a].joint, self.geometries[b].joint
        parents = self.model.parents
        return ja == jb or parents[ja] == jb or parents[jb] == ja

    def _group_pairs(self, group: str) -> list[tuple[int, int]]:
        owners = [g.owner for g in self.geometries]
        idx = {o: [i for i, w in enumerate(owners) if w == o] for o in ("follower", "leader",
                                                                        "cell")}
        if group == "follower-leader":
            return [(a, b) for a in idx["follower"] for b in idx["leader"]]
        if group == "follower-cell":
            return [(a, b) for a in idx["follower"] for b in idx["cell"]]
        if group == "leader-cell":
            return [(a, b) for a in idx["leader"] for b in idx["cell"]]
        own = idx[group.split("-")[0]]
        return [(a, b) for i, a in enumerate(own) for b in own[i + 1:]
                if not self._adjacent(a, b)]

    def _add_pairs(self, excluded: Sequence[tuple[str, str]]) -> None:
        pairs = []
        groups = []
        for group in self.pair_groups:
            if group == "follower-cell" and "follower-leader" in self.pair_groups:
                continue  # taken with follower-leader, in the geometry order
            if group == "follower-leader":
                follower = [i for i, g in enumerate(self.geometries) if g.owner == "follower"]
                others = [i for i, g in enumerate(self.geometries) if g.owner != "follower"
                          and (g.owner != "cell" or "follower-cell" in self.pair_groups)]
                candidates = [(a, b) for a in follower for b in others]
            else:
                candidates = self._group_pairs(group)
            for a, b in candidates:
                na, nb = self.geometries[a].name, self.geometries[b].name
                if any(fnmatch.fnmatchcase(na, pa) and fnmatch.fnmatchcase(nb, pb)
                       for pa, pb in excluded):
                    continue
                self.geometry_model.addCollisionPair(pin.CollisionPair(a, b))
                pairs.append((a, b))
                owner_b = self.geometries[b].owner
                groups.append(group if group != "follower-leader" or owner_b == "leader"
                              else "follower-cell")
        self.pair_geometries = np.array(pairs, dtype=int).reshape(-1, 2)
        """(P, 2): first geometry (the follower's, or the leader's against the cell), second."""
        self.pair_group_names = tuple(groups)
        """The group (:data:`PAIR_GROUPS`) of each pair."""
        self.pair_names = [(self.geometries[a].name, self.geometries[b].name) for a, b in pairs]
        self.pair_joints = np.array(
            [(self.geometries[a].joint, self.geometries[b].joint) for a, b in pairs],
            dtype=int).reshape(-1, 2)

    # -- properties ----------------------------------------------------------------------------
    @property
    def n_pairs(self) -> int:
        return int(self.pair_geometries.shape[0])

    @property
    def nq(self) -> int:
        return int(self.model.nq)

    def joint_vector(self, q_follower_rad: np.ndarray, q_leader_rad: np.ndarray | None
                     ) -> np.ndarray:
        """[q_follower; q_leader] (the leader at its rest pose if None)."""
        if self.n_leader == 0:
            return np.asarray(q_follower_rad, dtype=float)
        ql = self.q_leader_rest_rad if q_leader_rad is None else q_leader_rad
        return np.concatenate([q_follower_rad, ql])

    def pair_index(self, follower_geometry: str, obstacle: str) -> int:
        """Index of the pair of these two geometry names."""
        for i, names in enumerate(self.pair_names):
            if names == (follower_geometry, obstacle):
                return i
        raise UnknownNameError("collision pair", f"{follower_geometry} / {obstacle}",
                               [f"{a} / {b}" for a, b in self.pair_names])
