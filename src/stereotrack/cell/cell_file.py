"""The cell file: one TOML file per installation, both robots, the camera, the target point, the
operator input and the collision cell (``stereotrack cell ...``).

The shipped example, ``stereotrack/cell/cells/paper_lab.toml`` (:func:`default_cell_file`), is
the paper's lab as the simulator lays it out and writes out every key with its meaning; every
command runs on it when no file is given. Per robot (``[follower]``, ``[leader]``):

    model               "kr16_2" or a URDF path (relative to the cell file)
    controller          "krc4" (RSI 3.x / 4.x / 5.x, 4 ms) or "krc2" (RSI 2.x, 12 ms)
    rsi_version         the controller's RSI: KR C4 "3" (KSS 8.2, 8.3), "4" (KSS 8.5, 8.6;
                        the default) or "5" (RSI 5.x); KR C2 "2" (its only one, the default).
                        It decides the context files generated and the name RSI_CREATE gets
                        (:mod:`stereotrack.cell.controller_files.layout`)
    mode                "absolute" (#ABSOLUTE, HOLDON=1) or "relative" (#RELATIVE, HOLDON=0)
    robot_ip, server_ip dotted IPv4: the controller's address, the PC's (IP_NUMBER)
    port, sentype       where the controller sends (PORT), its SENTYPE
    base_xyz_m, base_rpy_deg   the base in the cell (R = Rz(yaw) Ry(pitch) Rx(roll))
    start_deg           where the KRL program moves before RSI_ON (inside the joint range)
    joint_margin_deg, speed_fraction, accel_per_s    the server's safety layer
    correction_window_deg, monitor_deg               AXISCORR limits, AXISCORRMON MaxA
    timeout_packets, precision                       the context's Timeout and Precision

``[follower.camera]``: ``frame`` (a frame of the model), or ``link`` with ``xyz_m`` and
``rpy_deg`` (a hand-eye transform link -> camera), ``level``, ``fps`` (the video's frame rate);
``[follower.camera.stereo]`` (``baseline_m``; optional ``[follower.camera.stereo.right]``, the
right eye's intrinsics where they differ from the left's: :mod:`stereotrack.cell.camera_keys`;
without it the camera is mono). ``[leader.target]``: ``point_m`` in the
leader's tool0 frame. Optional, for ``stereotrack cell calibrate``
(:mod:`stereotrack.calibration.marker`, defaults there): ``[follower.camera.intrinsics]``
(``width_px``, ``height_px``, ``fx_px``, ``fy_px``, ``cx_px``, ``cy_px``, ``distortion`` = k1 k2
p1 p2 k3, ``roll_deg`` of the sensor about the view axis; ``width_px`` x ``height_px`` is also the
video's resolution) and ``[leader.marker]`` (the ArUco
``dictionary``, ``id``, ``size_m``, its pose ``xyz_m``, ``rpy_deg`` in the leader's tool0).
``[operator]``: ``input`` (gamepad, keyboard; scripted: no operator, refused on the real cell
by :func:`stereotrack.cell.operator_input.require_human_input`),
``max_speed_m_s``, ``dead_man_s``, ``workspace_min_m`` / ``workspace_max_m`` (world).
``collision``: a collision cell shipped with the package, by name, or a path to a collision
TOML (:mod:`stereotrack.collision.cell_file`). ``[remote]`` (the link to a remote station,
:mod:`stereotrack.remote.link_security`): ``keys``, the cell's keys directory (``stereotrack
cell keys``; relative to the cell file), ``revoked``, the names of stations refused. ``[part]``
(optional): the part ``stereotrack surface run CELL`` paints, a shipped sample or a mesh file
and its pose in the cell (:mod:`stereotrack.cell.part_spec`).

Validation at load: every mistake in the file is found (an unknown key, a wrong type, a value
out of range, a malformed address, the two robots on one address and port, a start position
outside the joint range less the margin, a monitor inside the window, an unknown frame, a
missing file, a value that cannot be meant: :mod:`stereotrack.cell.plausibility`) and all of
them are raised together in one :class:`CellFileError`, one line each, with the key and its
line in the file. Doubtful values load, logged as warnings and kept in ``CellFile.warnings``.
"""

