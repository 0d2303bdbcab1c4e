"""A serial arm with a camera: forward kinematics and the camera Jacobian, via Pinocchio.

Conventions (used throughout the package):

* ``world`` is the cell frame; ``base`` is the robot's base frame, placed in the cell by
  ``T_world_base`` (a 4x4 homogeneous transform); ``camera`` is the camera frame, whose axes
  e1, e2, e3 are the columns of ``R_world_camera``, e3 the view direction (paper, eq 1).
* Joint positions are in radians (``q_rad``), speeds in rad/s, lengths in metres.
* The camera Jacobian ``J_world`` (6 x n) maps joint speeds to the camera's linear velocity
  (rows 0-2) and angular velocity (rows 3-5), both in world coordinates (eq 2).

The camera frame is either a frame of the URDF (``camera_frame="tool0"``) or a fixed transform
from a link (``camera_link="link_6", T_link_camera=...``: the hand-eye calibration).

Joints that are not part of the arm (a gripper's fingers) are locked by name
(``locked_joints={"panda_finger_joint1": 0.0}``, values in the joint's own unit: rad or m): the
model is Pinocchio's reduced model with those joints fixed, so ``q_rad`` holds the arm's joints
only.
"""

from __future__ import annotations

import logging
import math
import os
import sys
import tempfile
from collections.abc import Callable, Iterator, Mapping
from contextlib import contextmanager
from importlib import resources
from pathlib import Path
from typing import NamedTuple

import numpy as np
import pinocchio as pin

from stereotrack.errors import InvalidInputError, JointLimitError, UnknownNameError

log = logging.getLogger(__name__)

__all__ = ["KNOWN_ROBOTS", "CameraState", "Robot", "joint_reach_m", "load_robot"]

KNOWN_ROBOTS: dict[str, str] = {"kr16_2": "kr16_2.urdf"}
"""Robots shipped with the package: name -> URDF file in ``stereotrack/robots``."""

_CAMERA_FRAME_NAME = "stereotrack_camera"


class CameraState(NamedTuple):
    """The camera's pose and Jacobian at one configuration (world coordinates)."""

    x_world_m: np.ndarray
    """Camera centre, shape (3,)."""
    R_world_camera: np.ndarray
    """Camera axes e1, e2, e3 as columns, shape (3, 3)."""
    J_world: np.ndarray
    """[linear; angular] velocity Jacobian of the camera frame, shape (6, n)."""


def _as_transform(name: str, T: np.ndarray | None) -> np.ndarray:
    if T is None:
        return np.eye(4)
    T = np.asarray(T, dtype=float)
    if T.shape != (4, 4) or not np.all(np.isfinite(T)):
        raise InvalidInputError(name, "a finite 4x4 homogeneous transform", f"shape {T.shape}")
    R = T[:3, :3]
    if not np.allclose(R.T @ R, np.eye(3), atol=1e-6) or np.linalg.det(R) < 0:
        raise InvalidInputError(name, "a rotation in the upper-left 3x3 block", "a non-rotation")
    return T


