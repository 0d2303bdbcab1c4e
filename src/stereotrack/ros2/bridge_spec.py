"""What the ROS 2 bridge's process is given (picklable, no DDS): its options, each robot's
stream, the target ring and the frames an external target may be in."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, NamedTuple

from stereotrack.errors import InvalidInputError
from stereotrack.recording.ring import RingSpec
from stereotrack.ros2.topics import check_namespace

__all__ = ["MAX_DOMAIN_ID", "BridgeReport", "BridgeSpec", "BridgeStream", "Ros2Options"]

MAX_DOMAIN_ID = 232
"""ROS 2's highest domain id (its ports stay below 65535)."""


@dataclass(frozen=True)
class Ros2Options:
    """How the cell is on ROS 2 (rates in Hz of the wall clock)."""

    domain_id: int = 0
    """``ROS_DOMAIN_ID`` (``--ros-domain``)."""
    namespace: str = ""
    """Every topic under it (``--ros-namespace``; "": none)."""
    config: str | None = None
    """A Cyclone DDS configuration (XML, or a file's URI; None: Cyclone's own, or
    ``CYCLONEDDS_URI``): :func:`stereotrack.ros2.cyclone_config.loopback_config`."""
    eprosima_compat: bool = True
    """Add :data:`stereotrack.ros2.cyclone_config.EPROSIMA_COMPAT` to the configuration (ROS 2
    Kilted's nodes match only with it)."""
    tf_rate_hz: float = 50.0
    """``/tf`` (the links and the target); joint states and the target go every cycle."""
    diagnostics_hz: float = 1.0
    poll_s: float = 0.001
    """The process looks at its rings this often (the added latency, half of it on average)."""
    capacity: int = 1 << 14
    """Rows per robot's ring (a 4 ms cycle: 65 s)."""
    max_target_rate_hz: float = 2000.0
    """An external target faster than this is a flood (:mod:`stereotrack.ros2.target_filter`)."""
    nice: int = 5
    """The process's niceness (the loop keeps the CPU first)."""
    server_cpu: int | None = None
    """The CPU the server is pinned to: the bridge keeps off it."""

    def __post_init__(self) -> None:
        if not (isinstance(self.domain_id, int) and 0 <= self.domain_id <= MAX_DOMAIN_ID):
            raise InvalidInputError("--ros-domain", f"an integer 0..{MAX_DOMAIN_ID}",
                                    repr(self.domain_id))
        object.__setattr__(self, "namespace", check_namespace(self.namespace))
        for name in ("tf_rate_hz", "diagnostics_hz", "max_target_rate_hz"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                raise InvalidInputError(name, "a finite rate > 0 Hz", f"{v}")
        if not (math.isfinite(self.poll_s) and 0 < self.poll_s <= 0.1):
            raise InvalidInputError("poll_s", "0 < poll_s <= 0.1 s", f"{self.poll_s}")


class BridgeStream(NamedTuple):
    """One robot's rows: its ring, names and model (the frames)."""

    role: str
    ring: RingSpec
    n_joints: int
    joint_names: tuple[str, ...]
    model: Any
    T_world_base: Any
    camera_frame: str | None
    target: bool
    """The rows carry the follower's target and pointing error."""
    description: str = ""
    """Its ``robot_description`` (URDF text; "": none published)."""


class BridgeSpec(NamedTuple):
    options: Ros2Options
    streams: tuple[BridgeStream, ...]
    target_ring: RingSpec | None
    """The external target's ring (None: ``/stereotrack/target_in`` not subscribed)."""
    target_frames: dict[str, Any]
    """Frame name -> T_base_frame (4x4), the frames an external target may be given in."""
    clock_offset_ns: int
    T_world_follower: Any
    """The follower's base pose (the rows' target frame)."""


class BridgeReport(NamedTuple):
    """What the bridge did, at its end."""

    published: dict[str, int]
    """ROS topic -> messages written."""
    ring_dropped: dict[str, int]
    """Role -> rows its ring dropped (full: the bridge fell behind)."""
    target_in: dict[str, Any]
    """The external target's counters (empty: not subscribed)."""
    cpu_s: float