from __future__ import annotations

import dataclasses
import logging
import re
import tomllib
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from stereotrack.calibration.marker import ARUCO_DICTIONARIES, CameraIntrinsics, MarkerSpec
from stereotrack.cell.camera_keys import StereoSpec, read_intrinsics, read_stereo
from stereotrack.cell.part_spec import PartSpec, read_part
from stereotrack.cell.plausibility import check_models, check_units
from stereotrack.cell.toml_checks import Problem, TomlLines, TomlReader, problem_line
from stereotrack.errors import StereotrackError

__all__ = [
    "CONTROLLERS",
    "DEFAULT_RSI_VERSION",
    "RSI_VERSIONS",
    "CameraSpec",
    "CellFile",
    "CellFileError",
    "OperatorSpec",
    "Problem",
    "RemoteSpec",
    "RobotSpec",
    "default_cell_file",
    "load_cell_file",
    "parse_cell_file",
]

log = logging.getLogger(__name__)

CONTROLLERS = {"krc4": 4, "krc2": 12}
"""Controller kind -> RSI cycle [ms]."""
RSI_VERSIONS = {"krc4": ("3", "4", "5"), "krc2": ("2",)}
"""The RSI major versions each controller kind runs."""
DEFAULT_RSI_VERSION = {"krc4": "4", "krc2": "2"}
"""Without ``rsi_version``: RSI 4.x on a KR C4 (KSS 8.5 / 8.6, the most common in the public
reports), RSI 2.x on a KR C2."""
INPUTS = ("gamepad", "keyboard", "scripted")
DEFAULT_FILE = "paper_lab.toml"


class CellFileError(StereotrackError, ValueError):
    """Every mistake found in a cell file (``problems``), one line each."""

    def __init__(self, source: str, problems: list[Problem]) -> None:
        self.source = source
        self.problems = list(problems)
        lines = [problem_line(source, p) for p in self.problems]
        n = len(lines)
        super().__init__(f"{source}: {n} problem{'s' if n != 1 else ''} in the cell file\n"
                         + "\n".join(lines))


@dataclass(frozen=True)
class CameraSpec:
    frame: str | None = "tool0"
    link: str | None = None
    xyz_m: tuple[float, float, float] = (0.0, 0.0, 0.0)
    rpy_deg: tuple[float, float, float] = (0.0, 0.0, 0.0)
    level: bool = True
    """Keep the picture level (world up is image up, the sensor's ``roll_deg`` counted) with
    the null-space roll lock; False leaves the roll free, as the paper's controller does."""
    fps: float = 30.0
    """The video's frame rate (a camera source's)."""

    def T_link_camera(self) -> np.ndarray | None:
        """The hand-eye transform (None: a named frame)."""
        if self.link is None:
            return None
        from stereotrack.rsi.pc.factory import T_from_xyz_rpy

        return T_from_xyz_rpy(self.xyz_m, self.rpy_deg)