class Robot:
    """A serial arm carrying a camera.

    Args:
        model: the Pinocchio model (revolute joints; one configuration value per joint).
        camera_frame: a frame of the model that is the camera frame.
        camera_link: alternatively, a link (frame) the camera is fixed to ...
        T_link_camera: ... and the camera's pose in that link's frame (hand-eye calibration).
        T_world_base: the robot base's pose in the cell.
        name: a label.
    """

    def __init__(
        self,
        model: pin.Model,
        camera_frame: str | None = "tool0",
        *,
        camera_link: str | None = None,
        T_link_camera: np.ndarray | None = None,
        T_world_base: np.ndarray | None = None,
        name: str = "",
    ) -> None:
        if model.nq != model.nv:
            raise InvalidInputError("model", "one position per joint (revolute/prismatic)",
                                    f"nq={model.nq}, nv={model.nv}")
        self.model = model.copy()
        self.name = name or model.name
        if camera_link is not None:
            self._frame_id = self._add_camera_frame(camera_link, T_link_camera)
        else:
            if camera_frame is None or not self.model.existFrame(camera_frame):
                known = [f.name for f in self.model.frames]
                raise UnknownNameError("frame", str(camera_frame), known)
            self._frame_id = self.model.getFrameId(camera_frame)
        self.data = self.model.createData()
        self.T_world_base = _as_transform("T_world_base", T_world_base)
        self._set_base(self.T_world_base)
        self.lower_rad = np.array(self.model.lowerPositionLimit, dtype=float)
        self.upper_rad = np.array(self.model.upperPositionLimit, dtype=float)
        self.speed_limit_rad_s = np.array(self.model.velocityLimit, dtype=float)
        if not np.all(self.speed_limit_rad_s > 0):
            raise InvalidInputError("model", "positive joint velocity limits in the URDF",
                                    f"{self.speed_limit_rad_s}")

    def _add_camera_frame(self, link: str, T_link_camera: np.ndarray | None) -> int:
        if not self.model.existFrame(link):
            raise UnknownNameError("frame", link, [f.name for f in self.model.frames])
        T = _as_transform("T_link_camera", T_link_camera)
        parent_frame = self.model.getFrameId(link)
        parent = self.model.frames[parent_frame]
        placement = parent.placement * pin.SE3(T[:3, :3].copy(), T[:3, 3].copy())
        frame = pin.Frame(_CAMERA_FRAME_NAME, parent.parentJoint, parent_frame, placement,
                          pin.FrameType.OP_FRAME)
        return int(self.model.addFrame(frame))

    @property
    def n_joints(self) -> int:
        return int(self.model.nq)

    @property
    def joint_names(self) -> list[str]:
        return [str(n) for n in self.model.names[1:]]

    def placed(self, T_world_base: np.ndarray) -> Robot:
        """The same robot and camera, with its base at another pose in the cell."""
        other = Robot.__new__(Robot)
        other.__dict__.update(self.__dict__)
        other.data = self.model.createData()
        other.T_world_base = _as_transform("T_world_base", T_world_base)
        other._set_base(other.T_world_base)
        return other

    def _set_base(self, T_world_base: np.ndarray) -> None:
        self._R_wb = np.ascontiguousarray(T_world_base[:3, :3])
        self._t_wb = np.ascontiguousarray(T_world_base[:3, 3])
        self._base_is_identity = bool(np.array_equal(T_world_base, np.eye(4)))

    def check_joints(self, q_rad: np.ndarray, name: str = "q_rad") -> np.ndarray:
        """Validate a configuration: shape (n,), finite, within the joint range.

        Returns it as a float array; raises InvalidInputError or JointLimitError.
        """
        q = np.asarray(q_rad, dtype=float)
        if q.shape != (self.n_joints,):
            raise InvalidInputError(name, f"{self.n_joints} joint values", f"shape {q.shape}")
        if not np.all(np.isfinite(q)):
            raise InvalidInputError(name, "finite joint values", f"{q.tolist()}")
        tol = 1e-9
        bad = np.flatnonzero((q < self.lower_rad - tol) | (q > self.upper_rad + tol))
        if bad.size:
            i = int(bad[0])
            raise JointLimitError(i, float(q[i]), float(self.lower_rad[i]),
                                  float(self.upper_rad[i]))
        return q

    def camera_state(self, q_rad: np.ndarray) -> CameraState:
        """Camera pose and Jacobian in world coordinates (no validation: hot path)."""
        J_base = pin.computeFrameJacobian(self.model, self.data, q_rad, self._frame_id,
                                          pin.LOCAL_WORLD_ALIGNED)
        pin.updateFramePlacement(self.model, self.data, self._frame_id)
        oMf = self.data.oMf[self._frame_id]
        if self._base_is_identity:
            return CameraState(oMf.translation.copy(), oMf.rotation.copy(), J_base)
        R_wb = self._R_wb
        x_world = R_wb @ oMf.translation + self._t_wb
        R_world_camera = R_wb @ oMf.rotation
        J_world = np.empty_like(J_base)
        J_world[:3] = R_wb @ J_base[:3]
        J_world[3:] = R_wb @ J_base[3:]
        return CameraState(x_world, R_world_camera, J_world)

    def camera_pose(self, q_rad: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Camera centre (3,) and axes R_world_camera (3, 3) in world coordinates."""
        pin.framesForwardKinematics(self.model, self.data, q_rad)
        oMf = self.data.oMf[self._frame_id]
        return self._R_wb @ oMf.translation + self._t_wb, self._R_wb @ oMf.rotation

    def frame_positions(self, q_rad: np.ndarray) -> dict[str, np.ndarray]:
        """World positions of every link frame (for drawing and clearance checks)."""
        pin.framesForwardKinematics(self.model, self.data, q_rad)
        out = {}
        for i, frame in enumerate(self.model.frames):
            if frame.type == pin.FrameType.BODY:
                out[str(frame.name)] = self._R_wb @ self.data.oMf[i].translation + self._t_wb
        return out


def load_robot(
    name_or_urdf: str | Path = "kr16_2",
    *,
    camera_frame: str | None = "tool0",
    camera_link: str | None = None,
    T_link_camera: np.ndarray | None = None,
    T_world_base: np.ndarray | None = None,
    locked_joints: Mapping[str, float] | None = None,
) -> Robot:
    """Load a shipped robot by name (see KNOWN_ROBOTS) or any serial arm from a URDF path.

    ``locked_joints`` (name -> value in rad or m) are fixed at those values (see the module
    docstring); a name that is not a joint of the model is an UnknownNameError."""
    key = str(name_or_urdf)
    if key in KNOWN_ROBOTS:
        urdf = resources.files("stereotrack") / "robots" / KNOWN_ROBOTS[key]
        with resources.as_file(urdf) as path:
            model = pin.buildModelFromUrdf(str(path))
        label = key
    else:
        path = Path(key)
        looks_like_path = path.suffix != "" or "/" in key or os.sep in key
        if looks_like_path and not path.is_file():
            raise InvalidInputError("robot", "a robot name or an existing .urdf file",
                                    f"{key} (no such file)")
        if not path.suffix == ".urdf" or not path.is_file():
            raise UnknownNameError("robot (name or .urdf file)", key, sorted(KNOWN_ROBOTS))
        _check_urdf_xml(path)
        with _stderr_captured() as urdfdom_said:
            try:
                model = pin.buildModelFromUrdf(str(path))
            except ValueError as exc:  # pinocchio's answer to a file it cannot parse
                failure: ValueError | None = exc
            else:
                failure = None
        if failure is not None:
            said = "; ".join(urdfdom_said())
            raise InvalidInputError("robot URDF", "a valid URDF model",
                                    f"{path}: {failure}" + (f" ({said})" if said else "")
                                    ) from None
        label = path.stem
    if locked_joints:
        model = _locked(model, locked_joints)
    return Robot(model, camera_frame, camera_link=camera_link, T_link_camera=T_link_camera,
                 T_world_base=T_world_base, name=label)


def _locked(model: pin.Model, locked_joints: Mapping[str, float]) -> pin.Model:
    """Pinocchio's reduced model with the named joints fixed at the given values."""
    names = [str(n) for n in model.names[1:]]
    q_ref = pin.neutral(model)
    ids = []
    for name, value in locked_joints.items():
        if name not in names:
            raise UnknownNameError("joint to lock", name, names)
        jid = int(model.getJointId(name))
        joint = model.joints[jid]
        if joint.nq != 1:
            raise InvalidInputError("locked joint", "a joint with one position value",
                                    f"{name!r} ({joint.shortname()})")
        lo, hi = model.lowerPositionLimit[joint.idx_q], model.upperPositionLimit[joint.idx_q]
        if not (math.isfinite(value) and lo - 1e-9 <= value <= hi + 1e-9):
            raise InvalidInputError(f"locked joint {name}", f"a value in [{lo:g}, {hi:g}]",
                                    f"{value}")
        q_ref[joint.idx_q] = value
        ids.append(jid)
    return pin.buildReducedModel(model, ids, q_ref)


def joint_reach_m(robot: Robot) -> float:
    """An upper bound of the camera's distance from the base: the sum of the joint offsets
    along the chain from the base to the camera, plus the camera's offset (m)."""
    model = robot.model
    frame = model.frames[robot._frame_id]
    reach = float(np.linalg.norm(frame.placement.translation))
    j = int(frame.parentJoint)
    while j > 0:
        reach += float(np.linalg.norm(model.jointPlacements[j].translation))
        joint = model.joints[j]
        if joint.shortname().startswith("JointModelP"):  # prismatic: its stroke too
            i = joint.idx_q
            reach += float(max(abs(model.lowerPositionLimit[i]),
                               abs(model.upperPositionLimit[i])))
        j = int(model.parents[j])
    return reach


@contextmanager
def _stderr_captured() -> Iterator[Callable[[], list[str]]]:
    """Collect what C++ code writes to file descriptor 2 inside the block (urdfdom prints its
    parse errors there, before pinocchio raises) instead of letting it reach the terminal; yields
    a function returning the lines (valid after the block). While it runs, the whole process's
    fd 2 goes to the capture (model loading is not a real-time path). Where fd 2 cannot be
    redirected (closed, no temporary file), nothing is captured."""
    lines: list[str] = []
    try:
        sys.stderr.flush()
        saved = os.dup(2)
    except (OSError, ValueError):
        yield lambda: lines
        return
    try:
        sink = tempfile.TemporaryFile()  # noqa: SIM115 - closed by the with below
    except OSError:
        os.close(saved)
        yield lambda: lines
        return
    with sink:
        os.dup2(sink.fileno(), 2)
        try:
            yield lambda: lines
        finally:
            os.dup2(saved, 2)
            os.close(saved)
            sink.seek(0)
            text = sink.read().decode("utf-8", "replace")
            lines.extend(line.strip() for line in text.splitlines() if line.strip())
            for line in lines:
                log.debug("urdfdom: %s", line)


def _check_urdf_xml(path: Path) -> None:
    """Refuse a file that is not XML with a <robot> root before urdfdom (which prints its own
    parse errors to stderr) sees it."""
    from xml.etree import ElementTree

    try:
        root = ElementTree.parse(path).getroot()
    except (ElementTree.ParseError, OSError) as exc:
        raise InvalidInputError("robot URDF", "a well-formed XML file", f"{path}: {exc}") from None
    if root.tag != "robot":
        raise InvalidInputError("robot URDF", "a <robot> root element", f"{path}: <{root.tag}>")
