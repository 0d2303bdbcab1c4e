"""Cyclone DDS configurations (XML) the bridge and the tests use.

:func:`loopback_config`: every participant on ``lo`` only, multicast off, discovery by unicast
to 127.0.0.1 (the participant indices ``0 .. max_participants - 1`` are probed there): two
processes on one machine find each other without any other interface or any multicast route
(a test's or a machine's without a network). A ROS 2 node on the same machine joins with
``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST``. Without a configuration Cyclone uses its own
defaults (it picks an interface) or ``CYCLONEDDS_URI``. :func:`bridge_config`: what the bridge's
participant runs with (the user's configuration, then eProsima's compatibility).
"""

from __future__ import annotations

__all__ = ["EPROSIMA_COMPAT", "bridge_config", "loopback_config"]

EPROSIMA_COMPAT = ("<CycloneDDS><Domain Id=\"any\"><Compatibility><IgnoreTypeInformation>1.15"
                   "</IgnoreTypeInformation></Compatibility></Domain></CycloneDDS>")
"""Ignore the type information of eProsima's participants (vendor id 1.15): Fast DDS 3 (ROS 2
Kilted) sends type objects Cyclone rejects for types with sequences (a JointState, a
TFMessage), so they never match; Fast DDS 2 (Jazzy) matches either way (both checked with rclpy
nodes: tests/test_ros2_rclpy.py)."""


def bridge_config(config: str | None, environment: str | None, *,
                  eprosima_compat: bool = True) -> str | None:
    """The bridge's configuration: ``config`` (its options'), else ``environment``
    (``CYCLONEDDS_URI``), then :data:`EPROSIMA_COMPAT` when ``eprosima_compat``: Cyclone merges a
    comma-separated list of files and XML fragments, the later ones over the earlier (None:
    Cyclone's defaults)."""
    parts = [p for p in (config or environment or None,
                         EPROSIMA_COMPAT if eprosima_compat else None) if p]
    return ",".join(parts) if parts else None


def loopback_config(max_participants: int = 20, *, ignore_type_information: bool = False) -> str:
    """The XML of a loopback-only domain (module docstring); ``ignore_type_information``: also
    ignore eProsima's type information (vendor 1.15: Fast DDS 3, ROS 2 Kilted, whose type
    objects Cyclone rejects for types with sequences)."""
    compat = ("<Compatibility><IgnoreTypeInformation>1.15</IgnoreTypeInformation>"
              "</Compatibility>" if ignore_type_information else "")
    return ("<CycloneDDS><Domain Id=\"any\"><General><Interfaces>"
            "<NetworkInterface name=\"lo\"/></Interfaces>"
            "<AllowMulticast>false</AllowMulticast></General>"
            "<Discovery><ParticipantIndex>auto</ParticipantIndex>"
            f"<MaxAutoParticipantIndex>{int(max_participants) - 1}</MaxAutoParticipantIndex>"
            "<Peers><Peer Address=\"127.0.0.1\"/></Peers></Discovery>"
            f"{compat}</Domain></CycloneDDS>")