@dataclass(frozen=True)
class RobotSpec:
    role: str
    model: str = "kr16_2"
    controller: str = "krc4"
    mode: str = "absolute"
    robot_ip: str = "192.168.1.2"
    server_ip: str = "192.168.1.1"
    port: int = 49152
    sentype: str = "ImFree"
    base_xyz_m: tuple[float, float, float] = (0.0, 0.0, 0.0)
    base_rpy_deg: tuple[float, float, float] = (0.0, 0.0, 0.0)
    start_deg: tuple[float, ...] = (0.0, -90.0, 90.0, 0.0, 90.0, 0.0)
    joint_margin_deg: float = 2.0
    speed_fraction: float = 0.5
    accel_per_s: float = 5.0
    correction_window_deg: float = 90.0
    monitor_deg: float = 95.0
    timeout_packets: int = 100
    precision: int = 4
    rsi_version: str = ""
    """As written in the file ("": the controller's default); read :attr:`rsi`."""

    @property
    def rsi(self) -> str:
        """The controller's RSI major version: ``rsi_version`` where it fits the controller,
        else the controller's default (:data:`DEFAULT_RSI_VERSION`)."""
        v = self.rsi_version
        return v if v in RSI_VERSIONS[self.controller] else DEFAULT_RSI_VERSION[self.controller]

    @property
    def cycle_ms(self) -> int:
        return CONTROLLERS[self.controller]

    @property
    def period_s(self) -> float:
        return self.cycle_ms / 1e3

    def T_world_base(self) -> np.ndarray:
        from stereotrack.rsi.pc.factory import T_from_xyz_rpy

        return T_from_xyz_rpy(self.base_xyz_m, self.base_rpy_deg)


@dataclass(frozen=True)
class OperatorSpec:
    input: str = "gamepad"
    max_speed_m_s: float = 0.5
    dead_man_s: float = 0.2
    workspace_min_m: tuple[float, float, float] = (2.37, -0.8, 0.938)
    workspace_max_m: tuple[float, float, float] = (3.37, 0.8, 1.938)


@dataclass(frozen=True)
class RemoteSpec:
    keys: Path | None = None
    """The cell's keys directory (``stereotrack cell keys CELL --out DIR``), resolved."""
    revoked: tuple[str, ...] = ()
    """Stations whose certificates the cell refuses (besides ``keys/revoked.txt``)."""


@dataclass(frozen=True)
class CellFile:
    name: str
    source: str
    """Where it was read from (a path, or the shipped example's name)."""
    follower: RobotSpec
    leader: RobotSpec
    camera: CameraSpec
    target_point_m: tuple[float, float, float]
    operator: OperatorSpec
    collision: Any
    """The collision cell (:class:`stereotrack.collision.cell_file.CellDescription`)."""
    collision_source: str
    description: str = ""
    base_dir: Path | None = field(default=None, compare=False)
    marker: MarkerSpec = MarkerSpec()
    """The calibration marker on the leader's tool ([leader.marker])."""
    intrinsics: CameraIntrinsics = CameraIntrinsics()
    """The follower camera's intrinsics ([follower.camera.intrinsics])."""
    warnings: tuple[Problem, ...] = field(default=(), compare=False)
    """Doubtful values (:mod:`stereotrack.cell.plausibility`), with their keys and lines."""
    remote: RemoteSpec = RemoteSpec()
    """The remote link's keys ([remote])."""
    stereo: StereoSpec | None = None
    """The stereo rig ([follower.camera.stereo]; None: a mono camera, ``intrinsics`` its eye)."""
    part: PartSpec | None = None
    """The part ``surface run CELL`` paints ([part], :mod:`stereotrack.cell.part_spec`; None:
    none)."""

    def follower_robot(self) -> Any:
        """The follower (its base placed, its camera frame): a :class:`~stereotrack.robot.Robot`."""
        from stereotrack.robot import load_robot

        c = self.camera
        return load_robot(self._model_path(self.follower.model),
                          camera_frame=c.frame if c.link is None else None,
                          camera_link=c.link, T_link_camera=c.T_link_camera(),
                          T_world_base=self.follower.T_world_base())

    def leader_robot(self) -> Any:
        """The leader (its base placed; its "camera" frame the tool0 that carries the target)."""
        from stereotrack.robot import load_robot

        return load_robot(self._model_path(self.leader.model), camera_frame="tool0",
                          T_world_base=self.leader.T_world_base())

    def _model_path(self, model: str) -> str:
        from stereotrack.robot import KNOWN_ROBOTS

        if model in KNOWN_ROBOTS or self.base_dir is None:
            return model
        return str((self.base_dir / model).resolve())


# -- reading --------------------------------------------------------------------------------------
_ROBOT_KEYS = {f for f in RobotSpec.__dataclass_fields__ if f != "role"}
_TOP_KEYS = {"name", "description", "collision", "follower", "leader", "operator", "remote",
             "part"}


def _robot(r: TomlReader, data: dict, role: str, defaults: RobotSpec) -> RobotSpec:
    allowed = _ROBOT_KEYS | ({"camera"} if role == "follower" else {"target", "marker"})
    t = r.table(data, role, allowed)
    d = defaults
    controller = r.choice(t, f"{role}.controller", d.controller, CONTROLLERS)
    window = r.number(t, f"{role}.correction_window_deg", d.correction_window_deg, 0.0, 180.0,
                      lo_open=True)
    monitor = r.number(t, f"{role}.monitor_deg", d.monitor_deg, 0.0, 360.0, lo_open=True)
    if monitor < window:
        r.problem(f"{role}.monitor_deg", f"expected at least correction_window_deg "
                                         f"({window:g}): the monitor must not stop RSI inside "
                                         f"its own window, got {monitor:g}")
    return RobotSpec(
        role=role,
        model=r.text(t, f"{role}.model", d.model) or d.model,
        controller=controller,
        mode=r.choice(t, f"{role}.mode", d.mode, ("absolute", "relative")),
        robot_ip=r.ipv4(t, f"{role}.robot_ip", d.robot_ip),
        server_ip=r.ipv4(t, f"{role}.server_ip", d.server_ip),
        port=r.integer(t, f"{role}.port", d.port, 1, 65535),
        sentype=r.text(t, f"{role}.sentype", d.sentype, r"[A-Za-z_][A-Za-z0-9_.\-]*")
        or d.sentype,
        base_xyz_m=r.vector(t, f"{role}.base_xyz_m", d.base_xyz_m),  # type: ignore[arg-type]
        base_rpy_deg=r.vector(t, f"{role}.base_rpy_deg", d.base_rpy_deg),  # type: ignore[arg-type]
        start_deg=r.vector(t, f"{role}.start_deg", d.start_deg, None),
        joint_margin_deg=r.number(t, f"{role}.joint_margin_deg", d.joint_margin_deg, 0.0, 20.0),
        speed_fraction=r.number(t, f"{role}.speed_fraction", d.speed_fraction, 0.0, 1.0,
                                lo_open=True),
        accel_per_s=r.number(t, f"{role}.accel_per_s", d.accel_per_s, 0.0, 100.0, lo_open=True),
        correction_window_deg=window,
        monitor_deg=monitor,
        timeout_packets=r.integer(t, f"{role}.timeout_packets", d.timeout_packets, 1, 10_000),
        precision=r.integer(t, f"{role}.precision", d.precision, 0, 9),
        rsi_version=_rsi_version(r, t, role, controller),
    )


def _rsi_version(r: TomlReader, t: dict, role: str, controller: str) -> str:
    """``rsi_version``: "3", "4", "5" on a KR C4, "2" on a KR C2 (a string or an integer)."""
    if "rsi_version" not in t:
        return ""
    v = t["rsi_version"]
    text = str(v) if isinstance(v, (str, int)) and not isinstance(v, bool) else None
    allowed = RSI_VERSIONS[controller]
    if text not in allowed:
        kind = ("a KR C4 (krc4)" if controller == "krc4"
                else "a KR C2 (krc2 runs RSI 2.x: set \"2\" or leave the key out)")
        wanted = " or ".join(f'"{a}"' for a in allowed)
        r.problem(f"{role}.rsi_version", f"expected {wanted} for {kind}, got {v!r}")
        return ""
    return text


_FOLLOWER = RobotSpec("follower", start_deg=(0.0, -104.25, 75.35, 0.0, 33.87, 0.0))
_LEADER = RobotSpec("leader", robot_ip="192.168.1.3", port=49153, base_xyz_m=(3.8, 0.0, 2.6),
                    base_rpy_deg=(180.0, 0.0, 180.0))


def parse_cell_file(text: str, source: str = "cell file", base_dir: Path | None = None
                    ) -> CellFile:
    """A cell file from its TOML text (module docstring); raises :class:`CellFileError` with
    every problem found."""
    lines = TomlLines(text)
    r = TomlReader(lines)
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        m = re.search(r"line (\d+)", str(exc))
        raise CellFileError(source, [Problem("(syntax)", int(m.group(1)) if m else None,
                                             f"not valid TOML: {exc}")]) from None
    for unknown in sorted(data.keys() - _TOP_KEYS):
        r.problem(unknown, f"unknown key; known: {', '.join(sorted(_TOP_KEYS))}")
    name = r.text(data, "name", "cell") or "cell"
    description = r.text(data, "description", "") or ""
    follower = _robot(r, data, "follower", _FOLLOWER)
    leader = _robot(r, data, "leader", _LEADER)
    cam = r.table(data.get("follower", {}) if isinstance(data.get("follower"), dict) else {},
                  "follower.camera", {"frame", "link", "xyz_m", "rpy_deg", "intrinsics", "level",
                                      "fps", "stereo"}, required=False)
    link = r.text(cam, "follower.camera.link", None)
    frame = r.text(cam, "follower.camera.frame", None if link else "tool0")
    if link is not None and frame is not None:
        r.problem("follower.camera", "expected either frame or link (+ xyz_m, rpy_deg), got both")
    if link is None and ("xyz_m" in cam or "rpy_deg" in cam):
        r.problem("follower.camera", "expected link with xyz_m / rpy_deg (a hand-eye "
                                     "transform), got no link")
    camera = CameraSpec(frame if link is None else None, link,
                        r.vector(cam, "follower.camera.xyz_m", (0.0, 0.0, 0.0)),  # type: ignore[arg-type]
                        r.vector(cam, "follower.camera.rpy_deg", (0.0, 0.0, 0.0)),  # type: ignore[arg-type]
                        r.flag(cam, "follower.camera.level", True),
                        r.number(cam, "follower.camera.fps", 30.0, 0.0, 240.0, lo_open=True))
    intrinsics = read_intrinsics(r, cam)
    stereo = read_stereo(r, cam, intrinsics)
    leader_table = data.get("leader", {}) if isinstance(data.get("leader"), dict) else {}
    marker = _marker(r, leader_table)
    tgt = r.table(leader_table, "leader.target", {"point_m"}, required=False)
    point = r.vector(tgt, "leader.target.point_m", (0.0, 0.0, 0.0))
    op = r.table(data, "operator", set(OperatorSpec.__dataclass_fields__), required=False)
    d = OperatorSpec()
    operator = OperatorSpec(
        r.choice(op, "operator.input", d.input, INPUTS),
        r.number(op, "operator.max_speed_m_s", d.max_speed_m_s, 0.0, 2.0, lo_open=True),
        r.number(op, "operator.dead_man_s", d.dead_man_s, 0.0, 1.0, lo_open=True),
        r.vector(op, "operator.workspace_min_m", d.workspace_min_m),  # type: ignore[arg-type]
        r.vector(op, "operator.workspace_max_m", d.workspace_max_m))  # type: ignore[arg-type]
    if not all(a < b for a, b in zip(operator.workspace_min_m, operator.workspace_max_m,
                                     strict=True)):
        r.problem("operator.workspace_max_m", "expected every coordinate above "
                                              "workspace_min_m's")
    if (follower.server_ip, follower.port) == (leader.server_ip, leader.port):
        r.problem("leader.port", f"expected another port than the follower's: both robots "
                                 f"send to {leader.server_ip}:{leader.port}")
    if follower.robot_ip == leader.robot_ip:
        r.problem("leader.robot_ip", f"expected another address than the follower's "
                                     f"({follower.robot_ip}): the server tells the robots apart "
                                     f"by it")
    collision, collision_source = _collision(r, data, base_dir)
    cell = CellFile(name, source, follower, leader, camera, point, operator,  # type: ignore[arg-type]
                    collision, collision_source, description, base_dir, marker, intrinsics,
                    remote=_remote(r, data, base_dir), stereo=stereo,
                    part=read_part(r, data, base_dir))
    check_units(r, cell)
    if not r.problems:
        check_models(r, cell)
    if r.problems:
        raise CellFileError(source, r.problems)
    for w in r.warnings:
        log.warning("%s", problem_line(source, w))
    return dataclasses.replace(cell, warnings=tuple(r.warnings))


_STATION_NAME = r"[A-Za-z0-9_.-]{1,64}"


def _remote(r: TomlReader, data: dict, base_dir: Path | None) -> RemoteSpec:
    t = r.table(data, "remote", {"keys", "revoked"}, required=False)
    keys = r.text(t, "remote.keys", None)
    path = None
    if keys is not None:
        path = Path(keys) if base_dir is None else (base_dir / keys).resolve()
        if not path.is_dir():
            r.problem("remote.keys", f"expected a keys directory (stereotrack cell keys), "
                                     f"got {keys!r}: no such directory")
    revoked = t.get("revoked", [])
    if not (isinstance(revoked, list) and all(
            isinstance(n, str) and re.fullmatch(_STATION_NAME, n) for n in revoked)):
        r.problem("remote.revoked", f"expected a list of station names ({_STATION_NAME}), "
                                    f"got {revoked!r}")
        revoked = []
    return RemoteSpec(path, tuple(revoked))


def _marker(r: TomlReader, leader_table: dict) -> MarkerSpec:
    key = "leader.marker"
    t = r.table(leader_table, key, set(MarkerSpec.__dataclass_fields__), required=False)
    d = MarkerSpec()
    return MarkerSpec(
        r.choice(t, f"{key}.dictionary", d.dictionary, ARUCO_DICTIONARIES),
        r.integer(t, f"{key}.id", d.id, 0, 999),
        r.number(t, f"{key}.size_m", d.size_m, 0.01, 2.0),
        r.vector(t, f"{key}.xyz_m", d.xyz_m),  # type: ignore[arg-type]
        r.vector(t, f"{key}.rpy_deg", d.rpy_deg))  # type: ignore[arg-type]


def _collision(r: TomlReader, data: dict, base_dir: Path | None) -> tuple[Any, str]:
    from stereotrack.collision.cell_file import default_cell, load_cell

    ref = r.text(data, "collision", "paper_lab")
    try:
        if ref in (None, "paper_lab"):
            return default_cell(), "paper_lab (shipped)"
        path = Path(ref) if base_dir is None else base_dir / ref  # type: ignore[arg-type]
        if not path.is_file():
            r.problem("collision", f"expected a collision TOML file or 'paper_lab', got {ref!r} "
                                   f"(no such file: {path})")
            return None, str(ref)
        return load_cell(path), str(path)
    except StereotrackError as exc:
        r.problem("collision", f"expected a valid collision cell: {exc}")
        return None, str(ref)


def load_cell_file(path: str | Path | None = None) -> CellFile:
    """Read and validate a cell file (None: the shipped example)."""
    if path is None:
        return default_cell_file()
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except (OSError, UnicodeError) as exc:
        raise CellFileError(str(p), [Problem("(file)", None, f"not readable: {exc}")]) from None
    return parse_cell_file(text, str(p), p.parent)


def default_cell_file() -> CellFile:
    """The shipped example: the paper's lab (``cells/paper_lab.toml``)."""
    ref = resources.files("stereotrack.cell") / "cells" / DEFAULT_FILE
    return parse_cell_file(ref.read_text(encoding="utf-8"), f"{DEFAULT_FILE} (shipped)")
